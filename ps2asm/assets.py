"""Shipped assets: the example shaders (``shader_path``) and the built-in textures.

The built-in textures are drawn here, in code (no image files, no network), so they are in
every installation: N x N sprite atlases (2D), a cube map (``cube_faces``) and a volume
(``colour_volume``).  ``builtin_texture(name)`` finds them by the names the command line
uses (``atlas3x3``, ``cube``, ``volume``).

The atlases are drawn with Pillow.

Frame k of an N x N atlas sits at column ``k % N``, row ``k // N``; row 0 is the top of the
array, i.e. v = 0.  Each frame shows a shaded cube turning through the N*N views (one
rotation about a tilted axis over the whole atlas), over a background of its own hue
``frame_hue(k, n) = k / N**2`` (HSV saturation 0.6, value 0.9), with its number k as a large
white label in the top-left corner and a thin black border so seams show when sampled.

Everything drawn on top of the background is neutral (black, white or a grey), so a frame's
mean colour keeps the hue of its background: adding grey to a colour changes its saturation
and value, never its hue.
"""
from __future__ import annotations

import colorsys
import math
import re
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .diagnostics import UsageError

if TYPE_CHECKING:
    from PIL import Image

MAX_FRAMES_PER_SIDE = 16
LABEL_REGION = (0.0, 0.0, 0.5, 0.4)  # fractions (x0, y0, x1, y1) of a frame holding the label
_SATURATION, _VALUE = 0.6, 0.9
# Six distinct greys so no two cube faces look alike (a cube has 4-fold symmetry otherwise).
_FACE_GREYS = (235, 200, 165, 130, 95, 60)
_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
# Faces as vertex indices (counter-clockwise seen from outside), with their outward normals.
_FACES = (((0, 1, 3, 2), (-1, 0, 0)), ((4, 6, 7, 5), (1, 0, 0)), ((0, 4, 5, 1), (0, -1, 0)),
          ((2, 3, 7, 6), (0, 1, 0)), ((0, 2, 6, 4), (0, 0, -1)), ((1, 5, 7, 3), (0, 0, 1)))


def frame_hue(k: int, n: int) -> float:
    """Background hue (0..1) of frame k of an n x n atlas."""
    return k / (n * n)


def frame_colour(k: int, n: int) -> tuple[int, int, int]:
    """Background RGB (0..255) of frame k of an n x n atlas."""
    r, g, b = colorsys.hsv_to_rgb(frame_hue(k, n), _SATURATION, _VALUE)
    return round(r * 255), round(g * 255), round(b * 255)


def frame_box(k: int, n: int, size: int) -> tuple[int, int, int, int]:
    """Pixel box (x0, y0, x1, y1), end-exclusive, of frame k in an atlas of ``size`` pixels."""
    col, row = k % n, k // n
    def edge(i: int) -> int:  # cells tile the image exactly
        return (i * size) // n
    return edge(col), edge(row), edge(col + 1), edge(row + 1)


def _rotation(angle: float) -> np.ndarray:
    """Turn by ``angle`` about the vertical axis, then tilt towards the viewer (3-D look)."""
    c, s = math.cos(angle), math.sin(angle)
    spin = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    t = math.radians(-28)  # seen from above
    tilt = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    turn: np.ndarray = tilt @ spin
    return turn


