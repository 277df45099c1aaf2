"""GLSL helper functions the emitted code calls, written out only when used.

Selects are written as per-component ternaries rather than ``min``/``max``/``clamp``/
``mix(bvec)``: they mean the same in every target (GLSL 1.10 and ES 1.00 have no boolean
``mix``) and pin NaN and signed-zero behaviour to the interpreter's (``ps2asm.interp.kernels``):
  sat   x > 0 ? (x < 1 ? x : 1) : 0          (NaN -> 0, -0 -> +0: numpy fmin(fmax(x, 0), 1))
  min   d3d9: a < b ? a : b                   ieee: (a < b || isnan(b)) ? a : b (numpy fmin)
  max   d3d9: a >= b ? a : b                  ieee: (a > b || isnan(b)) ? a : b (numpy fmax)
  cmp   src2: a >= 0 ? b : c                  src1: a < 0 ? c : b
  sgn   a > 0 ? 1 : a < 0 ? -1 : a == 0 ? +0 : a   (numpy sign: NaN stays NaN)
  mova  round half away from zero, exactly (f = floor|x|; f + (|x| - f >= 0.5)); NaN -> 0
  lmul  legacy multiply: 0 * anything = +0
"""
from __future__ import annotations

from .targets import Target

_LETTERS = "xyzw"


def _isnan(x: str, target: Target) -> str:
    # isnan() is GLSL 1.30 / ES 3.00; x != x is the IEEE test where it is missing.
    return f"isnan({x})" if target.modern_io else f"({x} != {x})"


def _componentwise(name: str, ret: tuple[str, str], params: list[str], body: str) -> str:
    """A scalar function ``name1`` and its vec4 overload ``name`` applying it per component."""
    sig1 = ", ".join(f"float {p}" for p in params)
    sig4 = ", ".join(f"vec4 {p}" for p in params)
    parts = ", ".join(f"{name}1(" + ", ".join(f"{p}.{c}" for p in params) + ")"
                      for c in _LETTERS)
    return (f"{ret[0]} {name}1({sig1}) {{ return {body}; }}\n"
            f"{ret[1]} {name}({sig4}) {{ return {ret[1]}({parts}); }}\n")


def _sat(t: Target) -> str:
    return _componentwise("d3d_sat", ("float", "vec4"), ["a"],
                          "a > 0.0 ? (a < 1.0 ? a : 1.0) : 0.0")


def _min_d3d9(t: Target) -> str:
    return _componentwise("d3d_min", ("float", "vec4"), ["a", "b"], "a < b ? a : b")


def _max_d3d9(t: Target) -> str:
    return _componentwise("d3d_max", ("float", "vec4"), ["a", "b"], "a >= b ? a : b")


def _min_ieee(t: Target) -> str:
    return _componentwise("d3d_minnum", ("float", "vec4"), ["a", "b"],
                          f"(a < b || {_isnan('b', t)}) ? a : b")


def _max_ieee(t: Target) -> str:
    return _componentwise("d3d_maxnum", ("float", "vec4"), ["a", "b"],
                          f"(a > b || {_isnan('b', t)}) ? a : b")


def _cmp_src2(t: Target) -> str:
    return _componentwise("d3d_cmp", ("float", "vec4"), ["a", "b", "c"], "a >= 0.0 ? b : c")


def _cmp_src1(t: Target) -> str:
    return _componentwise("d3d_cmp1", ("float", "vec4"), ["a", "b", "c"], "a < 0.0 ? c : b")


def _slt(t: Target) -> str:
    return _componentwise("d3d_slt", ("float", "vec4"), ["a", "b"], "a < b ? 1.0 : 0.0")


def _sge(t: Target) -> str:
    return _componentwise("d3d_sge", ("float", "vec4"), ["a", "b"], "a >= b ? 1.0 : 0.0")


def _sgn(t: Target) -> str:
    return _componentwise("d3d_sgn", ("float", "vec4"), ["a"],
                          "a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : (a == 0.0 ? 0.0 : a))")


def _lmul(t: Target) -> str:
    p = "precise " if t.precise else ""
    return ("float d3d_lmul(float a, float b) {\n"
            f"    {p}float m = a * b;\n"
            "    return (a == 0.0 || b == 0.0) ? 0.0 : m;\n}\n"
            "vec4 d3d_lmul(vec4 a, vec4 b) {\n"
            "    return vec4(d3d_lmul(a.x, b.x), d3d_lmul(a.y, b.y), d3d_lmul(a.z, b.z), "
            "d3d_lmul(a.w, b.w));\n}\n")


def _mova(t: Target) -> str:
    p = "precise " if t.precise else ""
    # Clamped to +-2^24 before the int conversion (GLSL leaves out-of-range conversions
    # undefined); any such a0 indexes outside every constant array either way.
    return ("int d3d_mova1(float x) {\n"
            f"    {p}float a = abs(x);\n"
            f"    {p}float f = floor(a);\n"
            f"    {p}float r = f + ((a - f >= 0.5) ? 1.0 : 0.0);\n"
            "    r = (x < 0.0) ? -r : r;\n"
            f"    if ({_isnan('x', t)}) r = 0.0;\n"
            "    return int(clamp(r, -16777216.0, 16777216.0));\n}\n"
            "ivec4 d3d_mova(vec4 x) {\n"
            "    return ivec4(d3d_mova1(x.x), d3d_mova1(x.y), d3d_mova1(x.z), d3d_mova1(x.w));\n"
            "}\n")


def _unorm8(t: Target) -> str:
    # round(x * 255) / 255 for x in [0, 1], as the interpreter's float64 quantise_unorm8:
    # x * 255 rounded to float32 can land on a .5 tie (about 1 lane in 2^16 of each
    # colour channel) and round the wrong way.  Near a tie, 256x - (n -+ 0.5) is exact
    # (256x is, and the two are within a factor 2: Sterbenz), so comparing it with x
    # compares 255x with n -+ 0.5 exactly.
    return ("float d3d_unorm81(float x) {\n"
            "    float n = floor(x * 255.0 + 0.5);\n"
            "    if (x * 256.0 - (n - 0.5) < x) { n -= 1.0; }\n"
            "    else if (x * 256.0 - (n + 0.5) >= x) { n += 1.0; }\n"
            "    return n / 255.0;\n}\n"
            "vec4 d3d_unorm8(vec4 v) {\n"
            "    return vec4(d3d_unorm81(v.x), d3d_unorm81(v.y), d3d_unorm81(v.z), "
            "d3d_unorm81(v.w));\n}\n")


HELPERS = {
    "d3d_sat": _sat, "d3d_unorm8": _unorm8, "d3d_min": _min_d3d9, "d3d_max": _max_d3d9,
    "d3d_minnum": _min_ieee,
    "d3d_maxnum": _max_ieee, "d3d_cmp": _cmp_src2, "d3d_cmp1": _cmp_src1, "d3d_slt": _slt,
    "d3d_sge": _sge, "d3d_sgn": _sgn, "d3d_lmul": _lmul, "d3d_mova": _mova,
}


def helper_source(name: str, target: Target) -> str:
    return HELPERS[name](target)
