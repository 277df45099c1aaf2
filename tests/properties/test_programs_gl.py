"""Random programs: interpreter (fp32, "ieee") against their GLSL on llvmpipe.

* Programs made only of exact operations must agree bit for bit (llvmpipe's + - * / floor
  min max are IEEE float32, it never fuses, and the emitter writes dot products out) on
  every output the emitter protects from Mesa's inexact rewrites (``exact_outputs``:
  everything in glsl450; colours in glsl330/es300; gl_Position in glsl330/es100/es300;
  es300 varyings), up to the sign of a zero result in a program that defines a zero (the
  emitter inlines def'd values; Mesa folds arithmetic with a literal 0.0 without keeping
  that sign, even under ``precise``: gl_engines.defines_a_zero).
* The other outputs (glsl110; ES 1.00 fragments; glsl330/ES 1.00 varyings) Mesa may
  refactor: ``dp3 r0.x, c0.x, c0`` became c0.x * (c0.x + c0.y + c0.z) there, 1 ulp away.
  A rewritten sum can cancel differently, so no ULP bound holds for arbitrary signs; the
  property there runs positive programs (no negate, no subtraction, operands 0 or in
  [0.5, 2]) and bounds the difference by the rounding count of each output (gl_rounding).
* Each inexact operation, alone on random inputs, stays within a stated ULP bound.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gl_engines import both, exact_outputs, first_differences, same_bits, targets_where
from gl_rounding import POSITIVE_OPS, relative_bound, rounding_exponents
from hypothesis import assume, example, given
from hypothesis import strategies as st

import ps2asm
from ps2asm.ir import Definition, Instruction

pytestmark = pytest.mark.gl

# Exact in float32 on both engines (see the module docstring).
EXACT_OPS = ("mov", "add", "sub", "mul", "mad", "abs", "min", "max", "cmp", "frc", "rcp",
             "dp3", "dp4", "dp2add", "slt", "sge", "sgn", "crs", "m4x4", "m4x3", "m3x4",
             "m3x3", "m3x2")


def _strategies():
    from ps2asm.testing import strategies
    return strategies


def _as_shader(program):
    if isinstance(program, ps2asm.Shader):
        return program.validated()
    if isinstance(program, str):
        return ps2asm.parse(program)
    return ps2asm.from_program(program)


def _random_arguments(shader, rng, lanes=512):
    """Inputs for every declared input; constants for every c# read; float textures."""
    values = np.concatenate([rng.standard_normal(lanes * 2) * 4,
                             rng.integers(-4, 5, lanes).astype(float) / 2,
                             rng.random(lanes) * 2 - 1])
    inputs = {str(reg): rng.choice(values, (lanes, 4)).astype(np.float32)
              for reg in shader.info.inputs}
    defined = {str(r) for r in shader.info.definitions}
    constants = {f"c{i}": rng.choice(values, 4).astype(np.float32)
                 for i in shader.info.constants_read if f"c{i}" not in defined}
    textures = {}
    for index, kind in shader.info.samplers.items():
        kind = str(kind.value)
        shape = {"2d": (8, 8, 4), "cube": (6, 8, 8, 4), "volume": (4, 8, 8, 4)}[kind]
        textures[f"s{index}"] = ps2asm.Texture(rng.random(shape).astype(np.float32),
                                               kind=kind, format="rgba32f")
    return inputs, constants, textures


STAGES = {"ps_2_0": "fragment", "vs_2_0": "vertex"}
# Registers whose exactness decides the target set: every ps output here is a colour; a vs
# always writes oPos (exact on all targets but glsl110), its varyings only on some.
_KEY_OUTPUT = {"fragment": "oC0", "vertex": "oPos"}
REGRESSION = ("vs_2_0\ndcl_position v0\ndp3 r0.x, c0.x, c0\nmov oPos, c0\n"
              "mov oT0.x, r0.x\n")  # Mesa factored the dp3 on glsl110 (1 ulp)


