"""hologram.psh picks the frames of the seed's mapping, checked against exact arithmetic.

The atlas is a float texture whose texels hold their own (column, row) indices, sampled with
point filtering, so the output names exactly which texel (hence which frame) each lane read.
The expected frame comes from rational arithmetic on the float32 DP value itself:
k = clamp(floor(DP * N^2), 0, N^2 - 1), column k mod N, row floor(k / N).
"""
from fractions import Fraction

import numpy as np
import pytest

import ps2asm

M = 8  # texels per frame side


def coordinate_atlas(n):
    size = n * M
    j, i = np.mgrid[0:size, 0:size].astype(np.float32)
    return np.stack([i, j, np.zeros_like(i), np.ones_like(i)], -1)


def boundary_dps(n, rng):
    """float32 DP values: every frame boundary k/N^2 and row boundary j/N with their float32
    neighbours (4 ulps each side), 0, 1, and random values in [0, 1]."""
    edges = {Fraction(k, n * n) for k in range(n * n + 1)} | {Fraction(j, n) for j in range(n + 1)}
    vals = []
    for e in edges:
        x = np.float32(float(e))
        for _ in range(4):
            x = np.nextafter(x, np.float32(-1))
        for _ in range(9):
            vals.append(x)
            x = np.nextafter(x, np.float32(2))
    vals += list(rng.random(300, dtype=np.float32))
    return np.clip(np.array(vals, np.float32), 0, 1)


def exact_frame(dp: np.float32, n: int) -> tuple[int, Fraction]:
    x = Fraction(float(dp)) * n * n
    fl = x.numerator // x.denominator
    return min(max(fl, 0), n * n - 1), x - fl


@pytest.fixture(scope="module")
def hologram(root):
    return ps2asm.load(root / "shaders" / "hologram.psh")


def run(hologram, n, dp, uv_texel, blend):
    uv = (np.asarray(uv_texel, np.float32) + 0.5) / M  # centre of a texel inside the frame
    t0 = np.broadcast_to(uv, (len(dp), 2))
    res = hologram.run(inputs={"t0": t0, "t1": dp[:, None]},
                       constants={"c0": (n, 0, 0, 0), "c1": (blend, 0, 0, 0)},
                       textures={"s0": ps2asm.Texture(coordinate_atlas(n), address="clamp")},
                       precision="ref")
    return res["oC0"]


@pytest.mark.parametrize("n", range(2, 9))
def test_single_lookup_selects_the_exact_frame(hologram, n):
    rng = np.random.default_rng(n)
    dp = boundary_dps(n, rng)
    out = run(hologram, n, dp, (3, 5), 0)
    for d, (ci, ri, _, a) in zip(dp, out):
        k, _ = exact_frame(d, n)
        assert (int(ci), int(ri)) == ((k % n) * M + 3, (k // n) * M + 5), (float(d), k)
        assert a == 1.0


@pytest.mark.parametrize("n", range(2, 9))
def test_blend_weights_neighbour_frames_as_specified(hologram, n):
    rng = np.random.default_rng(100 + n)
    dp = boundary_dps(n, rng)
    out = run(hologram, n, dp, (2, 6), 1)
    last = n * n - 1
    for d, got in zip(dp, out):
        k, f = exact_frame(d, n)
        raw = int(Fraction(float(d)) * n * n // 1)
        frames = [k, min(max(raw - 1, 0), last), min(max(raw + 1, 0), last)]
        w_prev = max(Fraction(0), Fraction(1, 2) - f)
        w_next = max(Fraction(0), f - Fraction(1, 2))
        weights = [1 - w_prev - w_next, w_prev, w_next]
        col = sum(w * ((fr % n) * M + 2) for w, fr in zip(weights, frames))
        row = sum(w * ((fr // n) * M + 6) for w, fr in zip(weights, frames))
        # float64 rounding of three products and two sums of values below 8*16 = 128:
        # a few float64 ulps of 128
        assert abs(got[0] - float(col)) <= 1e-12 and abs(got[1] - float(row)) <= 1e-12, \
            (float(d), frames, [float(w) for w in weights], got)
        assert abs(got[3] - 1.0) <= 1e-15
