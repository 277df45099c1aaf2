"""The rule table: for every validator rule a program that passes and one that breaks it.

In a bad text ``@`` marks where the diagnostic's span must start (the operand, the mnemonic
or the statement at fault); it is removed before parsing.  The expectations come from
sm2-reference.md, not from the validator.
"""
from __future__ import annotations

PS_OUT = "mov oC0, c0"
VS_OUT = "mov oPos, c0"


def ps(*lines: str, out: bool = True) -> str:
    return "\n".join(("ps_2_0",) + lines + ((PS_OUT,) if out else ())) + "\n"


def vs(*lines: str, out: bool = True) -> str:
    """vs_2_0 text with ``mov oPos, c0`` right after the dcl/def lines (so that it stays in
    main when the lines hold subroutines)."""
    lines = list(lines)
    first = next((k for k, line in enumerate(lines)
                  if not line.lstrip("@").startswith(("dcl", "def"))), len(lines))
    if out:
        lines.insert(first, VS_OUT)
    return "\n".join(["vs_2_0"] + lines) + "\n"


SINCOS_DEFS = ("def c1, -1.5500992e-006, -2.1701389e-005, 0.0026041667, 0.00026041668",
               "def c2, -0.020833334, -0.125, 1, 0.5")
LOOP_DEFS = ("defi i0, 2, 0, 1, 0",)
SUB = ("ret", "label l0", "ret")


def _texld_chain(n: int, marked: bool) -> list[str]:
    """n lookups, each reading the previous result: orders 0, 1, ..., n-1."""
    lines = ["dcl t0", "dcl_2d s0", "texld r0, t0, s0"]
    for k in range(1, n):
        at = "@" if marked and k == n - 1 else ""
        lines.append(f"texld r{k}, {at}r{k - 1}, s0")
    return lines


