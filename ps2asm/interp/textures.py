"""Textures and sampler states for the interpreter: D3D9 addressing, filtering and mip maps.

Conventions (D3D9, which here equal OpenGL's):

* Texel centres sit at ``(i + 0.5) / size``.  Row 0 of an array is ``v = 0``.
* Point sampling reads texel ``floor(u * W)``; bilinear reads the four texels around
  ``u * W - 0.5`` with weights ``(1 - f, f)`` per axis; volumes add a third axis (trilinear
  within one level).  Mip filtering ``linear`` blends two levels on top of that.
* Addressing works on integer texel indices after the floor: ``wrap`` (repeat), ``clamp``
  (clamp to the edge texels), ``mirror`` (mirrored repeat), ``mirror_once`` (mirror once,
  then clamp) and ``border`` (a texel outside ``[0, size)`` reads the border colour).
* Cube maps ignore the address modes: each face is clamped to its edges (D3D9 has no seamless
  cube filtering).
* Arithmetic: coordinates, texel positions and weights are computed in float64 (exact for
  float32 inputs); the weighted sum runs in float32 (float64 when ``out_dtype`` is float64),
  so a filtered value is within a few float32 ULPs of the exact float64 result.  RGBA8
  texels are blended as their integers 0..255 and divided by 255 once at the end, so a
  point-sampled RGBA8 texel is exactly ``float32(k / 255)``.
* Non-finite coordinates never raise: NaN reads as 0 and +/-inf as +/-2**24 (beyond which
  float32 has no fractional bits), so clamp gives the edge texel and wrap gives texel 0.
  A NaN level of detail is treated as 0; +/-inf clamp to the ends of the mip chain.

RGBA8 texels are stored packed, one little-endian 32-bit word ``R | G<<8 | B<<16 | A<<24``
per texel; a lookup gathers one word per lane per tap.  Float formats gather (n, 4) rows.
"""
from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from itertools import product
from typing import Any

import numpy as np
import numpy.typing as npt

from ..diagnostics import UsageError
from .texture_levels import build_levels, to_array, with_channels

# a mip level: one for every lane (int), or one per lane (int64 array)
Level = int | np.ndarray
# one axis's taps: (texel index, weight or None, inside mask or None)
Tap = tuple[Any, np.ndarray | None, np.ndarray | None]

FILTERS = ("point", "linear")
MIP_FILTERS = ("none", "point", "linear")
ADDRESS_MODES = ("wrap", "clamp", "mirror", "mirror_once", "border")
KINDS = ("2d", "cube", "volume")
FORMATS = ("rgba8", "rgba16f", "rgba32f")

_COORD_LIMIT = 2.0 ** 24
_CHUNK = 32768  # lanes per pass of the sampler
_WORD = np.dtype("<u4")  # explicit byte order: byte 0 of the word is R on any host
# Cube faces in D3D order; per face: the major axis, and (sc, tc) as (axis, sign) pairs.
# These are the D3D9 = OpenGL cube-map formulas: s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2.
_CUBE_FACES = (
    (0, +1, (2, -1), (1, -1)),  # +X: sc = -z, tc = -y
    (0, -1, (2, +1), (1, -1)),  # -X: sc = +z, tc = -y
    (1, +1, (0, +1), (2, +1)),  # +Y: sc = +x, tc = +z
    (1, -1, (0, +1), (2, -1)),  # -Y: sc = +x, tc = -z
    (2, +1, (0, +1), (1, -1)),  # +Z: sc = +x, tc = -y
    (2, -1, (0, -1), (1, -1)),  # -Z: sc = -x, tc = -y
)


def _bad(message: str, argument: str = "texture") -> UsageError:
    return UsageError(argument, message)


def _choice(value: object, allowed: Sequence[str], what: str, argument: str = "texture") -> str:
    if not isinstance(value, str) or value not in allowed:
        raise _bad(f"unknown {what} {value!r}; expected one of {', '.join(allowed)}", argument)
    return value


