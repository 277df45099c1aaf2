"""Building a texture's stored levels: shape checks, format conversion, D3D9 channel
defaults and box-filtered mip chains.  Every level comes out as (L, H, W, 4) in the storage
dtype (uint8, float16 or float32), L = 1 for 2d, 6 for cube, D for volume textures, as a view
into one store that holds the whole chain.

Memory: the store is the only full-size array (RGBA8: 4 bytes per texel, 4/3 of that with
mips); conversion and mip filtering work in float64 bands of at most ``BAND_BYTES``.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..diagnostics import UsageError

STORE_DTYPE: dict[str, np.dtype[Any]] = {
    "rgba8": np.dtype(np.uint8), "rgba16f": np.dtype(np.float16), "rgba32f": np.dtype(np.float32)}


def _bad(message: str) -> UsageError:
    return UsageError("texture", message)


def to_array(data: Any, kind: str) -> np.ndarray:  # an array, a nested list or a PIL image
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow is a dependency
        Image = None  # type: ignore[assignment]  # (the module, or None without Pillow)
    if Image is not None and isinstance(data, Image.Image):
        if kind != "2d":
            raise _bad(f"a PIL image can only make a 2d texture, not {kind!r}")
        return np.asarray(data.convert("RGBA"), dtype=np.uint8)
    if not isinstance(data, np.ndarray):
        raise _bad(f"texture data must be a numpy array or a PIL image, got {type(data).__name__}")
    if data.dtype not in (np.uint8, np.float16, np.float32, np.float64):
        raise _bad(f"texture data must be uint8, float16, float32 or float64, got {data.dtype}")
    return data


def with_channels(arr: np.ndarray, kind: str, what: str) -> np.ndarray:
    """Shape-check and append the channel axis: 2d -> (1, H, W, C), cube/volume -> (L, H, W, C)."""
    base = 2 if kind == "2d" else 3
    if arr.ndim == base:
        arr = arr[..., None]
    if arr.ndim != base + 1:
        want = {"2d": "(H, W, C) or (H, W)", "cube": "(6, S, S, C) or (6, S, S)",
                "volume": "(D, H, W, C) or (D, H, W)"}[kind]
        raise _bad(f"{what} for a {kind} texture must have shape {want}, got {arr.shape}")
    if not 1 <= arr.shape[-1] <= 4:
        raise _bad(f"{what} must have 1 to 4 channels, got {arr.shape[-1]}")
    if min(arr.shape[:-1]) < 1:
        raise _bad(f"{what} has an empty dimension: {arr.shape}")
    if kind == "2d":
        arr = arr[None]
    elif kind == "cube" and (arr.shape[0] != 6 or arr.shape[1] != arr.shape[2]):
        raise _bad(f"{what} for a cube texture must be 6 square faces (6, S, S, C), "
                   f"got {arr.shape}")
    return arr


def convert(arr: np.ndarray, fmt: str) -> np.ndarray:
    """Data in any accepted dtype -> the storage dtype of ``fmt`` (still 1..4 channels)."""
    if fmt == "rgba8":
        if arr.dtype == np.uint8:
            return arr
        # UNORM conversion: clamp to [0, 1], round to nearest (NaN -> 0).
        scaled = np.nan_to_num(np.clip(arr.astype(np.float64), 0.0, 1.0), nan=0.0) * 255.0
        return np.rint(scaled).astype(np.uint8)
    if arr.dtype == np.uint8:
        arr = arr.astype(np.float64) / 255.0
    stored: np.ndarray = arr.astype(STORE_DTYPE[fmt])
    return stored


def fill_channels(arr: np.ndarray, fmt: str) -> np.ndarray:
    """Expand to 4 channels with D3D9's defaults for formats with fewer (sm2-reference §6.3).

    1 channel: uint8 reads as L8 -> (L, L, L, 1); a float one reads as R16F/R32F -> (R, 1, 1, 1).
    2 channels -> (R, G, 1, 1) as G16R16(F); 3 channels -> (R, G, B, 1) as R8G8B8 / X8R8G8B8.
    """
    c = arr.shape[-1]
    if c == 4:
        return np.array(arr, order="C")  # a copy: the caller's array stays theirs (and writable)
    one = 255 if arr.dtype == np.uint8 else 1.0
    out = np.full(arr.shape[:-1] + (4,), one, dtype=arr.dtype)
    if c == 1 and fmt == "rgba8":
        out[..., :3] = arr
    else:
        out[..., :c] = arr
    return out


BAND_BYTES = 32 << 20   # float64 working set of one band of rows (conversion, mip filter)


def _band_rows(row_bytes: int) -> int:
    return max(1, BAND_BYTES // max(1, row_bytes))


def _box_taps(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The exact box filter from n texels to m = max(1, n // 2): output texel i covers the
    source range [i n/m, (i + 1) n/m) and weighs each source texel by its overlap times m/n.
    Returns (m, K) source indices and weights, K <= 3 taps (unused taps weigh 0)."""
    edges = np.arange(m + 1, dtype=np.float64) * n / m
    first = np.floor(edges[:-1]).astype(np.int64)
    k = 3 if n % m else n // m
    src = np.minimum(first[:, None] + np.arange(k), n - 1)
    overlap = np.clip(np.minimum(edges[1:, None], src + 1.0) - np.maximum(edges[:-1, None], src),
                      0.0, None)
    overlap[:, 1:][src[:, 1:] == src[:, :-1]] = 0.0   # a tap clipped onto the last texel
    return src, overlap * (m / n)


