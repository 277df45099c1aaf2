"""Random SM1 programs: the interpreter against their GLSL on llvmpipe.

* ps_1_1-1_4 in the fixed-point profiles (the ps_1_x pipes of DX8-class hardware): every
  value is k / 2^F and each instruction's arithmetic on such values is exact in float32 and
  float64 alike, so r0 (the colour), the kill mask and oDepth must agree bit for bit on
  every target (fixed-point emulation needs no bit casts; Mesa's refactoring of a*b + a*c
  is exact on these values too); texm3x2depth's depth, computed from float coordinates,
  within 2^-12.  Texture coordinates are iterated values, not fixed point:
  the address arithmetic (dot products, bump offsets) is float64 in the interpreter and
  float32 here, so a lookup within float32 rounding of a texel edge, or a coordinate
  written to a register within that of a rounding boundary, may differ (measure zero for
  the continuous inputs drawn here; none has been seen).
* ps_1_x in 'ieee' (fp32 registers): the arithmetic is plain float32 on both engines but
  the address arithmetic rounds once in the interpreter (float64) and per step here, so
  values agree within 4 float32 ulps of the largest operand magnitude instead.
* vs_1_1 in 'ieee', exact operations only (as the SM2 property): bit-identical on the
  outputs each target protects (tests/properties/gl_engines.exact_outputs), up to the sign
  of a zero result in a program that defines a zero: the emitter inlines def'd values and
  Mesa folds arithmetic with a literal 0.0 without keeping that sign, even under
  ``precise`` (gl_engines.defines_a_zero; seed 102 found it).
"""
from __future__ import annotations

import numpy as np
import pytest
from gl_engines import bits, both, exact_outputs, first_differences, same_bits, targets_where
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import ps2asm
from ps2asm.glsl import TARGETS
from ps2asm.ir import INSTRUCTIONS, Opcode, RegisterFile, components_read, supports
from ps2asm.ir.registers import register_count
from ps2asm.numerics.profiles import PROFILES

pytestmark = pytest.mark.gl

PIXEL = ("ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4")
# the profiles whose ps_1_x pipe is fixed point (numerics: HardwareProfile.ps_1x)
FIXED = tuple(sorted(name for name, p in PROFILES.items()
                     if getattr(getattr(p, "ps_1x", None), "fraction_bits", None)))
VS_EXACT_OPS = ("mov", "add", "sub", "mul", "mad", "min", "max", "slt", "sge", "dp3", "dp4",
                "frc", "m4x4", "m4x3", "m3x4", "m3x3", "m3x2")


def test_both_engines_take_every_sm1_model():
    # the shipped ENGINE_SUPPORT, not a patched one: the properties below need both engines
    assert all(supports("interpreter", p) and supports("glsl", p) for p in (*PIXEL, "vs_1_1"))


def _strategies():
    from ps2asm.testing import strategies
    return strategies


def _textures(rng):
    """A random rgba32f 2D texture with random stage state on each of the six stages."""
    out = {}
    for stage in range(6):
        data = rng.uniform(-1, 1, (8, 8, 4)).astype(np.float32)
        bump = tuple(float(v) for v in rng.integers(-8, 9, 4) / 8)
        luminance = (float(rng.integers(0, 9) / 8), float(rng.integers(-4, 5) / 8))
        out[f"s{stage}"] = ps2asm.Texture(data, format="rgba32f", bump_matrix=bump,
                                          luminance=luminance,
                                          projected=bool(rng.integers(0, 4) == 0))
    return out


def _pixel_arguments(profile, rng, lanes=256):
    # coordinates away from 0 in w and z (the projective divides), both signs otherwise
    stages = register_count(profile, RegisterFile.TEXCOORD)
    inputs = {f"t{k}": rng.uniform(-2, 2, (lanes, 4)).astype(np.float32)
              for k in range(stages)}
    for k in range(stages):
        for c in (2, 3):
            col = inputs[f"t{k}"][:, c]
            col[np.abs(col) < 0.25] = 0.5
    inputs.update({f"v{k}": rng.uniform(-0.25, 1.25, (lanes, 4)).astype(np.float32)
                   for k in range(2)})
    constants = {f"c{k}": rng.uniform(-1.5, 1.5, 4).astype(np.float32) for k in range(8)}
    textures = _textures(rng)
    return inputs, constants, {k: v for k, v in textures.items() if int(k[1:]) < stages}


