"""Moving lane data in and out of tiles: input slices, default components, render targets."""
from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .kernels import float32_repairs

if TYPE_CHECKING:
    from ..numerics.formats import Format
    from .operands import Rows

DEFAULT_COMPONENTS = (0.0, 0.0, 0.0, 1.0)  # what components an input does not give read as


def _tile_slice(arr: np.ndarray, lead: tuple[int, ...], start: int, count: int,
                quad: tuple[int, int] | None) -> np.ndarray:
    """``(count, k)`` values of lanes ``start .. start+count`` without copying the rest."""
    k = arr.shape[-1]
    if not lead:
        return arr.reshape(1, k)
    # the same value in every lane
    if all(st == 0 or n == 1 for st, n in zip(arr.strides[:-1], arr.shape[:-1])):
        shared: np.ndarray = arr[(0,) * len(lead)].reshape(1, k)
        return shared
    if quad is not None:
        w = lead[1]
        r0 = start // w
        return arr[r0:r0 + quad[0]].reshape(-1, k)
    if arr.flags.c_contiguous:
        return arr.reshape(-1, k)[start:start + count]
    idx = np.unravel_index(np.arange(start, start + count), lead)
    picked: np.ndarray = arr[idx]
    return picked


def load_input(arr: np.ndarray | None, lead: tuple[int, ...], start: int, count: int,
               quad: tuple[int, int] | None, fmt: Format, cdt: np.dtype[Any], color: bool,
               comps: Iterable[int] = (0, 1, 2, 3)) -> Rows:
    """An input register as 4 rows rounded to its format: ``(n,)`` arrays, ``(1,)`` for a
    value shared by every lane (a uniform input, a default component), ``None`` for the
    components not in ``comps`` (nothing reads them, so they are not loaded).

    ``color``: a ps colour input is quantised to 8-bit UNORM first (profile colour_input_bits).
    A component already in its format (fp32 from float32, ref from float64) is a view of
    ``arr``, strided or not: input registers are never written.
    """
    # a float32_repairs format rounds inputs float32 cannot hold from float64, once
    build = np.dtype(cdt)
    if arr is not None and build == np.float32 and float32_repairs(fmt) and \
            not np.can_cast(arr.dtype, np.float32, "safe"):
        build = np.dtype(np.float64)
    x = _tile_slice(arr, lead, start, count, quad) if arr is not None else None
    k = x.shape[-1] if x is not None else 0
    rows: Rows = [None] * 4
    with np.errstate(all="ignore"):
        for c in comps:
            if x is None or c >= k:  # (k is 0 without an array)
                rows[c] = np.full(1, DEFAULT_COMPONENTS[c], cdt)  # 0 or 1: exact everywhere
            else:
                rows[c] = _component(x[:, c], build, fmt, cdt, color)
    return rows


def _component(col: np.ndarray, build: np.dtype[Any], fmt: Format, cdt: np.dtype[Any],
               color: bool) -> np.ndarray:
    """One input component: cast to ``build`` (as an assignment casts), quantised when
    ``color``, rounded to ``fmt``, in ``cdt``."""
    v = col.astype(build, copy=False)         # col itself when the dtype matches
    if color:
        return np.asarray(fmt.round(quantise_unorm8(v)), cdt)
    if _rounds_to_itself(fmt, v.dtype):
        return np.asarray(v, cdt)
    if v is col:
        v = np.array(col, build)              # never round into the caller's array
    return np.asarray(fmt.round_into(v, v), cdt)


def _rounds_to_itself(fmt: Format, dtype: npt.DTypeLike) -> bool:
    """fp32 values in float32 and ref values in float64 are already in their format."""
    return (fmt._native, np.dtype(dtype)) in (("fp32", np.dtype(np.float32)),
                                             ("ref", np.dtype(np.float64)))


def quantise_unorm8(x: npt.ArrayLike) -> np.ndarray:
    """An 8-bit UNORM channel: NaN -> 0, clamp to [0, 1], round(x * 255) / 255.

    In float64, so that x * 255 is exact for float32 x and the rounding is of the true value.
    """
    v = np.nan_to_num(np.asarray(x, np.float64), nan=0.0)
    out: np.ndarray = np.rint(np.clip(v, 0, 1) * 255) / 255
    return out


def quantise_target(values: np.ndarray, target_format: str | None,
                    out_dtype: npt.DTypeLike) -> np.ndarray:
    """What a render target of ``target_format`` stores for the colour ``values``."""
    if target_format is None:
        return values
    with np.errstate(all="ignore"):
        if target_format == "rgba8":
            return quantise_unorm8(values).astype(out_dtype)
        if target_format == "rgba16f":
            return values.astype(np.float16).astype(out_dtype)
        return values.astype(np.float32).astype(out_dtype)
