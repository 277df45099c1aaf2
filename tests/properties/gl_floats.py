"""Float32 values that sit on, or a few ULPs either side of, chosen boundaries.

Used by the GL agreement properties: a frame boundary k/N^2 is where frc/floor of DP*N^2
flip, so that is where two engines that round differently would part.
"""
from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def step_ulps(x, k) -> np.ndarray:
    """``x`` moved ``k`` float32 steps (k < 0 goes down), elementwise; ±0 handled."""
    x = np.asarray(x, dtype=np.float32)
    k = np.asarray(k, dtype=np.int64)
    bits = x.view(np.int32).astype(np.int64)
    ordered = np.where(bits < 0, -(bits & 0x7FFFFFFF), bits)  # -0 and +0 both map to 0
    moved = ordered + k
    back = np.where(moved < 0, (-moved) | (1 << 31), moved)
    return back.astype(np.uint32).view(np.float32).reshape(x.shape)


def near_points(points, ulps: int = 4, lo: float = 0.0, hi: float = 1.0) -> np.ndarray:
    """Every float32 within ``ulps`` steps of each point (the point's float32 included),
    kept inside [lo, hi]."""
    base = np.asarray(points, dtype=np.float64).astype(np.float32)
    out = np.concatenate([step_ulps(base, k) for k in range(-ulps, ulps + 1)])
    return out[(out >= lo) & (out <= hi)]


def frame_boundaries(n: int) -> np.ndarray:
    """k / N^2 for k = 0 .. N^2 (0 and 1 included)."""
    return np.arange(n * n + 1, dtype=np.float64) / (n * n)


def unit_float32(boundaries=(0.0, 1.0), ulps: int = 4):
    """A float32 in [0, 1]: uniform, or within ``ulps`` of one of ``boundaries``."""
    near = st.tuples(st.sampled_from(list(boundaries)), st.integers(-ulps, ulps)).map(
        lambda p: float(np.clip(step_ulps(np.float32(p[0]), p[1]), 0.0, 1.0)))
    return st.one_of(st.floats(0.0, 1.0, width=32), near)
