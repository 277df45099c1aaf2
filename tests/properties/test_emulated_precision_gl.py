"""Precision emulation: GLSL emitted with ``emulate="fp16"``/``"fp24"`` on llvmpipe against the
interpreter run at ``precision="fp16"``/``"fp24"`` with the same profile: bit for bit.

The emitter rounds every register write, elementary step and input/constant read the way the
interpreter does, and its rounding helpers are exact integer code on llvmpipe, so nothing is
left to a tolerance.  Inputs are kept away from float32 denormals, which llvmpipe flushes in
arithmetic (a difference only in the sign of a zero, documented by the emitter).
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from gl_engines import EMULATING_TARGETS, bits, both, first_differences, shader_file
from gl_floats import frame_boundaries, near_points
from hypothesis import example, given
from hypothesis import strategies as st

import ps2asm
from ps2asm import Texture

pytestmark = pytest.mark.gl


def hologram():
    return shader_file("hologram.psh")


@given(precision=st.sampled_from(["fp16", "fp24"]), target=st.sampled_from(EMULATING_TARGETS),
       n=st.sampled_from([2, 3, 4, 8, 16]), blend=st.sampled_from([0.0, 1.0]),
       seed=st.integers(0, 2**32 - 1))
@example(precision="fp24", target="glsl330", n=2, blend=1.0, seed=0)  # the double rounding
def test_hologram_emulated_precision_bit_identical(gl_renderer, tally, precision,
                                                   target, n, blend, seed):
    rng = np.random.default_rng(seed)
    dp = np.concatenate([near_points(frame_boundaries(n), 4), rng.random(1024, np.float32)])
    t0 = np.zeros((dp.size, 4), np.float32)
    t0[:, :2] = rng.random((dp.size, 2), np.float32)
    t1 = np.zeros((dp.size, 4), np.float32)
    t1[:, 0] = dp
    img = rng.integers(0, 256, (64, 64, 4), dtype=np.uint8)
    tex = Texture((img / 255).astype(np.float32), format="rgba32f", address="clamp")
    constants = {"c0": (n, 0, 0, 0), "c1": (blend, 0, 0, 0)}
    ref, gl = both(hologram(), {"t0": t0, "t1": t1}, constants, {"s0": tex}, target=target,
                   precision=precision, emulate=precision)
    same = (bits(ref["oC0"]) == bits(gl["oC0"])).all(axis=-1)
    tally(f"hologram emulated {precision}, {target} (bit-identical)", lanes=same.size)
    assert same.all(), f"{precision} {target} N={n} blend={blend}: " + first_differences(
        ref["oC0"], gl["oC0"])


# Found by the property above (hologram.psh, N = 2, blend 1, seed 0): `mul r0, r0, r8.x` with
# r0.w = fp24 0x3e5b5b and r8.x = fp24 0x3e85d7.  The exact product is 67706.5008 fp24 ulps
# (rounds up: the interpreter's 0.5165634); its float32 rounding is 67706.5 exactly, a tie
# that rounding the float32 product to even would get wrong (0.5165558).  The emitter now
# rounds the float32 product together with its exact error (Dekker's product), once.
@pytest.mark.parametrize("target", EMULATING_TARGETS)
def test_fp24_product_rounds_once(gl_renderer, target):
    shader = ps2asm.parse(  # a ps_2_0 instruction reads one t# register: copy t1 first
        "ps_2_0\ndcl t0\ndcl t1\nmov r1, t1\nmul r0, t0, r1\nmov oC0, r0\n")
    a = float(Fraction(1) + Fraction(0x5b5b, 65536)) / 2  # fp24 0x3e5b5b
    b = float(Fraction(1) + Fraction(0x85d7, 65536)) / 2  # fp24 0x3e85d7
    inputs = {"t0": np.array([[a, 0, 0, 0]]), "t1": np.array([[b, 0, 0, 0]])}
    ref, gl = both(shader, inputs, None, None, target=target, precision="fp24",
                   emulate="fp24")
    exact = Fraction(a) * Fraction(b)  # 67706.5008 ulps of 2^-17: rounds up
    assert ref["oC0"][0, 0] == float(Fraction(67707, 2**17)) == float(
        round(exact * 2**17) / Fraction(2**17))
    assert gl["oC0"][0, 0] == ref["oC0"][0, 0]
