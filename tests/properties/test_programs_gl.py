"""Random programs: interpreter (fp32, "ieee") against their GLSL on llvmpipe.

* Programs made only of exact operations must agree bit for bit (llvmpipe's + - * / floor
  min max are IEEE float32, it never fuses, and the emitter writes dot products out).
* Each inexact operation, alone on random inputs, stays within a stated ULP bound.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ps2asm

from gl_engines import FP32_TARGETS, bits, both, first_differences

pytestmark = pytest.mark.gl

# Exact in float32 on both engines (see the module docstring).
EXACT_OPS = ("mov", "add", "sub", "mul", "mad", "abs", "min", "max", "cmp", "frc", "rcp",
             "dp3", "dp4", "dp2add", "slt", "sge", "sgn", "crs", "m4x4", "m4x3", "m3x4",
             "m3x3", "m3x2")


def _strategies():
    try:
        from ps2asm.testing import strategies
    except ImportError as exc:
        pytest.skip(f"ps2asm.testing.strategies is not importable yet: {exc}")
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


@st.composite
def exact_programs(draw):
    strategies = _strategies()
    profile = draw(st.sampled_from(["ps_2_0", "vs_2_0"]))
    return draw(strategies.programs(profile=profile, ops=EXACT_OPS))


@given(program=exact_programs(), target=st.sampled_from(FP32_TARGETS),
       seed=st.integers(0, 2**32 - 1))
def test_exact_programs_bit_identical(gl_renderer, tally, program, target, seed):
    shader = _as_shader(program)
    inputs, constants, textures = _random_arguments(shader, np.random.default_rng(seed))
    ref, gl = both(shader, inputs, constants, textures, target=target)
    live = ~ref.killed
    assert (ref.killed == gl.killed).all(), "killed masks differ"
    tally("random exact programs (bit-identical)", lanes=int(live.sum()))
    for reg in ref.keys():
        if reg == "oDepth":  # GL clamps gl_FragDepth to [0, 1]
            want = np.clip(ref[reg][..., :1], 0, 1)
            got = gl[reg][..., :1]
        else:
            want, got = ref[reg], gl[reg]
        same = bits(want[live]) == bits(got[live])
        assert same.all(), f"{reg} on {target}:\n{shader.text()}\n" + first_differences(
            ref[reg][live], gl[reg][live])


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
    from ps2asm.testing.ulp import ulp_distance
    body, ulps, (lo, hi) = INEXACT[op]
    text = f"ps_2_0\ndcl t0\n{body.format(x='t0')}\nmov oC0, r0\n"
    shader = ps2asm.parse(text)
    rng = np.random.default_rng(hash(op) % 2**32)
    t0 = rng.uniform(lo, hi, (4096, 4)).astype(np.float32)
    ref, gl = both(shader, {"t0": t0}, None, None, target=target)
    dist = ulp_distance(ref["oC0"], gl["oC0"], "fp32")
    tally(f"single {op} (bound {ulps} ulps)", lanes=t0.shape[0],
          exact=int((dist == 0).all(axis=-1).sum()))
    assert dist.max() <= ulps, f"{op} {target}: {int(dist.max())} ulps"