@st.composite
def exact_cases(draw):
    """(program, target): exact operations, on a target that protects some of its outputs."""
    strategies = _strategies()
    profile = draw(st.sampled_from(sorted(STAGES)))
    stage = STAGES[profile]
    target = draw(st.sampled_from(targets_where(stage, _KEY_OUTPUT[stage], True)))
    # no oDepth (GL clamps it to [0, 1]; ES 1.00 has none), oC1-3, oFog, oPts: the bounds
    # here are for the outputs this property was built around
    return draw(strategies.programs(profile=profile, ops=EXACT_OPS, more_outputs=False)), target


@given(case=exact_cases(), seed=st.integers(0, 2**32 - 1))
@example(case=(REGRESSION, "glsl450"), seed=5)
@example(case=(REGRESSION, "es300"), seed=5)
def test_exact_programs_bit_identical(gl_renderer, tally, case, seed):
    program, target = case
    shader = _as_shader(program)
    stage = STAGES[shader.profile.value]
    inputs, constants, textures = _random_arguments(shader, np.random.default_rng(seed))
    ref, gl = both(shader, inputs, constants, textures, target=target)
    live = ~ref.killed
    assert (ref.killed == gl.killed).all(), "killed masks differ"
    exact = exact_outputs(target, stage)
    checked = [reg for reg in ref.keys() if exact(reg)]
    tally(f"random exact programs, {stage} {target} (bit-identical)",
          lanes=int(live.sum()), outputs=len(checked))
    for reg in checked:
        if reg == "oDepth":  # GL clamps gl_FragDepth to [0, 1]
            want = np.clip(ref[reg][..., :1], 0, 1)
            got = gl[reg][..., :1]
        else:
            want, got = ref[reg], gl[reg]
        # up to the sign of a zero where a def'd zero meets Mesa's folding (same_bits)
        same = same_bits(shader, want[live], got[live])
        assert same.all(), f"{reg} on {target}:\n{shader.text()}\n" + first_differences(
            ref[reg][live], gl[reg][live])


def _positive(program):
    """The program with every negate dropped and every def value v made 0 (v = 0) or
    0.5 + 0.75|v| (in [0.5, 2]): all values stay >= 0 and no product underflows."""
    def src(s):
        return dataclasses.replace(s, negate=False)

    def statement(st_):
        if isinstance(st_, Instruction):
            return dataclasses.replace(st_, srcs=tuple(src(s) for s in st_.srcs))
        if isinstance(st_, Definition) and st_.kind.value == "def":
            values = tuple(0.0 if v == 0 else float(np.float32(0.5 + 0.75 * abs(v)))
                           for v in st_.values)
            return dataclasses.replace(st_, values=values)
        return st_
    return dataclasses.replace(program, statements=tuple(map(statement, program.statements)))


@st.composite
def factoring_cases(draw):
    """(positive program, target) on a target where some of its outputs are unprotected."""
    strategies = _strategies()
    profile = draw(st.sampled_from(sorted(STAGES)))
    stage = STAGES[profile]
    key = "oC0" if stage == "fragment" else "oT0"
    target = draw(st.sampled_from(targets_where(stage, key, False)))
    program = draw(strategies.programs(profile=profile, ops=POSITIVE_OPS, more_outputs=False,
                                       allow_texture=False, allow_flow=False))
    # a vs without varyings (1 in 9) has nothing unprotected but on glsl110
    assume(any(ins.dst is not None and ins.dst.register.file.is_output
               and not exact_outputs(target, stage)(str(ins.dst.register))
               for ins in program.instructions))
    return _positive(program), target


