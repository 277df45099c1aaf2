"""DX9 textures and sampler states as GL textures.

The texture's own parameters carry the sampler state (no sampler objects), so one texture
object is one (image, state) pair.  Row 0 of the data is v = 0, which is also what GL calls
t = 0 (the first row uploaded), so images go up unflipped; cube faces go up in D3D's order
+X, -X, +Y, -Y, +Z, -Z, which is GL's.
"""
from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..diagnostics import UsageError
from .context import GLObject, context, raw_gl

_DTYPES = {"rgba8": ("f1", np.uint8), "rgba16f": ("f2", np.float16), "rgba32f": ("f4", np.float32)}


def _name(value: object, default: str) -> str:
    if value is None:
        return default
    return str(getattr(value, "value", value)).lower()


def _pixels(array: Any, fmt: str, argument: str) -> np.ndarray:
    arr = np.asarray(array)
    if arr.ndim < 3 or arr.shape[-1] not in (1, 2, 3, 4):
        raise UsageError(argument, f"texture data must be (..., H, W, 1-4), not {arr.shape}")
    if arr.shape[-1] != 4:  # missing colour channels read 0, a missing alpha 1
        pad = np.zeros(arr.shape[:-1] + (4,), dtype=arr.dtype)
        pad[..., 3] = 255 if arr.dtype == np.uint8 else 1
        pad[..., :arr.shape[-1]] = arr
        arr = pad
    dtype = _DTYPES[fmt][1]
    if fmt == "rgba8" and arr.dtype != np.uint8:
        arr = np.round(np.clip(arr.astype(np.float64), 0.0, 1.0) * 255.0)
    return np.ascontiguousarray(arr.astype(dtype))


def describe(texture: Any, argument: str) -> dict[str, Any]:
    """Normalise a Texture (or a bare array, taken as a 2D RGBA8/float image; or any object
    with ``data`` and optional ``format``/``levels``/``kind``/``state``)."""
    if isinstance(texture, np.ndarray):
        fmt = "rgba8" if texture.dtype == np.uint8 else "rgba32f"
        return {"kind": "2d", "format": fmt, "levels": [_pixels(texture, fmt, argument)],
                "state": None}
    if hasattr(texture, "level_data"):  # ps2asm.Texture: stored levels, 4 channels each
        fmt = _name(texture.format, "rgba8")
        levels = [_pixels(texture.level_data(i), fmt, argument) for i in range(texture.levels)]
        return {"kind": _name(texture.kind, "2d"), "format": fmt, "levels": levels,
                "state": texture.state}
    data = getattr(texture, "data", None)
    if data is None:
        raise UsageError(argument, "expected a ps2asm.Texture or an (H, W, 4) array")
    fmt = _name(getattr(texture, "format", None), "rgba8")
    if fmt not in _DTYPES:
        raise UsageError(argument, f"unknown texture format {fmt!r}")
    levels = getattr(texture, "levels", None) or [data]
    levels = [_pixels(level, fmt, argument) for level in levels]
    if levels[0].shape != np.asarray(data).shape[:-1] + (4,):
        levels = [_pixels(data, fmt, argument)] + levels
    return {"kind": _name(getattr(texture, "kind", None), "2d"), "format": fmt,
            "levels": levels, "state": getattr(texture, "state", None)}


def make_texture(texture: Any, argument: str) -> GLObject:
    """A GL texture object with the texture's image, mip levels and sampler state."""
    ctx = context()
    desc = describe(texture, argument)
    gl_dtype = _DTYPES[desc["format"]][0]
    levels, kind = desc["levels"], desc["kind"]
    base = levels[0]
    if kind in ("2d", "two_d"):
        h, w = base.shape[:2]
        tex = ctx.texture((w, h), 4, base.tobytes(), dtype=gl_dtype)
        target = raw_gl().TEXTURE_2D
    elif kind == "cube":
        if base.shape[0] != 6 or base.shape[1] != base.shape[2]:
            raise UsageError(argument, f"a cube texture is (6, S, S, 4), not {base.shape}")
        tex = ctx.texture_cube((base.shape[2], base.shape[1]), 4, base.tobytes(), dtype=gl_dtype)
        target = raw_gl().TEXTURE_CUBE_MAP
    elif kind == "volume":
        d, h, w = base.shape[:3]
        tex = ctx.texture3d((w, h, d), 4, base.tobytes(), dtype=gl_dtype)
        target = raw_gl().TEXTURE_3D
    else:
        raise UsageError(argument, f"unknown texture kind {kind!r}")
    if len(levels) > 1:
        tex.build_mipmaps(0, len(levels) - 1)  # allocates the chain; our levels replace it
        for i, level in enumerate(levels[1:], start=1):
            tex.write(level.tobytes(), level=i)
    apply_state(tex, target, desc["state"], len(levels))
    return tex