def _reads_unwritten_temps(program) -> bool:
    """Whether an instruction reads a component of an r# nothing wrote before: undefined
    (GL starts registers at 0, the interpreter with whatever its buffer held), so such
    draws are left out.  ps_1_4's phase zeroes r#.a: the alpha counts as written after."""
    written: dict[int, set[int]] = {}
    for ins in program.instructions:
        info = INSTRUCTIONS[ins.opcode]
        if ins.opcode is Opcode.PHASE:
            for comps in written.values():
                comps.add(3)
        mask = ins.dst.mask.components if ins.dst is not None else (0, 1, 2, 3)
        for i, src in enumerate(ins.srcs):
            if src.register.file is not RegisterFile.TEMP or i >= len(info.reads):
                continue
            comps = {src.swizzle.components[c] for c in components_read(info, i, mask, 3)} \
                if info.reads[i] != "coord" else {0, 1, 2}
            if not comps <= written.get(src.register.index, set()):
                return True
        if ins.opcode is Opcode.TEXDEPTH and not {0, 1} <= written.get(5, set()):
            return True
        if ins.dst is not None and ins.dst.register.file is RegisterFile.TEMP:
            written.setdefault(ins.dst.register.index, set()).update(mask)
    return not {0, 1, 2, 3} <= written.get(0, set())


def _emittable(shader, target):
    try:
        ps2asm.glsl.emit(shader, target)
    except ps2asm.ShaderError as exc:
        assert f"target {target} cannot" in str(exc), str(exc)
        return False
    return True


def _compare_pixel(ref, gl, shader, target, exact, run=None):
    assert (ref.killed == gl.killed).all(), "killed masks differ:\n" + shader.text()
    live = ~ref.killed
    for reg in ("oC0", "oDepth"):
        if reg not in ref.keys():
            continue
        want, got = ref[reg][live], gl[reg][live]
        if reg == "oDepth":
            want, got = want[..., :1], got[..., :1]
        if exact and reg == "oDepth" and any(i.opcode is Opcode.TEXM3X2DEPTH
                                             for i in shader.program.instructions):
            # u / v of two dot products of float coordinates: float64 in the interpreter,
            # float32 here; both clamp to [0, 1].  2^-12 absolute is far above their
            # difference unless v is within ~1e-3 of 0 with |u| < |v| (measure ~1e-6)
            err = np.abs(got.astype(np.float64) - want)
            assert (err <= 2.0 ** -12).all(), f"oDepth on {target}:\n{shader.text()}\n" + \
                first_differences(ref[reg][live], gl[reg][live])
        elif exact:
            same = bits(want) == bits(got)
            assert same.all(), f"{reg} on {target}:\n{shader.text()}\n" + \
                first_differences(ref[reg][live], gl[reg][live])
        else:
            scale = np.maximum(np.abs(want), 1.0).astype(np.float64)
            err = np.abs(got.astype(np.float64) - want) / scale
            bound = np.full(err.shape[0], 4 * 2.0 ** -23)
            over = np.nonzero((err > bound[:, None]).any(axis=-1))[0]
            if over.size and run is not None:
                depth = _depth_bounds(shader, run, np.nonzero(live)[0][over])
                if depth is not None:  # see _depth_bounds: oDepth itself, or 4x downstream
                    bound[over] = np.maximum(bound[over],
                                             depth if reg == "oDepth" else 4 * depth)
            assert (err <= bound[:, None]).all(), f"{reg} on {target}:\n{shader.text()}\n" + \
                first_differences(ref[reg][live], gl[reg][live])


_U = 2.0 ** -24  # float32's unit roundoff
_GAMMA3 = 3 * _U / (1 - 3 * _U)  # a float32 sum of three float32 products