@given(case=factoring_cases(), seed=st.integers(0, 2**32 - 1))
@example(case=(REGRESSION, "glsl110"), seed=5)
def test_positive_programs_within_rounding_bound_where_mesa_factors(gl_renderer, tally,
                                                                    case, seed):
    # The unprotected outputs only (the protected ones are the property above).  Bound per
    # output component: 2 gamma(e) / (1 - gamma(e)) relative, e its rounding count; lanes
    # whose value leaves [2^-100, 2^100] (products of up to 8 steps can) are left out and
    # counted: llvmpipe flushes denormals, and overflow breaks a relative bound.
    program, target = case
    shader = _as_shader(program)
    stage = STAGES[shader.profile.value]
    rng = np.random.default_rng(seed)
    lanes = 512
    inputs = {str(reg): np.where(rng.random((lanes, 4)) < 0.05, 0.0, rng.uniform(
        0.5, 2.0, (lanes, 4))).astype(np.float32) for reg in shader.info.inputs}
    defined = {str(r) for r in shader.info.definitions}
    constants = {f"c{i}": rng.uniform(0.5, 2.0, 4).astype(np.float32)
                 for i in shader.info.constants_read if f"c{i}" not in defined}
    ref, gl = both(shader, inputs, constants, None, target=target)
    exponents = rounding_exponents(shader.program)
    exact = exact_outputs(target, stage)
    worst, skipped, checked = 0.0, 0, 0
    for reg in ref.keys():
        if exact(reg) or reg not in exponents:
            continue
        want = ref[reg].astype(np.float64)
        got = gl[reg].astype(np.float64)
        allowed = relative_bound(exponents[reg])[None, :] * np.abs(want)
        normal = (want == 0) | ((np.abs(want) >= 2.0**-100) & (np.abs(want) <= 2.0**100))
        skipped += int((~normal).sum())
        checked += 1
        err = np.where(normal, np.abs(got - want), 0.0)
        ratio = np.where(err > 0, err / np.maximum(allowed, 1e-300), 0.0)
        worst = max(worst, float(ratio.max()))
        assert (err <= allowed).all(), (
            f"{reg} on {target}: error {err.max():.3g} over the rounding bound (exponents "
            f"{exponents[reg]}):\n{shader.text()}\n" + first_differences(ref[reg], gl[reg]))
    tally(f"random positive programs, {stage} {target} (rounding-count bound)",
          lanes=lanes, outputs=checked, out_of_range=skipped,
          max_percent_of_bound=int(np.ceil(100 * worst)))


# One inexact instruction on random inputs: bound in float32 ULPs of the interpreter's result.
# rsq: llvmpipe's 1/sqrt(x) rounds twice (<= 2 ulps from once-rounded); exp: llvmpipe exp2 is
# within 3 ulps (measured, headless-gl notes); log: log2 94% exact, 2 ulps away from 1.0
# where the result is not tiny; nrm: one rsq and a multiply: 3 ulps; pow: exp2(y*log2|x|)
# on llvmpipe, within 32 ulps (measured) for the moderate arguments used here.
INEXACT = {
    "rsq": ("rsq r0, {x}.x", 2, (0.01, 100.0)),
    "exp": ("exp r0, {x}.x", 3, (-10.0, 10.0)),
    "log": ("log r0, {x}.x", 2, (1.5, 1000.0)),
    "nrm": ("nrm r0, {x}", 3, (-10.0, 10.0)),
    "pow": ("pow r0, {x}.x, {x}.y", 32, (0.5, 4.0)),
}


@pytest.mark.parametrize("op", sorted(INEXACT))
@pytest.mark.parametrize("target", ["glsl330", "es100"])
def test_inexact_ops_within_ulps(gl_renderer, tally, op, target):
    from ps2asm.numerics.ulp import ulp_distance
    body, ulps, (lo, hi) = INEXACT[op]
    text = f"ps_2_0\ndcl t0\n{body.format(x='t0')}\nmov oC0, r0\n"
    shader = ps2asm.parse(text)
    rng = np.random.default_rng(hash(op) % 2**32)
    t0 = rng.uniform(lo, hi, (4096, 4)).astype(np.float32)
    ref, gl = both(shader, {"t0": t0}, None, None, target=target)
    dist = ulp_distance(ref["oC0"], gl["oC0"], "fp32")
    tally(f"single {op}, {target} (bound {ulps} ulps)", lanes=t0.shape[0],
          exact=int((dist == 0).all(axis=-1).sum()))
    assert dist.max() <= ulps, f"{op} {target}: {int(dist.max())} ulps"
