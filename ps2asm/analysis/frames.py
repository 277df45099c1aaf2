"""The hologram contract's exact answers, shared by the stability sweep and the deviation
tracer: which frame a DP selects (in exact arithmetic), which frame a lookup's coordinates
read, and a sampler that records those coordinates."""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..interp.textures import Texture
from ..numerics.formats import Format
from ..numerics.ulp import ulp_of

LOOKUP_OFFSETS = (0, -1, 1)          # hologram contract: texld of k, k-1, k+1 in that order
WINDOW_ULPS = 2                      # "a DP within 2 ULPs of the format" (see stability.py)


class CoordinateProbe(Texture):
    """A texture that records the coordinates of every lookup (in call order) and samples a
    tiny constant texel, so the run's cost is the shader's, not the atlas's."""

    def __init__(self, data: np.ndarray | None = None) -> None:
        super().__init__(np.zeros((2, 2, 4), np.float32) if data is None else data,
                         address="clamp")
        self.calls: list[np.ndarray] = []

    def sample(self, coords: npt.ArrayLike, lod: npt.ArrayLike | None = None,
               out_dtype: npt.DTypeLike = np.float32) -> np.ndarray:
        self.calls.append(np.array(coords, np.float64))
        return super().sample(coords, lod=lod, out_dtype=out_dtype)

    def lookups(self, count: int, lanes: int) -> list[np.ndarray]:
        """Coordinates per lookup: the interpreter runs every texld once per tile, in program
        order, tile after tile (ps_2_0 has no dynamic flow control)."""
        if len(self.calls) % count:
            raise RuntimeError(f"{len(self.calls)} lookups recorded for {count} texld")
        out = [np.concatenate(self.calls[j::count]) for j in range(count)]
        if any(len(c) != lanes for c in out):
            raise RuntimeError("recorded lookups do not cover the lanes")
        return out


def exact_whole(dp: np.ndarray, n: int) -> np.ndarray:
    """floor(clamp(dp, 0, 1) * N^2), exactly: dp carries at most 26 significant bits here
    and N^2 at most 16, so the float64 product is exact.  N^2 at DP = 1 (the contract clamps
    k and each neighbour afterwards, so k-1 at DP = 1 is the last frame too)."""
    d = np.clip(np.asarray(dp, np.float64), 0.0, 1.0)
    return np.floor(d * (n * n)).astype(np.int64)


def exact_frame(dp: np.ndarray, n: int, offset: int = 0) -> np.ndarray:
    """The frame of lookup k + offset: clamp(floor(clamp(dp, 0, 1) * N^2) + offset)."""
    return np.clip(exact_whole(dp, n) + offset, 0, n * n - 1)


def exact_fraction(dp: np.ndarray, n: int) -> np.ndarray:
    x = np.clip(np.asarray(dp, np.float64), 0.0, 1.0) * (n * n)
    return x - np.floor(x)


def window(dp: np.ndarray, fmt: str | Format) -> np.ndarray:
    """Half-width of the DP interval whose frames count as boundary rounding, per lane (0 for
    the float64 reference: its products of float32 DP are exact)."""
    if isinstance(fmt, str) and fmt == "ref":
        return np.zeros(dp.shape)
    return WINDOW_ULPS * ulp_of(np.asarray(dp, np.float64), fmt)


def selected(coords: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frame, row, column) a lookup reads: clamp addressing keeps rows/columns in range; a
    NaN coordinate selects nothing (-1)."""
    u, v = coords[:, 0], coords[:, 1]
    bad = ~(np.isfinite(u) & np.isfinite(v))
    with np.errstate(all="ignore"):
        col = np.clip(np.floor(np.nan_to_num(u) * n), 0, n - 1).astype(np.int64)
        row = np.clip(np.floor(np.nan_to_num(v) * n), 0, n - 1).astype(np.int64)
    col[bad] = -1
    row[bad] = -1
    return np.where(bad, -1, row * n + col), row, col