def _box_axis(a: np.ndarray, axis: int, taps: tuple[np.ndarray, np.ndarray],
              rows: slice = slice(None), first: int = 0) -> np.ndarray:
    """Box-filter one axis of ``a`` (float64) with ``taps`` (from _box_taps), for the output
    texels ``rows``; ``a`` holds the source texels from index ``first`` on."""
    src, weight = taps[0][rows], taps[1][rows]
    shape = [1] * a.ndim
    shape[axis] = len(src)
    out: Any = None
    for k in range(src.shape[1]):
        term = np.take(a, src[:, k] - first, axis=axis) * weight[:, k].reshape(shape)
        out = term if out is None else out + term
    filtered: np.ndarray = out
    return filtered


def _next_level(level: np.ndarray, out: np.ndarray, kind: str) -> None:
    """Box-filter ``level`` ((L, H, W, 4), storage dtype) into ``out`` (the next level), in
    bands of output rows, so no float64 copy of a whole level is made."""
    layers, h, w = level.shape[:3]
    lo, ho, wo = out.shape[:3]
    tl = _box_taps(layers, lo) if kind == "volume" else None
    th = _box_taps(h, ho) if ho != h else None
    tw = _box_taps(w, wo) if wo != w else None
    band = _band_rows(layers * w * 4 * 8 * 3)
    for r0 in range(0, ho, band):
        r1 = min(ho, r0 + band)
        if th is None:
            s0, s1 = r0, r1
        else:
            s0, s1 = int(th[0][r0:r1].min()), int(th[0][r0:r1].max()) + 1
        a = level[:, s0:s1].astype(np.float64)
        if th is not None:
            a = _box_axis(a, 1, th, slice(r0, r1), s0)
        if tw is not None:
            a = _box_axis(a, 2, tw)
        if tl is not None and lo != layers:
            a = _box_axis(a, 0, tl)
        if level.dtype == np.uint8:
            out[:, r0:r1] = np.floor(a + 0.5)
        else:
            out[:, r0:r1] = a


def _level_shape(shape: tuple[int, ...], kind: str) -> tuple[int, int, int]:
    layers, h, w = shape[:3]
    if kind == "volume":
        layers = max(1, layers // 2)
    return (layers, max(1, h // 2), max(1, w // 2))


def _write_level(out: np.ndarray, arr: np.ndarray, fmt: str) -> None:
    """Convert ``arr`` ((L, H, W, C), any accepted dtype) into ``out`` ((L, H, W, 4), the
    storage dtype), in bands of rows: float temporaries stay a band in size."""
    band = _band_rows(arr.shape[0] * arr.shape[2] * 4 * 8 * 2)
    for r0 in range(0, arr.shape[1], band):
        part = arr[:, r0:r0 + band]
        out[:, r0:r0 + band] = fill_channels(convert(part, fmt), fmt)


def build_levels(arr: np.ndarray, kind: str, fmt: str,
                 mipmaps: bool | list[Any] | tuple[Any, ...] | None
                 ) -> tuple[np.ndarray, list[np.ndarray]]:
    """Every level of the texture in one store: ``(rows, levels)``, ``rows`` (N, 4) in the
    storage dtype holding the levels one after another, ``levels`` (L, H, W, 4) views into it.

    ``arr`` is the caller's data with its channel axis ((L, H, W, C), see with_channels);
    it is converted once into the store (the store is a copy: the caller's array stays
    theirs), and mip levels are filtered from the level above in bands."""
    shapes = [arr.shape[:3]]
    given = []
    if mipmaps is True:
        while shapes[-1][1:3] != (1, 1) or (kind == "volume" and shapes[-1][0] != 1):
            shapes.append(_level_shape(shapes[-1], kind))
    elif mipmaps is not False and mipmaps is not None:
        if not isinstance(mipmaps, (list, tuple)):
            raise _bad(f"mipmaps must be False, True or a list of arrays, got "
                       f"{type(mipmaps).__name__}")
        for i, data in enumerate(mipmaps, start=1):
            level = with_channels(to_array(data, kind), kind, f"mip level {i}")
            want = _level_shape(shapes[-1], kind)
            if level.shape[:3] != want:
                got = level.shape[1:3] if kind == "2d" else level.shape[:3]
                raise _bad(f"mip level {i} must have size {want[1:] if kind == '2d' else want}, "
                           f"got {got}")
            shapes.append(want)
            given.append(level)
    sizes = [int(np.prod(sh)) for sh in shapes]
    rows = np.empty((sum(sizes), 4), STORE_DTYPE[fmt])
    levels = []
    start = 0
    for sh, size in zip(shapes, sizes):
        levels.append(rows[start:start + size].reshape(sh + (4,)))
        start += size
    _write_level(levels[0], arr, fmt)
    for k in range(1, len(levels)):
        if given:
            _write_level(levels[k], given[k - 1], fmt)
        else:
            _next_level(levels[k - 1], levels[k], kind)
    return rows, levels