def _draw_frame(k: int, n: int, width: int, height: int) -> Image.Image:
    from PIL import Image, ImageDraw, ImageFont

    img = Image.new("RGB", (width, height), frame_colour(k, n))
    draw = ImageDraw.Draw(img)
    side = min(width, height)
    # The cube: orthographic view, back faces culled, drawn far to near.
    rot = _rotation(2 * math.pi * k / (n * n))
    pts = _CUBE @ rot.T
    scale = side * 0.2
    cx, cy = width * 0.6, height * 0.6
    screen = [(cx + scale * p[0], cy - scale * p[1]) for p in pts]
    faces = []
    for (idx, normal), grey in zip(_FACES, _FACE_GREYS):
        nz = (rot @ np.array(normal, float))[2]
        if nz < 0:  # facing the viewer (the view looks down -z)
            depth = float(np.mean(pts[list(idx), 2]))
            faces.append((depth, idx, grey))
    for _, idx, grey in sorted(faces, reverse=True):
        draw.polygon([screen[i] for i in idx], fill=(grey,) * 3, outline=(0, 0, 0),
                     width=max(1, side // 150))
    # The label: frame number, large, white with a black outline.
    font_px = max(8, int(side * (0.28 if k < 100 else 0.19)))  # 3 digits stay in LABEL_REGION
    try:
        font = ImageFont.load_default(size=font_px)
    except TypeError:  # Pillow < 10.1 has only the fixed bitmap font
        font = ImageFont.load_default()
    lx0, ly0, lx1, ly1 = LABEL_REGION
    draw.text((width * lx0 + side * 0.06, height * ly0 + side * 0.03), str(k), font=font,
              fill=(255, 255, 255), stroke_width=max(1, font_px // 14), stroke_fill=(0, 0, 0))
    # The thin border that makes seams visible.
    line = max(1, side // 128)
    draw.rectangle([0, 0, width - 1, height - 1], outline=(0, 0, 0), width=line)
    return img


@lru_cache(maxsize=16)
def _atlas(n: int, size: int) -> np.ndarray:
    from PIL import Image

    sheet = Image.new("RGBA", (size, size), (0, 0, 0, 255))
    for k in range(n * n):
        x0, y0, x1, y1 = frame_box(k, n, size)
        sheet.paste(_draw_frame(k, n, x1 - x0, y1 - y0), (x0, y0))
    arr = np.asarray(sheet, dtype=np.uint8).copy()
    arr.flags.writeable = False  # cached and shared: callers copy before editing
    return arr


def atlas(n: int = 3, size: int = 1024) -> np.ndarray:
    """An n x n atlas of n**2 numbered frames as a read-only (size, size, 4) uint8 array."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) \
            or not 1 <= n <= MAX_FRAMES_PER_SIDE:
        raise UsageError("n", f"frames per side must be an integer 1..{MAX_FRAMES_PER_SIDE}, "
                              f"got {n!r}")
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) \
            or not 16 * n <= size <= 8192:
        raise UsageError("size", f"atlas size must be an integer {16 * n}..8192 for n = {n}, "
                                 f"got {size!r}")
    return _atlas(int(n), int(size))


CUBE_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")  # D3D9's face order
CUBE_SIZE = 64   # texels per side of a face of the built-in cube map
VOLUME_SIZE = 32  # texels per side of the built-in volume


def cube_face_colour(face: int) -> tuple[int, int, int]:
    """RGB (0..255) of face ``face`` (0..5 in D3D9 order +X, -X, +Y, -Y, +Z, -Z) of the
    built-in cube map: six hues a sixth of the circle apart."""
    r, g, b = colorsys.hsv_to_rgb(face / 6, _SATURATION, _VALUE)
    return round(r * 255), round(g * 255), round(b * 255)


@lru_cache(maxsize=4)
def cube_faces(size: int = CUBE_SIZE) -> np.ndarray:
    """The built-in cube map, (6, size, size, 4) uint8, read-only: face f is filled with
    ``cube_face_colour(f)`` and its top-left quarter (s, t < 0.5) is white, so each face's
    orientation shows and no two faces are alike."""
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not 2 <= size <= 4096:
        raise UsageError("size", f"cube face size must be an integer 2..4096, got {size!r}")
    faces = np.empty((6, size, size, 4), np.uint8)
    for f in range(6):
        faces[f, ..., :3] = cube_face_colour(f)
    faces[..., 3] = 255
    faces[:, : size // 2, : size // 2, :3] = 255
    faces.flags.writeable = False
    return faces


@lru_cache(maxsize=4)
def colour_volume(size: int = VOLUME_SIZE) -> np.ndarray:
    """The built-in volume, (size, size, size, 4) uint8, read-only: the texel at depth d,
    row y, column x holds the colour of its own centre, RGB = round(255 * ((x, y, d) + 0.5)
    / size), alpha 255 -- so a lookup at (u, v, w) reads about (u, v, w, 1)."""
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not 2 <= size <= 256:
        raise UsageError("size", f"volume size must be an integer 2..256, got {size!r}")
    ramp = np.round(255 * (np.arange(size) + 0.5) / size).astype(np.uint8)
    vol = np.empty((size, size, size, 4), np.uint8)
    vol[..., 0] = ramp[None, None, :]
    vol[..., 1] = ramp[None, :, None]
    vol[..., 2] = ramp[:, None, None]
    vol[..., 3] = 255
    vol.flags.writeable = False
    return vol


BUILTIN_NAMES = ("atlasNxN", "cube", "volume")
BUILTIN_KINDS = {"cube": "cube", "volume": "volume"}  # every other built-in is 2d


def builtin_kind(name: str) -> str:
    """The texture kind ('2d', 'cube' or 'volume') of built-in ``name``."""
    return BUILTIN_KINDS.get(name, "2d")


def builtin_texture(name: str, size: int | None = None) -> np.ndarray:
    """A built-in image by name: 'atlasNxN' for N = 2..16 (e.g. 'atlas3x3'; 2D, ``size``
    default 1024), 'cube' (``cube_faces``) or 'volume' (``colour_volume``)."""
    if name == "cube":
        return cube_faces(CUBE_SIZE if size is None else size)
    if name == "volume":
        return colour_volume(VOLUME_SIZE if size is None else size)
    m = re.fullmatch(r"atlas(\d+)x(\d+)", name) if isinstance(name, str) else None
    if m is None or m.group(1) != m.group(2) or not 2 <= int(m.group(1)) <= MAX_FRAMES_PER_SIDE:
        raise UsageError("name", f"unknown built-in texture {name!r}; expected 'atlasNxN' with "
                                 f"N = 2..{MAX_FRAMES_PER_SIDE} (e.g. 'atlas3x3'), 'cube' or "
                                 f"'volume'")
    return atlas(int(m.group(1)), 1024 if size is None else size)


# -- shipped shaders -------------------------------------------------------------------------

_PACKAGE = Path(__file__).resolve().parent


def shader_dirs() -> tuple[Path, ...]:
    """Where the example shaders are: inside the installed package (a wheel puts them in
    ps2asm/shaders/), then the checkout's shaders/ next to the package."""
    return (_PACKAGE / "shaders", _PACKAGE.parent / "shaders")


def shader_path(name: str) -> Path:
    """The path of a shipped example shader or scene, e.g. ``shader_path("hologram.psh")``;
    works in a checkout and from an installed wheel, from any working directory."""
    if not isinstance(name, str) or not name or Path(name).name != name:
        raise UsageError("name", f"expected a file name such as 'hologram.psh', got {name!r}")
    for folder in shader_dirs():
        if (folder / name).is_file():
            return folder / name
    known = sorted({p.name for d in shader_dirs() if d.is_dir() for p in d.iterdir()
                    if p.suffix in (".psh", ".vsh", ".toml")})
    raise UsageError("name", f"no shipped shader {name!r}; the shipped ones are "
                             f"{', '.join(known) or 'none (broken installation)'}")
