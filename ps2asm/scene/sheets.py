"""Images a render writes: contact sheets with labels, difference images, an animated GIF."""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..files import output_path

# Pillow loads when a sheet is made, never at module level (tests/test_layers.py), so its
# image class cannot be named in hints
PILImage = Any


def to_rgb8(color: np.ndarray) -> np.ndarray:
    """(H, W, 3|4) floats in [0, 1] -> (H, W, 3) uint8, in bands of rows (no full-size
    float64 copy)."""
    color = np.asarray(color)
    out = np.empty(color.shape[:-1] + (3,), np.uint8)
    band = max(1, (8 << 20) // max(1, color[0].size * 8))
    for r in range(0, len(color), band):
        c = np.nan_to_num(np.asarray(color[r:r + band, ..., :3], np.float64), nan=0.0)
        out[r:r + band] = np.clip(c, 0, 1) * 255 + 0.5
    return out


class ContactSheet:
    """A sheet of ``count`` labelled cells of (h, w) pixels, filled one view at a time (so a
    render keeps one RGB8 canvas instead of every view's float image)."""

    PAD, LABEL_H = 6, 18

    def __init__(self, count: int, h: int, w: int, *, title: str = "", columns: int | None = None):
        from PIL import Image, ImageDraw, ImageFont
        self.count = count
        self.cols = columns or math.ceil(math.sqrt(count))
        rows = math.ceil(count / self.cols)
        self.h, self.w = h, w
        self.title_h = 22 if title else 0
        pad = self.PAD
        self.image = Image.new("RGB", (self.cols * (w + pad) + pad,
                                       self.title_h + rows * (h + self.LABEL_H + pad) + pad),
                               (24, 24, 28))
        self._draw = ImageDraw.Draw(self.image)
        self._font = ImageFont.load_default()
        if title:
            self._draw.text((pad, 4), title, fill=(230, 230, 230), font=self._font)

    def _corner(self, index: int) -> tuple[int, int]:
        r, c = divmod(index, self.cols)
        return (self.PAD + c * (self.w + self.PAD),
                self.title_h + self.PAD + r * (self.h + self.LABEL_H + self.PAD))

    def add(self, index: int, label: str, img: np.ndarray) -> None:
        """Cell ``index``: the view (floats in [0, 1], or RGB8 uint8) and its label."""
        from PIL import Image
        rgb = img if img.dtype == np.uint8 and img.shape[-1] == 3 else to_rgb8(img)
        x, y = self._corner(index)
        self.image.paste(Image.fromarray(rgb, "RGB"), (x, y + self.LABEL_H))
        self._draw.text((x + 2, y + 3), label, fill=(230, 230, 230), font=self._font)

    def cell(self, index: int) -> PILImage:
        """The view in cell ``index`` as a PIL image (a copy)."""
        x, y = self._corner(index)
        return self.image.crop((x, y + self.LABEL_H, x + self.w, y + self.LABEL_H + self.h))

    def array(self) -> np.ndarray:
        return np.asarray(self.image)


def contact_sheet(views: list[tuple[str, np.ndarray]], *, title: str = "",
                  columns: int | None = None) -> np.ndarray:
    """Tile labelled views (H, W, 3|4 floats in [0, 1]) into one RGB8 image."""
    h, w = views[0][1].shape[:2]
    sheet = ContactSheet(len(views), h, w, title=title, columns=columns)
    for i, (label, img) in enumerate(views):
        sheet.add(i, label, img)
    return sheet.array()


def difference_image(a: np.ndarray, b: np.ndarray, gain: float = 16.0) -> np.ndarray:
    d = np.abs(np.nan_to_num(a.astype(np.float64)) - np.nan_to_num(b.astype(np.float64)))
    return np.clip(d[..., :3] * gain, 0, 1)


def save_png(rgb: np.ndarray, path: Path | str) -> Path:
    from PIL import Image
    path = Path(path)
    with output_path(path) as target:
        Image.fromarray(rgb).save(target, format="PNG")
    return path


def save_gif(frames: ContactSheet | Iterable[np.ndarray | PILImage], path: Path | str, *,
             ms_per_frame: int = 250) -> Path:
    """An animated GIF of the frames (float arrays, or PIL images) played forwards then
    backwards.  ``frames`` may be a ContactSheet: its cells are the frames, cropped one at a
    time as the GIF is written."""
    from PIL import Image
    path = Path(path)
    frame: Callable[[int], PILImage]
    if isinstance(frames, ContactSheet):
        sheet, count = frames, frames.count
        frame = sheet.cell
    else:
        images = [f if isinstance(f, Image.Image) else Image.fromarray(to_rgb8(f), "RGB")
                  for f in frames]
        count = len(images)
        frame = images.__getitem__
    # ping-pong so the card swings back and forth like the seed's demo
    order = list(range(count)) + list(range(count - 2, 0, -1))
    with output_path(path) as tmp:
        frame(order[0]).save(tmp, format="GIF", save_all=True,
                             append_images=(frame(i) for i in order[1:]),
                             duration=ms_per_frame, loop=0)
    return path