# (rule, good text, bad text with '@' at the expected span start)
CASES: list[tuple[str, str, str]] = [
    ("statement-order", ps("def c1, 1, 1, 1, 1", "mov r0, c1"),
     ps("mov r0, c0", "@def c1, 1, 1, 1, 1")),
    ("declaration", vs("dcl_position v0", "mov r0, v0"),
     vs("dcl_position v0", "dcl_2d @s0")),
    ("duplicate-declaration", ps("dcl t0", "dcl t1"), ps("dcl t0", "@dcl t0")),
    ("sampler-dimension", ps("dcl_2d s0"), ps("@dcl s0")),
    ("definition-register", vs("defi i0, 1, 0, 0, 0"), vs("@defi c0, 1, 0, 0, 0")),
    ("definition-profile", vs("defi i0, 1, 0, 0, 0"), ps("@defi i0, 1, 0, 0, 0")),
    ("definition-range", vs("defi i0, 255, 255, -128, 0"), vs("@defi i0, 256, 0, 1, 0")),
    ("ps-defb", vs("defb b0, true"), ps("@defb b0, true")),
    ("instruction-profile", vs("dcl_position v0", "slt r0, v0, c0"), ps("@slt r0, c0, c0")),
    ("register-type", ps("mov r0, c0"), vs("dcl_position v0", "mov r0, @b0")),
    ("register-index", ps("mov r0, c31"), ps("mov r0, @c32")),
    ("label-range", vs("call l15", "ret", "label l15", "ret"),
     vs("call @l16", "ret", "label l16", "ret")),
    ("undeclared-register", ps("dcl t0", "mov r0, t0"), ps("mov r0, @t0")),
    ("input-component", ps("dcl t0.xy", "mov r0.xy, t0"), ps("dcl t0.xy", "mov r0, @t0")),
    ("texture-coordinate-count", ps("dcl t0.xyz", "dcl_cube s0", "texld r0, t0, s0"),
     ps("dcl t0.xy", "dcl_cube s0", "texld r0, @t0, s0")),
    ("destination-temp", vs("pow r0.x, c0.x, c0.y"), vs("pow @oT0.x, c0.x, c0.y")),
    ("destination-aliases-source", ps("mov r1, c0", "nrm r0, r1"),
     ps("mov r1, c0", "nrm @r1, r1")),
    ("write-mask", ps(*SINCOS_DEFS, "mov r1, c0", "sincos r0.xy, r1.x, c1, c2"),
     ps(*SINCOS_DEFS, "mov r1, c0", "sincos @r0.xyz, r1.x, c1, c2")),
    ("scalar-mask", vs("rcp r0.x, c0.x"), vs("rcp @r0.xy, c0.x")),
    ("ps-swizzle", ps("mov r0, c0.wzyx", "mov r1, c0.yzxw"), ps("mov r0, @c0.xy")),
    ("replicate-swizzle", ps("rcp r0, c0.x"), ps("rcp r0, @c0.xy")),
    ("no-swizzle", ps("mov r1, c0", "mov r2, c1", "crs r0.xyz, r1, r2"),
     ps("mov r1, c0", "mov r2, c1", "crs r0.xyz, @r1.yzxw, r2")),
    ("source-modifier", ps("dcl t0", "dcl_2d s0", "texld r0, t0, s0"),
     ps("dcl t0", "dcl_2d s0", "texld r0, @-t0, s0")),
    ("saturate", ps("frc r0, c0", "mov_sat r1, c0"), ps("@frc_sat r0, c0")),
    ("vs-saturate", vs("mov r0, c0"), vs("@mov_sat r0, c0")),
    ("output-saturate", ps("mov_sat r0, c0"), ps("@mov_sat oC0, c0", out=False)),
    ("partial-precision", ps("mov_pp r0, c0"), vs("@mov_pp r0, c0")),
    ("centroid", ps("dcl_centroid t0", "dcl_2d s0", "texld_centroid r0, t0, s0"),
     ps("@mov_centroid r0, c0")),
    ("read-port", ps("dcl t0", "dcl t1", "mov r0, t0", "add r0, r0, t1"),
     ps("dcl t0", "dcl t1", "add r0, t0, @t1")),
    ("constant-read-port", ps("add r0, c1, c1", "mad r1, c0.z, r0.x, c0.w"),
     ps("add r0, c0, @c1")),
    ("relative-addressing", vs("mova a0.x, c0.x", "mov r0, c1[a0.x]"),
     vs("dcl_position v0", "mova a0.x, c0.x", "mov r0, @v0[a0.x]")),
    ("address-swizzle", vs("mova a0, c0", "mov r0, c1[a0.w]"),
     vs("mova a0, c0", "mov r0, @c1[a0]")),
    ("address-write", vs("mova a0.x, c0.x"), vs("mov @a0.x, c0.x")),
    ("sincos-constants", ps(*SINCOS_DEFS, "mov r1, c0", "sincos r0.xy, r1.x, c1, c2"),
     ps(*SINCOS_DEFS, "mov r1, c0", "sincos r0.xy, r1.x, c1, @c1")),
    ("sgn-scratch", vs("mov r1, c0", "sgn r0, r1, r2, r3"),
     vs("mov r1, c0", "sgn r0, r1, r2, @r2")),
    ("uninitialized-temp", ps("mov r1.xy, c0", "mov r0.xy, r1"),
     ps("mov r1.xy, c0", "mov r0, @r1")),
    ("uninitialized-address", vs("mova a0.y, c0.x", "mov r0, c1[a0.y]"),
     vs("mova a0.x, c0.x", "mov r0, @c1[a0.y]")),
    ("loop-counter-scope", vs(*LOOP_DEFS, "loop aL, i0", "mov r0, c0[aL]", "endloop"),
     vs(*LOOP_DEFS, "rep i0", "mov r0, @c0[aL]", "endrep")),
    ("missing-output", ps("mov r0, c0"), "@ps_2_0\nmov r0, c0\n"),
    ("render-target-write", ps("mov r0, c0"), ps("@add oC0, c0, c0", out=False)),
    ("render-target-order", ps("mov oC1, c1", out=True),
     ps("mov oC0, c0", "mov @oC2, c1", out=False)),
    ("depth-write", ps("mov oDepth, c0.x"), ps("mov oDepth, @c0")),
    ("texcoord-output-mask", vs("mov oT0.xy, c0", "mov oT0.z, c0"), vs("mov @oT0.xz, c0")),
    ("texcoord-output-order", vs("mov oT0, c0", "mov oT1, c0"), vs("mov @oT1, c0")),
    ("scalar-output-mask", vs("mov oFog, c0.x", "mov oPts.x, c0.y"), vs("mov @oFog.y, c0.x")),
    ("slot-limit", ps(*["mov r0, c0"] * 63), ps(*["mov r0, c0"] * 64, "@" + PS_OUT, out=False)),
    ("dependent-read", ps(*_texld_chain(4, False)), ps(*_texld_chain(5, True))),
    ("flow-balance", vs("defb b0, true", "if b0", "endif"), vs("defb b0, true", "@if b0")),
    ("flow-straddle", vs(*LOOP_DEFS, "defb b0, true", "if b0", "rep i0", "endrep", "endif"),
     vs(*LOOP_DEFS, "defb b0, true", "if b0", "rep i0", "@endif", "endrep")),
    ("loop-nesting", vs(*LOOP_DEFS, "rep i0", "endrep", "rep i0", "endrep"),
     vs(*LOOP_DEFS, "rep i0", "@rep i0", "endrep", "endrep")),
    ("call-nesting", vs("call l0", "call l1", "ret", "label l0", "ret", "label l1", "ret"),
     vs("call l0", "ret", "label l0", "@call l1", "ret", "label l1", "ret")),
    ("flow-count", vs("defb b0, true", *["if b0\nendif"] * 16),
     vs("defb b0, true", *["if b0\nendif"] * 16, "@if b0", "endif")),
    ("label-duplicate", vs("call l0", *SUB), vs("call l0", *SUB, "label @l0", "ret")),
    ("label-placement", vs("call l0", *SUB), vs("call l0", "mov r0, c0", "@label l0", "ret")),
    ("label-undefined", vs("call l0", *SUB), vs("call @l1", *SUB)),
    ("call-forward", vs("call l1", "ret", "label l1", "ret"),
     vs("call l1", "ret", "label l0", "ret", "label l1", "call @l0", "ret")),
    ("unreachable-code", vs("ret"), vs("ret", "@mov r0, c0")),
]


def strip_marker(text: str) -> tuple[str, int]:
    at = text.index("@")
    return text[:at] + text[at + 1:], at


# the rules of shader model 1 alone (tests/validate/cases_sm1.py has its cases of every rule)
from .cases_sm1 import SM1_CASES, SM1_RULES  # noqa: E402

CASES += [case for case in SM1_CASES if case[0] in SM1_RULES]