@dataclass(frozen=True)
class SamplerState:
    """The D3DSAMP_* states a lookup depends on (D3D9 defaults)."""

    filter: str = "point"        # min/mag filter: 'point' | 'linear'
    mip_filter: str = "none"     # 'none' | 'point' | 'linear'
    address_u: str = "wrap"      # one of ADDRESS_MODES
    address_v: str = "wrap"
    address_w: str = "wrap"
    border_color: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    mip_lod_bias: float = 0.0    # D3DSAMP_MIPMAPLODBIAS
    max_mip_level: int = 0       # D3DSAMP_MAXMIPLEVEL: the most detailed level allowed

    def __post_init__(self) -> None:
        arg = "sampler_state"
        _choice(self.filter, FILTERS, "filter", arg)
        _choice(self.mip_filter, MIP_FILTERS, "mip filter", arg)
        for name in ("address_u", "address_v", "address_w"):
            _choice(getattr(self, name), ADDRESS_MODES, "address mode", arg)
        try:
            border = tuple(float(c) for c in self.border_color)
        except (TypeError, ValueError):
            raise _bad(f"border_color must be 4 numbers, got {self.border_color!r}", arg) from None
        if len(border) != 4:
            raise _bad(f"border_color must be 4 numbers, got {len(border)}", arg)
        object.__setattr__(self, "border_color", border)
        if isinstance(self.mip_lod_bias, bool) or not isinstance(self.mip_lod_bias, (int, float)) \
                or not math.isfinite(self.mip_lod_bias):
            raise _bad(f"mip_lod_bias must be a finite number, got {self.mip_lod_bias!r}", arg)
        object.__setattr__(self, "mip_lod_bias", float(self.mip_lod_bias))
        if isinstance(self.max_mip_level, bool) \
                or not isinstance(self.max_mip_level, (int, np.integer)) \
                or self.max_mip_level < 0:
            raise _bad(f"max_mip_level must be an integer >= 0, got {self.max_mip_level!r}", arg)
        object.__setattr__(self, "max_mip_level", int(self.max_mip_level))


def unbound_sample(n: int, kind: str = "2d", out_dtype: npt.DTypeLike = np.float32) -> np.ndarray:
    """What ``texld`` reads from a sampler with no texture bound: (0, 0, 0, 1) in every lane.

    Wine's ``unbound_sampler_test`` expects this for 2D, cube and volume samplers alike.
    """
    _choice(kind, KINDS, "texture kind")
    out = np.zeros((int(n), 4), dtype=out_dtype)
    out[:, 3] = 1
    return out


UNBOUND = unbound_sample  # the sentinel the engine may compare against or call


# ---------------------------------------------------------------------------------------------
# Addressing
# ---------------------------------------------------------------------------------------------

def _is_pow2(size: Any) -> bool:
    return isinstance(size, int) and size & (size - 1) == 0


_clip = np.clip


