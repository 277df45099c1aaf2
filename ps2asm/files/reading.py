"""Reading input files — arrays (.npy/.npz), images, text — with the checks that keep a bad
file from becoming a traceback or an allocation of whatever its header claims.

* .npy/.npz: the array header's size is checked against the bytes the file (or the zip member)
  really holds before anything is allocated; pickled objects are refused.
* Images: at most ``MAX_IMAGE_PIXELS`` pixels (a decompression bomb is refused before it is
  decoded); 16-bit greyscale is read at its depth (texel k → k/65535, not clipped to 8 bits).
* Every failure is ``FILE: error: cannot read: REASON`` (exit 1).
"""
from __future__ import annotations

import os
import warnings
import zipfile
from pathlib import Path
from typing import IO, TYPE_CHECKING

from ..diagnostics import UsageError
from .errors import FileError, reporting

if TYPE_CHECKING:
    import numpy as np

MAX_IMAGE_PIXELS = 8192 * 8192  # the largest D3D9 texture (and render) side, squared
SCENE_TEXT_LIMIT = 16 * 2**20  # a scene file is a page of TOML
MESH_TEXT_LIMIT = 512 * 2**20  # a JSON mesh of a few million vertices
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tga", ".gif", ".tif", ".tiff")


def read_text(path: str | os.PathLike[str], *, limit: int | None = None) -> str:
    """A UTF-8 text file (optionally at most ``limit`` bytes)."""
    path = Path(path)
    with reporting(path, "cannot read"):
        with open(path, "rb") as fh:
            data = fh.read() if limit is None else fh.read(limit + 1)
        if limit is not None and len(data) > limit:
            raise FileError(path, f"cannot read: larger than {limit} bytes")
        return data.decode("utf-8")


def _checked_npy(fh: IO[bytes], available: int, path: Path, name: str = "") -> np.ndarray:
    """Read one .npy stream after checking its header against ``available`` bytes."""
    import numpy as np
    fmt = np.lib.format
    where = f" (array {name!r})" if name else ""
    version = fmt.read_magic(fh)
    if version == (1, 0):
        shape, fortran, dtype = fmt.read_array_header_1_0(fh)
    else:
        shape, fortran, dtype = fmt.read_array_header_2_0(fh)
    if dtype.hasobject:
        raise FileError(path, f"cannot read{where}: holds Python objects (pickles are refused)")
    count = 1
    for n in shape:
        count *= int(n)
    claimed = count * dtype.itemsize
    available -= fh.tell()  # the bytes after the header
    if claimed > available:
        raise FileError(path, f"cannot read{where}: the header claims {claimed} bytes of "
                              f"{dtype} {tuple(shape)} but the file holds {available} "
                              "after the header")
    # read straight into the array: one copy of the data in memory, not two
    arr = np.empty(shape, dtype=dtype, order="F" if fortran else "C")
    target = (arr.T if fortran else arr).reshape(-1).view(np.uint8)  # a view, C-contiguous
    got = 0
    while got < claimed:
        # typeshed's IO has no readinto; both streams here (open(), ZipFile.open) do
        n = fh.readinto(target[got:])  # type: ignore[attr-defined]
        if not n:
            raise FileError(path, f"cannot read{where}: the file ends early (truncated?)")
        got += n
    return arr


def read_npy(path: str | os.PathLike[str]) -> np.ndarray:
    path = Path(path)
    with reporting(path, "cannot read"):
        size = path.stat().st_size
        with open(path, "rb") as fh:
            return _checked_npy(fh, size, path)


def read_npz(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Every array of a .npz by name (at least one: an empty archive is an error)."""
    path = Path(path)
    with reporting(path, "cannot read"):
        out = {}
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                name = info.filename[:-4]
                with zf.open(info) as fh:
                    out[name] = _checked_npy(fh, info.file_size, path, name)
        if not out:
            raise FileError(path, "cannot read: the archive holds no arrays")
        return out


def read_image(path: str | os.PathLike[str]) -> np.ndarray:
    """An image as an array: uint8 (H, W, 4) RGBA, or float32 (H, W, 4) in [0, 1] for 16-bit
    greyscale, whose levels 8 bits would lose (grey k → (k, k, k, 65535) / 65535)."""
    import numpy as np
    from PIL import Image
    path = Path(path)
    with reporting(path, "cannot read image"):
        with warnings.catch_warnings():
            # Pillow's own bomb warning; the explicit limit below says more
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            try:
                im = Image.open(path)
            except Image.DecompressionBombError:
                raise FileError(path, f"cannot read image: more than {MAX_IMAGE_PIXELS} pixels "
                                      "(8192 x 8192), refused as a decompression bomb") from None
        with im:
            w, h = im.size
            if w * h > MAX_IMAGE_PIXELS:
                raise FileError(path, f"cannot read image: {w} x {h} = {w * h} pixels, more "
                                      f"than the limit of {MAX_IMAGE_PIXELS} (8192 x 8192)")
            if im.mode in ("I;16", "I;16L", "I;16B", "I;16N", "I"):
                grey = np.asarray(im).astype(np.float32) / np.float32(65535.0)
                grey = np.clip(grey, 0.0, 1.0)
                out = np.empty(grey.shape + (4,), np.float32)
                out[..., :3] = grey[..., None]
                out[..., 3] = 1.0
                return out
            return np.asarray(im.convert("RGBA"))


def load_array(path: str | os.PathLike[str],
               what: str) -> np.ndarray | dict[str, np.ndarray]:
    """A .npy array, a dict of a .npz's arrays, or an image array, by the file's suffix."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".npy", ".npz") + IMAGE_SUFFIXES:
        raise UsageError(what, f"unsupported file type {p.suffix!r} (use .npy, .npz or .png)")
    if not p.exists():
        raise UsageError(what, f"no such file: {path}")
    if p.is_dir():
        raise FileError(p, "cannot read: is a directory")
    if suffix == ".npz":
        return read_npz(p)
    if suffix == ".npy":
        return read_npy(p)
    return read_image(p)
