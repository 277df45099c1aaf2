"""Building a texture's stored levels: shape checks, format conversion, D3D9 channel
defaults and box-filtered mip chains.  Every level comes out as (L, H, W, 4) in the storage
dtype (uint8, float16 or float32), L = 1 for 2d, 6 for cube, D for volume textures.
"""
from __future__ import annotations

import numpy as np

from ..diagnostics import UsageError

STORE_DTYPE = {"rgba8": np.dtype(np.uint8), "rgba16f": np.dtype(np.float16),
               "rgba32f": np.dtype(np.float32)}


def _bad(message: str) -> UsageError:
    return UsageError("texture", message)


def to_array(data, kind: str) -> np.ndarray:
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow is a dependency
        Image = None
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
        raise _bad(f"{what} for a cube texture must be 6 square faces (6, S, S, C), got {arr.shape}")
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
    return arr.astype(STORE_DTYPE[fmt])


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


def _box_axis(a: np.ndarray, axis: int) -> np.ndarray:
    """Halve one axis (to max(1, n // 2)) with an exact box filter (fractional weights if odd)."""
    n = a.shape[axis]
    m = max(1, n // 2)
    if m == n:
        return a
    # Output texel i covers source range [i*n/m, (i+1)*n/m): weight = overlap length * m/n.
    edges = np.arange(m + 1, dtype=np.float64) * n / m
    src = np.arange(n, dtype=np.float64)
    overlap = np.clip(np.minimum(edges[1:, None], src[None, :] + 1)
                      - np.maximum(edges[:-1, None], src[None, :]), 0.0, None)
    weights = overlap * (m / n)
    return np.moveaxis(np.tensordot(weights, np.moveaxis(a, axis, 0), axes=(1, 0)), 0, axis)


def _next_level(level: np.ndarray, kind: str) -> np.ndarray:
    """A box-filtered level below ``level`` ((L, H, W, 4) in storage dtype)."""
    a = level.astype(np.float64)
    a = _box_axis(_box_axis(a, 1), 2)
    if kind == "volume":
        a = _box_axis(a, 0)
    if level.dtype == np.uint8:
        return np.floor(a + 0.5).astype(np.uint8)
    return a.astype(level.dtype)


def _level_shape(shape: tuple, kind: str) -> tuple:
    layers, h, w = shape[:3]
    if kind == "volume":
        layers = max(1, layers // 2)
    return (layers, max(1, h // 2), max(1, w // 2))


def build_levels(base: np.ndarray, kind: str, fmt: str, mipmaps) -> list:
    levels = [base]
    if mipmaps is False or mipmaps is None:
        return levels
    if mipmaps is True:
        while levels[-1].shape[1:3] != (1, 1) or (kind == "volume" and levels[-1].shape[0] != 1):
            levels.append(_next_level(levels[-1], kind))
        return levels
    if not isinstance(mipmaps, (list, tuple)):
        raise _bad(f"mipmaps must be False, True or a list of arrays, got {type(mipmaps).__name__}")
    for i, data in enumerate(mipmaps, start=1):
        arr = with_channels(to_array(data, kind), kind, f"mip level {i}")
        want = _level_shape(levels[-1].shape, kind)
        if arr.shape[:3] != want:
            got = arr.shape[1:3] if kind == "2d" else arr.shape[:3]
            raise _bad(f"mip level {i} must have size {want[1:] if kind == '2d' else want}, got {got}")
        levels.append(fill_channels(convert(arr, fmt), fmt))
    return levels