def _address(i: np.ndarray, size: Any, mode: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Integer texel indices (int64) -> (index in [0, size), inside mask or None)."""
    if mode == "wrap":
        return (i & (size - 1) if _is_pow2(size) else np.mod(i, size)), None
    if mode == "clamp":
        return _clip(i, 0, size - 1), None
    if mode == "mirror":
        m = np.mod(i, 2 * size)
        return np.where(m < size, m, 2 * size - 1 - m), None
    if mode == "mirror_once":
        return np.minimum(np.where(i < 0, -1 - i, i), size - 1), None
    inside = (i >= 0) & (i < size)  # border
    return _clip(i, 0, size - 1), inside


def _axis_taps(coord: np.ndarray, size: Any, mode: str, linear: bool,
               work: np.dtype[Any] | None) -> list[Tap]:
    """One axis: a list of (index, weight in ``work`` or None, inside or None) taps."""
    x = coord * size
    if not linear:
        j, inside = _address(np.floor(x, out=x).astype(np.int64), size, mode)
        return [(j, None, inside)]
    x -= 0.5
    x0 = np.floor(x)
    f = np.subtract(x, x0, out=x)  # exact in float64 for float32 coordinates
    i0 = x0.astype(np.int64)
    j0, in0 = _address(i0, size, mode)
    i0 += 1
    j1, in1 = _address(i0, size, mode)
    return [(j0, (1.0 - f).astype(work), in0), (j1, f.astype(work), in1)]


def _sanitize(coords: np.ndarray) -> np.ndarray:
    c = np.array(coords, dtype=np.float64)  # a copy: edited in place below
    _clip(c, -_COORD_LIMIT, _COORD_LIMIT, out=c)  # +/-inf -> +/-2**24; NaN stays NaN
    if np.isnan(c).any():
        c[np.isnan(c)] = 0.0
    return c


def cube_face(coords: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """D3D9/GL cube-map face selection: (face index 0..5, s, t), s and t in [0, 1].

    The major axis is the largest |component| (ties prefer x, then y); s = (sc/|ma| + 1)/2
    and t = (tc/|ma| + 1)/2 with (sc, tc) from the table ``_CUBE_FACES``.  A zero vector
    reads the centre of face +X.
    """
    c = np.asarray(coords, dtype=np.float64)
    a = np.abs(c[:, :3])
    ax = np.where((a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0,
                  np.where(a[:, 1] >= a[:, 2], 1, 2))
    lanes = np.arange(len(c))
    major = c[lanes, ax]
    face = 2 * ax + (major < 0)
    ma = np.abs(major)
    s = np.empty(len(c))
    t = np.empty(len(c))
    for f, (_, _, (sa, ss), (ta, ts)) in enumerate(_CUBE_FACES):
        sel = face == f
        s[sel] = ss * c[sel, sa]
        t[sel] = ts * c[sel, ta]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ma > 0, (s / ma + 1.0) * 0.5, 0.5)
        t = np.where(ma > 0, (t / ma + 1.0) * 0.5, 0.5)
    return face.astype(np.int64), s, t


# ---------------------------------------------------------------------------------------------
# The texture
# ---------------------------------------------------------------------------------------------

def _stage_numbers(values: object, count: int, argument: str) -> tuple[float, ...]:
    """``count`` finite numbers of a texture-stage state (a bump matrix, a luminance pair)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
        raise _bad(f"{argument} takes {count} numbers, got {values!r}", argument)
    out = []
    for v in values:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer,
                                                                 np.floating)) \
                or not math.isfinite(float(v)):
            raise _bad(f"{argument} takes {count} finite numbers, got {v!r}", argument)
        out.append(float(v))
    if len(out) != count:
        raise _bad(f"{argument} takes {count} numbers, got {len(out)}", argument)
    return tuple(out)


def _addresses(address: str | Sequence[str]) -> tuple[str, ...]:
    if isinstance(address, str):
        return (_choice(address, ADDRESS_MODES, "address mode"),) * 3
    try:
        modes = tuple(address)
    except TypeError:
        raise _bad(f"address must be a mode or a tuple of modes, got {address!r}") from None
    if len(modes) not in (2, 3):
        raise _bad(f"address must name 1, 2 or 3 modes (u, v[, w]), got {len(modes)}")
    modes = tuple(_choice(m, ADDRESS_MODES, "address mode") for m in modes)
    return modes if len(modes) == 3 else modes + ("wrap",)


