"""v# colour inputs quantised to 8-bit UNORM on llvmpipe, exactly: round(x * 255) / 255.

A float32 x * 255 can round onto a .5 tie and then round the wrong way (the emitted
``floor(x * 255.0 + 0.5)`` and ``roundEven(x * 255.0)`` did, 128 of the values below on
every target; the SM1 agreement property met one in about one run in ten).  The inputs are
every float32 within 12 ulps of each tie (k + 0.5) / 255, and random values; the reference
is exact arithmetic (float64 holds x * 255 exactly for float32 x).
"""
from __future__ import annotations

import numpy as np
import pytest

import ps2asm
from ps2asm.gl import run_glsl
from ps2asm.glsl import TARGETS, emit

pytestmark = pytest.mark.gl


def near_ties(ulps: int = 12) -> np.ndarray:
    ties = ((np.arange(255) + 0.5) / 255).astype(np.float32)
    out, up, down = [ties], ties.copy(), ties.copy()
    for _ in range(ulps):
        up, down = np.nextafter(up, np.float32(2)), np.nextafter(down, np.float32(-2))
        out += [up, down]
    rng = np.random.default_rng(5)
    out += [rng.random(1024, dtype=np.float32), np.array([0, 1], np.float32)]
    flat = np.concatenate(out)
    return np.resize(flat, (-(-flat.size // 4), 4)).astype(np.float32)  # (lanes, 4)


def fixed_nv2x(n: np.ndarray) -> np.ndarray:
    """n / 255 in nv2x's ps_1_x format (8 fraction bits, toward zero, [-1, 1]): n * 256 / 255
    is an integer only for n = 0 and 255, so the float32 step cannot move the floor."""
    return (np.minimum(np.floor(n * 256 / 255), 256) / 256).astype(np.float32)


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_colour_inputs_round_to_8_bits_exactly(gl_renderer, target):
    shader = ps2asm.parse("ps_1_1\nmov r0, v0\n")
    v0 = near_ties()
    want = fixed_nv2x(np.rint(v0.astype(np.float64) * 255))
    interp = shader.run({"v0": v0}, profile="nv2x")["oC0"]
    np.testing.assert_array_equal(interp, want)  # the reference engine agrees
    module = emit(shader, target, profile="nv2x")
    got = run_glsl(module, {"v0": v0}, target=target, profile="nv2x")["oC0"]
    bad = np.nonzero((got != want).any(axis=1))[0]
    assert bad.size == 0, f"{bad.size} lanes differ, first v0 {v0[bad[:3]].tolist()}"
