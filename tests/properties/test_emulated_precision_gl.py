"""Precision emulation: GLSL emitted with ``emulate="fp16"``/``"fp24"`` on llvmpipe against the
interpreter run at ``precision="fp16"``/``"fp24"`` with the same profile: bit for bit.

The emitter rounds every register write, elementary step and input/constant read the way the
interpreter does, and its rounding helpers are exact integer code on llvmpipe, so nothing is
left to a tolerance.  Inputs are kept away from float32 denormals, which llvmpipe flushes in
arithmetic (a difference only in the sign of a zero, documented by the emitter).
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ps2asm import Texture

from ._engines import EMULATING_TARGETS, bits, both, first_differences, shader_file
from ._floats import frame_boundaries, near_points

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def hologram(root):
    return shader_file(root, "hologram.psh")


@given(precision=st.sampled_from(["fp16", "fp24"]), target=st.sampled_from(EMULATING_TARGETS),
       n=st.sampled_from([2, 3, 4, 8, 16]), blend=st.sampled_from([0.0, 1.0]),
       seed=st.integers(0, 2**32 - 1))
def test_hologram_emulated_precision_bit_identical(gl_renderer, hologram, tally, precision,
                                                   target, n, blend, seed):
    rng = np.random.default_rng(seed)
    dp = np.concatenate([near_points(frame_boundaries(n), 4), rng.random(1024, np.float32)])
    t0 = np.zeros((dp.size, 4), np.float32)
    t0[:, :2] = rng.random((dp.size, 2), np.float32)
    t1 = np.zeros((dp.size, 4), np.float32)
    t1[:, 0] = dp
    img = rng.integers(0, 256, (64, 64, 4), dtype=np.uint8)
    tex = Texture((img / 255).astype(np.float32), format="rgba32f", address="clamp")
    ref, gl = both(hologram, {"t0": t0, "t1": t1}, {"c0": (n, 0, 0, 0), "c1": (blend, 0, 0, 0)},
                   {"s0": tex}, target=target, precision=precision, emulate=precision)
    same = (bits(ref["oC0"]) == bits(gl["oC0"])).all(axis=-1)
    tally(f"hologram emulated {precision} (bit-identical)", lanes=same.size)
    assert same.all(), f"{precision} {target} N={n} blend={blend}: " + first_differences(
        ref["oC0"], gl["oC0"])