def _depth_bounds(shader, run, lanes):
    """Per lane of ``lanes``: a bound on |GL depth - interpreter depth| for texm3x2depth, or
    None when the program has none.  texm3x2pad t(m), t(n) and texm3x2depth t(m+1), t(n) give
    z = T_m . t_n and w = T_(m+1) . t_n (T: the iterated coordinates), depth = z / w.

    The interpreter forms z and w in float64 from float32 operands (products exact, two
    additions: within 2^-51 of S, negligible) and rounds z / w once: within u |q| of the exact
    q = z / w (u = 2^-24).  GL forms each dot product in float32: |z' - z| <= g3 Sz with
    S = sum |T_i t_i| and g3 = 3u / (1 - 3u) (Higham, Accuracy and Stability, 3.1; every
    product meets three roundings at most); then
        |z'/w' - z/w| = |(z' - z) w - z (w' - w)| / |w w'| <= (g3 Sz + |q| g3 Sw) / |w'|,
    |w'| >= |w| - g3 Sw, and its division adds u |z'/w'|.  Clamping to [0, 1] is 1-Lipschitz.
    Where |w| is small beside Sw (w near 0 by cancellation) the bound is large: no fixed ULP
    bound holds there (seed 237: `tex t0; texm3x2pad t1, t0; texm3x2depth t2, t0;
    mov r0, t2_bx2`, 2.5 ulps in oDepth, 5 in r0).  The colour gets 4x that bound, the same
    allowance as the 4-ulp budget of the other address results (an input error of about an
    ulp, amplified up to 4x by the arithmetic after it: _bx2, _x2, mul)."""
    program = shader.program
    depth_at = [i for i, ins in enumerate(program.instructions)
                if ins.opcode is Opcode.TEXM3X2DEPTH]
    if not depth_at:
        return None
    inputs, constants, textures = run
    lanes = [int(v) for v in lanes]
    out = np.zeros(len(lanes))
    traced = shader.run(inputs, constants, textures, profile="ieee", trace=lanes).trace
    for at in depth_at:
        m1 = program.instructions[at].dst.register.index
        for k, lane in enumerate(lanes):
            rec = next(r for r in traced if r.lane == lane and r.index == at)
            tn = np.array(rec.sources[0].values[:3], np.float64)
            rows = [np.asarray(inputs[f"t{m}"], np.float64)[lane, :3] for m in (m1 - 1, m1)]
            z, w = (float(r @ tn) for r in rows)
            sz, sw = (float(np.abs(r * tn).sum()) for r in rows)
            q = abs(z / w) if w else np.inf  # unclamped: the clamp only shrinks errors
            denom = abs(w) - _GAMMA3 * sw
            gl_err = (_GAMMA3 * sz + q * _GAMMA3 * sw) / denom if denom > 0 else np.inf
            out[k] = max(out[k], gl_err + _U * (q + gl_err) + _U * q + 2.0 ** -50)
    return out


# The drawer may read an r# before writing it (SM1 allows it; the GLSL side of that is
# not checked yet): those programs are assumed away, which on some seeds is most draws.
_FILTERS_UNWRITTEN = settings(suppress_health_check=[HealthCheck.filter_too_much])


@pytest.mark.skipif(not FIXED, reason="no fixed-point profile in numerics")
@_FILTERS_UNWRITTEN
@given(data=st.data(), seed=st.integers(0, 2**32 - 1))
def test_fixed_point_pixel_programs_bit_identical(gl_renderer, tally, data, seed):
    profile = data.draw(st.sampled_from(PIXEL), label="model")
    numerics = data.draw(st.sampled_from(FIXED), label="numerics profile")
    target = data.draw(st.sampled_from(tuple(TARGETS)), label="target")
    program = data.draw(_strategies().programs(profile, max_instructions=10))
    assume(not _reads_unwritten_temps(program))
    shader = ps2asm.from_program(program)
    assume(_emittable(shader, target))
    inputs, constants, textures = _pixel_arguments(profile, np.random.default_rng(seed))
    ref, gl = both(shader, inputs, constants, textures, target=target, profile=numerics,
                   precision=None)  # the profile's own ps_1_x format
    _compare_pixel(ref, gl, shader, target, exact=True)
    tally(f"random {profile} programs, {numerics} {target} (bit-identical)",
          lanes=int((~ref.killed).sum()))


@_FILTERS_UNWRITTEN
@given(data=st.data(), seed=st.integers(0, 2**32 - 1))
def test_fp32_pixel_programs_within_4_ulps(gl_renderer, tally, data, seed):
    profile = data.draw(st.sampled_from(PIXEL), label="model")
    target = data.draw(st.sampled_from(targets_where("fragment", "oC0", True)),
                       label="target")
    program = data.draw(_strategies().programs(profile, max_instructions=10))
    assume(not _reads_unwritten_temps(program))
    shader = ps2asm.from_program(program)
    inputs, constants, textures = _pixel_arguments(profile, np.random.default_rng(seed))
    ref, gl = both(shader, inputs, constants, textures, target=target, profile="ieee")
    _compare_pixel(ref, gl, shader, target, exact=False, run=(inputs, constants, textures))
    tally(f"random {profile} programs, ieee {target} (4 ulps)",
          lanes=int((~ref.killed).sum()))