class Texture:
    """A 2D, cube or volume texture with its mip chain and the sampler state it is read with.

    ``Texture(data, kind='2d', format=None, filter='point', address='wrap', mip_filter='none',
    mipmaps=False, border=(0, 0, 0, 0), state=None)``

    * ``data``: 2d (H, W, C) or (H, W); cube (6, S, S, C) faces +X, -X, +Y, -Y, +Z, -Z;
      volume (D, H, W, C).  C is 1..4.  uint8 -> 'rgba8' (UNORM), float16 -> 'rgba16f',
      float32/float64 -> 'rgba32f' (float64 is rounded to float32).  A PIL image -> rgba8.
      ``format`` converts: floats to rgba8 clamp to [0, 1] and round; uint8 to floats is k/255.
    * Missing channels read as D3D9 reads them: see ``texture_levels.fill_channels``.
    * ``mipmaps``: False; True (a box-filtered chain down to 1x1, each size max(1, n // 2));
      or a list of arrays giving levels 1, 2, ... below ``data`` (the chain may stop early).
    * The sampler keywords build ``state``; pass either them or ``state=``, not both.
    * Texture-stage state of the stage the texture is bound to (D3D9 keeps it per stage, not
      in shader constants; ps_1_x reads it, see docs/shader-models.md "Texture-stage state"):
      ``bump_matrix=(m00, m01, m10, m11)`` (D3DTSS_BUMPENVMAT00..11, for texbem, texbeml and
      bem), ``luminance=(scale, offset)`` (D3DTSS_BUMPENVLSCALE/LOFFSET, for texbeml),
      ``projected`` (D3DTTFF_PROJECTED: ps_1_1-1_3 divide the stage's coordinate by its w
      before using it).  D3D9's defaults: all 0, not projected.
    """

    def __init__(self, data: Any, *, kind: str = "2d", format: str | None = None,
                 filter: str = "point", address: str | Sequence[str] = "wrap",
                 mip_filter: str = "none", mipmaps: bool | list[Any] = False,
                 border: Sequence[float] = (0, 0, 0, 0),
                 state: SamplerState | None = None,
                 bump_matrix: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
                 luminance: Sequence[float] = (0.0, 0.0), projected: bool = False) -> None:
        kind = _choice(kind, KINDS, "texture kind")
        self.bump_matrix = _stage_numbers(bump_matrix, 4, "bump_matrix")
        self.luminance = _stage_numbers(luminance, 2, "luminance")
        if not isinstance(projected, (bool, np.bool_)):
            raise _bad(f"projected must be True or False, got {projected!r}", "projected")
        self.projected = bool(projected)
        arr = with_channels(to_array(data, kind), kind, "texture data")
        if format is None:
            format = "rgba8" if arr.dtype == np.uint8 else (
                "rgba16f" if arr.dtype == np.float16 else "rgba32f")
        format = _choice(format, FORMATS, "texture format")
        if state is None:
            u, v, w = _addresses(address)
            state = SamplerState(filter=filter, mip_filter=mip_filter, address_u=u, address_v=v,
                                 address_w=w, border_color=tuple(border))
        elif not isinstance(state, SamplerState):
            raise _bad(f"state must be a SamplerState, got {type(state).__name__}")
        elif (filter, address, mip_filter, tuple(border)) \
                != ("point", "wrap", "none", (0, 0, 0, 0)):
            raise _bad("give either state= or the sampler keywords (filter, address, "
                       "mip_filter, border), not both")
        self._check_border(state)
        self.kind = kind
        self.format = format
        rows, levels = build_levels(arr, kind, format, mipmaps)
        rows.flags.writeable = False   # the store is built once; the levels are views of it
        for lv in levels:
            lv.flags.writeable = False
        self._levels = levels
        self.levels = len(levels)
        self.depth = levels[0].shape[0] if kind == "volume" else 1
        self.height, self.width = levels[0].shape[1:3]
        self.state = state
        self._build_store(rows)

    @staticmethod
    def _check_border(state: SamplerState) -> None:
        if not all(math.isfinite(c) for c in state.border_color):
            raise _bad(f"border colour must be finite, got {state.border_color}")

    def _build_store(self, rows: np.ndarray) -> None:
        sizes = [lv.shape[0] * lv.shape[1] * lv.shape[2] for lv in self._levels]
        self._off = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self._w = np.array([lv.shape[2] for lv in self._levels], dtype=np.int64)
        self._h = np.array([lv.shape[1] for lv in self._levels], dtype=np.int64)
        self._d = np.array([lv.shape[0] for lv in self._levels], dtype=np.int64)
        if self.format == "rgba8":
            # the R, G, B, A bytes of a texel read as one little-endian word: a view, no copy
            self._store = rows.view(_WORD).reshape(-1)
            self._finite = True
        else:
            self._store = rows
            self._finite = all(bool(np.isfinite(lv).all()) for lv in self._levels)

    # -- introspection -------------------------------------------------------------------------

    def level_data(self, level: int = 0) -> np.ndarray:
        """Stored texels of one level, 4 channels: (H, W, 4), (6, S, S, 4) or (D, H, W, 4)."""
        if not isinstance(level, (int, np.integer)) or not 0 <= level < self.levels:
            raise _bad(f"level must be 0..{self.levels - 1}, got {level!r}")
        lv = self._levels[level]
        data: np.ndarray = lv[0] if self.kind == "2d" else lv
        return data

    def texel_store(self) -> np.ndarray:
        """Every level's texels in one read-only store, as the sampler gathers them: rgba8
        one little-endian uint32 word per texel, float formats (N, 4) rows."""
        store: np.ndarray = self._store
        return store

    def level_geometry(self) -> np.ndarray:
        """(levels, 4) int64, read-only: each level's first row in the store, its width,
        height and depth (layers: 1 for 2d, 6 for cube)."""
        table = np.stack([self._off, self._w, self._h, self._d], axis=1)
        table.flags.writeable = False
        return table

    def with_state(self, **changes: Any) -> Texture:
        """The same texels read with a changed sampler state (fields of SamplerState)."""
        names = {f.name for f in fields(SamplerState)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise _bad(f"unknown sampler state {', '.join(unknown)}; "
                       f"expected {', '.join(sorted(names))}")
        state = replace(self.state, **changes)
        self._check_border(state)
        other = copy.copy(self)  # texel storage is shared, never written after __init__
        other.state = state
        return other

    def __repr__(self) -> str:
        size = f"{self.width}x{self.height}" + (f"x{self.depth}" if self.kind == "volume" else "")
        stage = "" if (self.bump_matrix, self.luminance, self.projected) == \
            ((0.0,) * 4, (0.0, 0.0), False) else \
            f", bump_matrix={self.bump_matrix}, luminance={self.luminance}, " \
            f"projected={self.projected}"
        return f"Texture({self.kind}, {self.format}, {size}, levels={self.levels}, " \
            f"{self.state}{stage})"

    # -- level of detail -----------------------------------------------------------------------

    @staticmethod
    def lod_from_derivatives(dudx: npt.ArrayLike, dvdx: npt.ArrayLike, dudy: npt.ArrayLike,
                             dvdy: npt.ArrayLike, width: float, height: float,
                             dwdx: npt.ArrayLike | None = None,
                             dwdy: npt.ArrayLike | None = None, depth: float = 1) -> np.ndarray:
        """D3D-style level of detail from screen-space derivatives of the coordinates.

        ``lod = log2(max(|(du/dx*W, dv/dx*H[, dw/dx*D])|, |(du/dy*W, dv/dy*H[, dw/dy*D])|))``
        with Euclidean lengths; a zero footprint gives -inf (magnification).  NaN stays NaN
        (``sample`` treats a NaN lod as 0).
        """
        def f64(a: npt.ArrayLike) -> np.ndarray:
            return np.asarray(a, dtype=np.float64)
        sx2 = (f64(dudx) * width) ** 2 + (f64(dvdx) * height) ** 2
        sy2 = (f64(dudy) * width) ** 2 + (f64(dvdy) * height) ** 2
        if dwdx is not None:
            sx2 = sx2 + (f64(dwdx) * depth) ** 2
        if dwdy is not None:
            sy2 = sy2 + (f64(dwdy) * depth) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            lod: np.ndarray = 0.5 * np.log2(np.fmax(sx2, sy2))
            return lod

    def _mip_plan(self, lod: np.ndarray | None, n: int) -> list[tuple[Level, Any]]:
        """[(level, weight scale or None)]: level is an int or a per-lane int64 array."""
        st = self.state
        last = self.levels - 1
        top = min(st.max_mip_level, last)
        if last == 0 or st.mip_filter == "none":
            return [(top, None)]
        lam: Any
        if lod is None:
            lam = np.float64(st.mip_lod_bias)
        else:
            lam = np.broadcast_to(np.asarray(lod, dtype=np.float64), (n,))
            lam = np.nan_to_num(lam, nan=0.0, posinf=1e9, neginf=-1e9) + st.mip_lod_bias
        lam = np.clip(lam, top, last)  # lam <= 0 (magnification) lands on the top level
        if st.mip_filter == "point":
            # Nearest level, ties rounding down as OpenGL specifies: ceil(lam + 1/2) - 1.
            level = np.maximum(np.ceil(lam + 0.5) - 1, top).astype(np.int64)
            return [(_uniform(level), None)]
        l0 = np.floor(lam)
        frac = lam - l0
        l0 = l0.astype(np.int64)
        if not np.any(frac):
            return [(_uniform(l0), None)]
        l1 = np.minimum(l0 + 1, last)
        if np.ndim(frac) == 0:
            return [(int(l0), 1.0 - float(frac)), (int(l1), float(frac))]
        return [(_uniform(l0), 1.0 - frac), (_uniform(l1), frac)]

    # -- sampling ------------------------------------------------------------------------------

    def sample(self, coords: npt.ArrayLike, lod: npt.ArrayLike | None = None,
               out_dtype: npt.DTypeLike = np.float32) -> np.ndarray:
        """Texel values (n, 4) at ``coords`` ((n, 2) for 2d, (n, 3) for cube and volume; extra
        columns are ignored).  ``lod`` is the per-lane level of detail (or None: 0); the
        state's lod bias is added and the result clamped to [max_mip_level, levels - 1].

        Level choice: mip_filter 'none' reads level max_mip_level; 'point' the nearest level
        (ties toward the more detailed one, ``ceil(lod + 1/2) - 1`` as OpenGL has it);
        'linear' blends floor(lod) and floor(lod) + 1.  A lod <= 0 (magnification) lands on
        max_mip_level.  The result is an (n, 4) array stored channel-major (``out[:, c]`` is
        contiguous)."""
        need = 2 if self.kind == "2d" else 3
        c = np.asarray(coords)
        if c.ndim != 2 or c.shape[1] < need:
            raise _bad(f"coords for a {self.kind} texture must have shape (n, {need}), "
                       f"got {c.shape}", "coords")
        if not (np.issubdtype(c.dtype, np.floating) or np.issubdtype(c.dtype, np.integer)):
            raise _bad(f"coords must be numbers, got dtype {c.dtype}", "coords")
        n = c.shape[0]
        lods = None if lod is None else np.asarray(lod)
        if lods is not None:
            if lods.ndim > 1 or (lods.ndim == 1 and lods.shape[0] != n):
                raise _bad(f"lod must be a scalar or have shape ({n},), got {lods.shape}", "lod")
        dtype = np.dtype(out_dtype)
        if dtype.kind != "f":
            raise _bad(f"out_dtype must be a float type, got {dtype}", "out_dtype")
        work = np.dtype(np.float64) if dtype == np.float64 else np.dtype(np.float32)
        # Channel-major memory: each out[:, c] is contiguous, which is how the accumulator
        # works and how the interpreter reads the result (one register component at a time).
        out = np.empty((4, n), dtype=dtype).T
        # Chunks keep the temporaries in cache (and their memory bounded): numpy's fresh
        # multi-megabyte arrays otherwise cost a page fault per 4 KiB on every operation.
        for start in range(0, n, _CHUNK):
            stop = min(n, start + _CHUNK)
            part = None if lods is None or lods.ndim == 0 else lods[start:stop]
            out[start:stop] = self._sample_chunk(c[start:stop, :need],
                                                 lods if part is None else part, work)
        return out

    def _sample_chunk(self, coords: np.ndarray, lod: np.ndarray | None,
                      work: np.dtype[Any]) -> np.ndarray:
        """One chunk of lanes -> (n, 4) values in ``work``; filtered ones are accumulated
        channel-major ((4, n), so per-lane weights broadcast along contiguous rows)."""
        n = coords.shape[0]
        c = _sanitize(coords)
        st = self.state
        axes: tuple[np.ndarray, ...]
        layer: Level
        modes: tuple[str, ...]
        if self.kind == "cube":
            face, s, t = cube_face(c)
            axes, layer, modes = (s, t), face, ("clamp", "clamp")
        else:
            axes, layer = tuple(c[:, k] for k in range(c.shape[1])), 0
            modes = (st.address_u, st.address_v, st.address_w)[:c.shape[1]]
        plan = self._mip_plan(lod, n)
        if st.filter == "point" and len(plan) == 1 and "border" not in modes:
            point: np.ndarray = self._point(axes, modes, layer, plan[0][0], work)
            return point
        acc = np.zeros((4, n), dtype=work)
        tmp = np.empty((4, n), dtype=work)
        border_w = None
        for level, scale in plan:
            if scale is not None:
                scale = np.asarray(scale).astype(work)
            bw = self._accumulate(acc, tmp, axes, modes, layer, level, scale, work)
            if bw is not None:
                border_w = bw if border_w is None else border_w + bw
        if self.format == "rgba8":
            acc /= work.type(255)
        if border_w is not None:
            acc += np.asarray(st.border_color, dtype=work)[:, None] * border_w
        return acc.T

    def _accumulate(self, acc: np.ndarray, tmp: np.ndarray, axes: Sequence[np.ndarray],
                    modes: Sequence[str], layer: Level, level: Level, scale: Any,
                    work: np.dtype[Any]) -> Any:
        """Add one level's filtered taps (times ``scale``) into ``acc``; return border weight."""
        off: Any
        w: Any
        h: Any
        d: Any
        if isinstance(level, np.ndarray):
            off, w, h, d = self._off[level], self._w[level], self._h[level], self._d[level]
        else:
            off, w, h, d = (int(a[level]) for a in (self._off, self._w, self._h, self._d))
        linear = self.state.filter == "linear"
        sizes = (w, h, d)
        taps = [_axis_taps(axes[k], sizes[k], modes[k], linear, work) for k in range(len(axes))]
        xs, ys = taps[0], taps[1]
        zs = taps[2] if len(taps) == 3 else [(layer, None, None)]
        border_w: Any = None
        for (z, wz, iz), (y, wy, iy) in product(zs, ys):
            row = y * w
            if not (isinstance(z, int) and z == 0):
                row += z * (h * w)
            if not (isinstance(off, int) and off == 0):
                row += off
            for x, wx, ix in xs:
                weight = _product([wx, wy, wz, scale])
                inside = _all([ix, iy, iz])
                if inside is not None:
                    outside = ~inside
                    out_w = outside.astype(work) if weight is None else np.where(outside, weight, 0)
                    border_w = out_w if border_w is None else border_w + out_w
                    weight = inside.astype(work) if weight is None else np.where(inside, weight, 0)
                self._add_tap(acc, tmp, row + x, weight)
        return border_w

    def _point(self, axes: Sequence[np.ndarray], modes: Sequence[str], layer: Level,
               level: Level, work: np.dtype[Any]) -> np.ndarray:
        """The common single-tap case, without the channel-major accumulator: (n, 4)."""
        idx = self._level_index(axes, modes, layer, level)
        if self.format == "rgba8":
            out: np.ndarray = np.take(self._store, idx).view(np.uint8).reshape(-1, 4).astype(work)
            out /= work.type(255)
            return out
        texels: np.ndarray = np.take(self._store, idx, axis=0).astype(work)
        return texels

    def _level_index(self, axes: Sequence[np.ndarray], modes: Sequence[str], layer: Level,
                     level: Level) -> Any:
        off: Any
        w: Any
        h: Any
        d: Any
        if isinstance(level, np.ndarray):
            off, w, h, d = self._off[level], self._w[level], self._h[level], self._d[level]
        else:
            off, w, h, d = (int(a[level]) for a in (self._off, self._w, self._h, self._d))
        sizes = (w, h, d)
        j = [_axis_taps(axes[k], sizes[k], modes[k], False, None)[0][0] for k in range(len(axes))]
        z = j[2] if len(j) == 3 else layer
        idx = j[1] * w
        idx += j[0]
        if not (isinstance(z, int) and z == 0):
            idx += z * (h * w)
        if not (isinstance(off, int) and off == 0):
            idx += off
        return idx

    def _add_tap(self, acc: np.ndarray, tmp: np.ndarray, idx: Any, weight: Any) -> None:
        if self.format == "rgba8":
            # One 32-bit word per lane; its little-endian bytes are R, G, B, A (the same as
            # (word >> 8*c) & 0xFF, but a reinterpreting view costs nothing).
            texels = np.take(self._store, idx).view(np.uint8).reshape(-1, 4)
        else:
            texels = np.take(self._store, idx, axis=0)
        if weight is None:
            acc += texels.T
            return
        np.copyto(tmp, texels.T)
        tmp *= weight
        if not self._finite:  # a zero weight must not turn an inf/NaN texel into NaN
            tmp[:, weight == 0] = 0
        acc += tmp


def _uniform(level: np.ndarray) -> Level:
    """A per-lane level array that holds one value -> that int (the fast scalar path)."""
    if np.ndim(level) == 0:
        return int(level)
    if level.size and (level == level[0]).all():
        return int(level[0])
    return level


def _product(factors: Sequence[Any]) -> Any:
    out = None
    for f in factors:
        if f is not None:
            out = f if out is None else out * f
    return out


def _all(masks: Sequence[np.ndarray | None]) -> np.ndarray | None:
    out: np.ndarray | None = None
    for m in masks:
        if m is not None:
            out = m if out is None else out & m
    return out