# GL textures made from ps2asm Textures, by the Texture object: its levels are read-only,
# so one upload serves every run that samples it (the state is checked each time, as
# ``Texture.state`` may be replaced).  An entry goes, and its GL texture with it, when the
# Texture is collected.
_uploaded: weakref.WeakKeyDictionary[Any, tuple[Any, GLObject]] = weakref.WeakKeyDictionary()


def run_texture(texture: Any, argument: str) -> tuple[GLObject, bool]:
    """(GL texture, whether the caller releases it after the run): a ps2asm Texture's is
    kept and reused, anything else (an array, which may change) is made afresh."""
    if not hasattr(texture, "level_data"):
        return make_texture(texture, argument), True
    entry = _uploaded.get(texture)
    if entry is not None:
        state, tex = entry
        if state is not texture.state:
            apply_state(tex, _target_of(texture), texture.state, texture.levels)
            _uploaded[texture] = (texture.state, tex)
        return tex, False
    tex = make_texture(texture, argument)
    _uploaded[texture] = (texture.state, tex)
    weakref.finalize(texture, tex.release).atexit = False
    return tex, False


def _target_of(texture: Any) -> int:
    gl = raw_gl()
    return {"cube": gl.TEXTURE_CUBE_MAP, "volume": gl.TEXTURE_3D}.get(
        _name(texture.kind, "2d"), gl.TEXTURE_2D)


_WRAP = {"wrap": "REPEAT", "clamp": "CLAMP_TO_EDGE", "mirror": "MIRRORED_REPEAT",
         "border": "CLAMP_TO_BORDER", "mirroronce": "MIRROR_CLAMP_TO_EDGE",
         "mirror_once": "MIRROR_CLAMP_TO_EDGE"}


def apply_state(tex: GLObject, target: int, state: Any, level_count: int) -> None:
    """Set the texture's filters, address modes, border, LOD bias and mip range from
    ``state`` (a SamplerState or anything with its attribute names; None: the defaults)."""
    gl = raw_gl()
    filt = _name(getattr(state, "filter", None), "point")
    mip = _name(getattr(state, "mip_filter", None), "none") if level_count > 1 else "none"
    linear = filt in ("linear", "bilinear")
    mag = gl.LINEAR if linear else gl.NEAREST
    minf = {("none", False): gl.NEAREST, ("none", True): gl.LINEAR,
            ("point", False): gl.NEAREST_MIPMAP_NEAREST, ("point", True): gl.LINEAR_MIPMAP_NEAREST,
            ("linear", False): gl.NEAREST_MIPMAP_LINEAR,
            ("linear", True): gl.LINEAR_MIPMAP_LINEAR}.get((mip, linear), gl.NEAREST)
    tex.use(location=0)
    gl.bind_texture(target, tex.glo)
    gl.tex_parameteri(target, gl.TEXTURE_MAG_FILTER, mag)
    gl.tex_parameteri(target, gl.TEXTURE_MIN_FILTER, minf)
    for key, pname in (("address_u", gl.TEXTURE_WRAP_S), ("address_v", gl.TEXTURE_WRAP_T),
                       ("address_w", gl.TEXTURE_WRAP_R)):
        mode = _name(getattr(state, key, None), "wrap")
        if mode not in _WRAP:
            raise UsageError("textures", f"unknown address mode {mode!r}")
        gl.tex_parameteri(target, pname, getattr(gl, _WRAP[mode]))
    border = getattr(state, "border_color", None)
    gl.border_color(target, (0.0, 0.0, 0.0, 0.0) if border is None else _border(border))
    gl.tex_parameterf(target, gl.TEXTURE_LOD_BIAS, float(getattr(state, "mip_lod_bias", 0) or 0))
    top = min(int(getattr(state, "max_mip_level", 0) or 0), level_count - 1)
    gl.tex_parameteri(target, gl.TEXTURE_MAX_LEVEL, max(0, level_count - 1))
    # Both are set every time: a kept texture whose state changes keeps whatever of the
    # earlier state is not written again.
    if mip == "none":  # no mip filter: D3D reads level MAXMIPLEVEL, GL its base level
        gl.tex_parameteri(target, gl.TEXTURE_BASE_LEVEL, top)
        gl.tex_parameterf(target, gl.TEXTURE_MIN_LOD, -1000.0)  # GL's default
    else:  # D3DSAMP_MAXMIPLEVEL clamps the LOD from below, measured from level 0
        gl.tex_parameteri(target, gl.TEXTURE_BASE_LEVEL, 0)
        gl.tex_parameterf(target, gl.TEXTURE_MIN_LOD, float(top))


def _border(value: int | Sequence[float]) -> tuple[float, float, float, float]:
    if isinstance(value, int):  # D3DCOLOR 0xAARRGGBB
        a, r, g, b = ((value >> s) & 0xFF for s in (24, 16, 8, 0))
        return (r / 255.0, g / 255.0, b / 255.0, a / 255.0)
    vals = [float(v) for v in value]
    return tuple((vals + [0.0, 0.0, 0.0, 1.0][len(vals):])[:4])  # type: ignore[return-value]