@given(data=st.data(), seed=st.integers(0, 2**32 - 1))
def test_vs_1_1_exact_programs_bit_identical(gl_renderer, tally, data, seed):
    target = data.draw(st.sampled_from(targets_where("vertex", "oPos", True)), label="target")
    program = data.draw(_strategies().programs("vs_1_1", ops=VS_EXACT_OPS,
                                               more_outputs=False))
    shader = ps2asm.from_program(program)
    rng = np.random.default_rng(seed)
    lanes = 256
    values = np.concatenate([rng.standard_normal(lanes) * 4,
                             rng.integers(-4, 5, lanes).astype(float) / 2])
    inputs = {str(reg): rng.choice(values, (lanes, 4)).astype(np.float32)
              for reg in shader.info.inputs}
    defined = {str(r) for r in shader.info.definitions}
    constants = {f"c{i}": rng.choice(values, 4).astype(np.float32)
                 for i in shader.info.constants_read if f"c{i}" not in defined}
    ref, gl = both(shader, inputs, constants, None, target=target)
    exact = exact_outputs(target, "vertex")
    checked = [reg for reg in ref.keys() if exact(reg)]
    for reg in checked:
        # up to the sign of a zero where a def'd zero meets Mesa's folding (same_bits)
        same = same_bits(shader, ref[reg], gl[reg])
        assert same.all(), f"{reg} on {target}:\n{shader.text()}\n" + \
            first_differences(ref[reg], gl[reg])
    tally(f"random vs_1_1 exact programs, {target} (bit-identical)", lanes=lanes,
          outputs=len(checked))


def test_vs_1_1_zero_sign_from_a_defd_zero_is_the_only_exception(gl_renderer):
    # --hypothesis-seed=102: r1.y = dp4(c0, c1) with c1 def'd 0 and c0 < 0 is four -0
    # products, -0 in IEEE and on the interpreter; Mesa folds the inlined literal and gives
    # +0 on every target, glsl450's precise included.  The same program with c1 a uniform
    # zero (nothing to fold) keeps the sign: the interpreter's -0 is the IEEE answer, and
    # the exception of same_bits is needed only for the def.
    from gl_engines import defines_a_zero
    body = "m4x4 r1, c0, c0\nmov oPos, r1\n"
    defd = ps2asm.parse("vs_1_1\ndcl_position v0\ndef c1, 0, 0, 0, 0\n" + body)
    loose = ps2asm.parse("vs_1_1\ndcl_position v0\n" + body)
    assert defines_a_zero(defd) and not defines_a_zero(loose)
    c0 = np.float32([-1, -2, -3, -4])
    rows = {"c2": np.float32([1, 2, 3, 4]), "c3": np.float32([-4, 3, -2, 1])}
    # exact small-integer sums: 1+4+9+16, four -0 products, -(1+4+9+16), 4-6+6-4 = +0
    want = np.float32([30, -0.0, -30, 0.0])
    inputs = {"v0": np.ones((4, 4), np.float32)}
    for target in targets_where("vertex", "oPos", True):
        for shader, constants in ((defd, {"c0": c0, **rows}),
                                  (loose, {"c0": c0, "c1": np.zeros(4, np.float32), **rows})):
            ref, gl = both(shader, inputs, constants, None, target=target)
            np.testing.assert_array_equal(bits(ref["oPos"]), bits(np.broadcast_to(want, (4, 4))))
            assert same_bits(shader, ref["oPos"], gl["oPos"]).all(), target
            if shader is loose:
                np.testing.assert_array_equal(bits(gl["oPos"]), bits(ref["oPos"]))


SEED_237 = "ps_1_3\ntex t0\ntexm3x2pad t1, t0\ntexm3x2depth t2, t0\nmov r0, t2_bx2\n"


def test_texm3x2depth_within_its_per_lane_bound(gl_renderer):
    # The example the property found (input seed 237, glsl330, ieee): r0 5 ulps off, beyond
    # the fixed 4, on a lane where w is small beside its terms.  Every lane's depth must lie
    # within _depth_bounds (the derivation, checked on all 256 lanes, not only the bad
    # one), and the property's comparison must pass with it.
    shader = ps2asm.parse(SEED_237)
    inputs, constants, textures = _pixel_arguments("ps_1_3", np.random.default_rng(237))
    ref, gl = both(shader, inputs, constants, textures, target="glsl330", profile="ieee")
    want = ref["oDepth"][:, 0].astype(np.float64)
    err = np.abs(gl["oDepth"][:, 0].astype(np.float64) - want)
    bound = _depth_bounds(shader, (inputs, constants, textures), np.arange(want.size))
    assert (err <= bound).all()
    colour = np.abs(gl["oC0"].astype(np.float64) - ref["oC0"]).max(-1)
    assert colour.max() > 4 * 2.0 ** -23  # the lane that needs the per-lane bound
    assert (colour <= 4 * bound).all()
    _compare_pixel(ref, gl, shader, "glsl330", exact=False,
                   run=(inputs, constants, textures))
