"""The hologram pixel shader: interpreter (fp32, profile "ieee") against its GLSL on llvmpipe.

Every instruction of hologram.psh is exact in float32 on both engines (add, mul, mad unfused,
min, max, frc = x - floor(x), rcp = IEEE division), so with an atlas both engines read the
same way the outputs must match bit for bit: no lane is allowed to differ, not even at a
frame boundary.  The only way the engines read texels differently is llvmpipe's UNORM8
conversion, float32(k) * float32(1/255) (1 ulp above the correctly rounded k/255 that the
interpreter returns for 126 of the 256 byte values): the bit-identity property therefore
samples an RGBA32F copy of the byte atlas, and the RGBA8 and bilinear cases carry bounds.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ps2asm import Texture

from gl_engines import FP32_TARGETS, bits, both, first_differences, shader_file
from gl_floats import frame_boundaries, near_points, unit_float32

pytestmark = pytest.mark.gl

NS = (2, 3, 4, 8, 16)
ATLAS = 64  # texels per side: a power of two, so u * 64 is exact in float32 on both sides


def hologram():
    return shader_file("hologram.psh")


def atlas_bytes(n: int, seed: int) -> np.ndarray:
    """Random bytes: any texel picked differently shows up (a smooth atlas could hide it)."""
    return np.random.default_rng(seed).integers(0, 256, (ATLAS, ATLAS, 4), dtype=np.uint8)


def lanes(n: int, seed: int, extra) -> dict[str, np.ndarray]:
    """t0 = uv, t1.x = DP: every float32 within 4 ulps of each k/N^2 (0 and 1 included),
    with random uv (some within 4 ulps of 0 and 1), plus uniform random lanes."""
    rng = np.random.default_rng(seed)
    dp_edges = near_points(frame_boundaries(n), 4)
    uv_edges = near_points([0.0, 1.0], 4)
    dp = np.concatenate([dp_edges, rng.random(2048, dtype=np.float32),
                         np.array([e[0] for e in extra], np.float32)])
    count = dp.size
    uv = rng.random((count, 2), dtype=np.float32)
    pick = rng.random((count, 2)) < 0.15
    uv[pick] = rng.choice(uv_edges, size=int(pick.sum()))
    if extra:
        uv[-len(extra):] = np.array([e[1:] for e in extra], np.float32)
    t0 = np.zeros((count, 4), np.float32)
    t0[:, :2] = uv
    t1 = np.zeros((count, 4), np.float32)
    t1[:, 0] = dp
    return {"t0": t0, "t1": t1}


def hologram_case(n, blend, seed, extra, fmt, filt):
    img = atlas_bytes(n, seed)
    data = img if fmt == "rgba8" else (img.astype(np.float64) / 255).astype(np.float32)
    tex = Texture(data, format=fmt, filter=filt, address="clamp")
    return (lanes(n, seed, extra), {"c0": (n, 0, 0, 0), "c1": (blend, 0, 0, 0)}, {"s0": tex})


explicit_lanes = st.lists(st.tuples(unit_float32(tuple(frame_boundaries(4))),
                                    unit_float32(), unit_float32()), max_size=8)


@given(n=st.sampled_from(NS), blend=st.sampled_from([0.0, 1.0]),
       target=st.sampled_from(FP32_TARGETS), seed=st.integers(0, 2**32 - 1),
       extra=explicit_lanes)
def test_hologram_bit_identical_with_point_sampling(gl_renderer, tally, n, blend,
                                                    target, seed, extra):
    inputs, constants, textures = hologram_case(n, blend, seed, extra, "rgba32f", "point")
    ref, gl = both(hologram(), inputs, constants, textures, target=target)
    assert not gl.killed.any() and not ref.killed.any()
    same = bits(ref["oC0"]) == bits(gl["oC0"])
    tally("hologram point rgba32f (bit-identical)", lanes=same.shape[0])
    assert same.all(), f"N={n} blend={blend} {target}: " + first_differences(ref["oC0"],
                                                                              gl["oC0"])


# Bounds, in float32 ULPs at 1.0 (2^-23), for the cases that cannot be bit-identical:
# * RGBA8 point: each texel read differs by at most 1 ulp (llvmpipe's k * (1/255)); the blend
#   weights sum to 1, so the blended colour moves by at most 1 ulp(1.0) plus the rounding
#   of three products and two sums taken on different operands: 4 ulps.
# * RGBA32F bilinear: llvmpipe's float filtering is within 1.8e-7 (= 1.5 ulps) of a float
#   bilinear (measured, /work/shared/notes/headless-gl.md); after the blend: 4 ulps.
# * RGBA8 bilinear: llvmpipe filters bytes with 8-bit weights, within 1.8/255 of a float
#   bilinear (same notes): bound 2/255 absolute.
BOUNDS = {("rgba8", "point"): 4 * 2.0**-23, ("rgba32f", "linear"): 4 * 2.0**-23,
          ("rgba8", "linear"): 2 / 255}


@given(n=st.sampled_from(NS), blend=st.sampled_from([0.0, 1.0]),
       case=st.sampled_from(sorted(BOUNDS)), target=st.sampled_from(FP32_TARGETS),
       seed=st.integers(0, 2**32 - 1), extra=explicit_lanes)
def test_hologram_within_bounds_for_bytes_and_bilinear(gl_renderer, tally, n, blend,
                                                       case, target, seed, extra):
    fmt, filt = case
    inputs, constants, textures = hologram_case(n, blend, seed, extra, fmt, filt)
    ref, gl = both(hologram(), inputs, constants, textures, target=target)
    err = np.abs(ref["oC0"].astype(np.float64) - gl["oC0"].astype(np.float64))
    tally(f"hologram {fmt} {filt} (bound {BOUNDS[case]:.3g})", lanes=err.shape[0],
          exact=int((err == 0).all(axis=1).sum()))
    assert err.max() <= BOUNDS[case], (
        f"N={n} blend={blend} {fmt}/{filt} {target}: max error {err.max():.3g}; "
        + first_differences(ref["oC0"], gl["oC0"]))


def test_rgba8_point_sampling_is_llvmpipes_unorm_conversion(gl_renderer):
    # Blend 0 shows one texel as is: GL's colour is exactly the interpreter's byte k
    # converted the llvmpipe way, float32(k) * float32(1/255), in every lane.
    inputs, constants, textures = hologram_case(4, 0.0, 7, [], "rgba8", "point")
    ref, gl = both(hologram(), inputs, constants, textures, target="glsl330")
    k = np.rint(ref["oC0"].astype(np.float64) * 255)
    assert np.all(np.abs(ref["oC0"] * 255.0 - k) < 1e-4)  # the interpreter gave k/255
    want = k.astype(np.float32) * np.float32(1 / 255)
    np.testing.assert_array_equal(bits(gl["oC0"]), bits(want))
