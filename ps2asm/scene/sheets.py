"""Images a render writes: contact sheets with labels, difference images, an animated GIF."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..files import output_path


def to_rgb8(color: np.ndarray) -> np.ndarray:
    c = np.nan_to_num(np.asarray(color, np.float64)[..., :3], nan=0.0)
    return (np.clip(c, 0, 1) * 255 + 0.5).astype(np.uint8)


def contact_sheet(views: list[tuple[str, np.ndarray]], *, title: str = "", columns: int | None = None
                  ) -> np.ndarray:
    """Tile labelled views (H, W, 3|4 floats in [0, 1]) into one RGB8 image."""
    from PIL import Image, ImageDraw, ImageFont
    n = len(views)
    cols = columns or math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    h, w = views[0][1].shape[:2]
    pad, label_h, title_h = 6, 18, 22 if title else 0
    sheet = Image.new("RGB", (cols * (w + pad) + pad, title_h + rows * (h + label_h + pad) + pad),
                      (24, 24, 28))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    if title:
        draw.text((pad, 4), title, fill=(230, 230, 230), font=font)
    for i, (label, img) in enumerate(views):
        r, c = divmod(i, cols)
        x = pad + c * (w + pad)
        y = title_h + pad + r * (h + label_h + pad)
        sheet.paste(Image.fromarray(to_rgb8(img), "RGB"), (x, y + label_h))
        draw.text((x + 2, y + 3), label, fill=(230, 230, 230), font=font)
    return np.asarray(sheet)


def difference_image(a: np.ndarray, b: np.ndarray, gain: float = 16.0) -> np.ndarray:
    d = np.abs(np.nan_to_num(a.astype(np.float64)) - np.nan_to_num(b.astype(np.float64)))
    return np.clip(d[..., :3] * gain, 0, 1)


def save_png(rgb: np.ndarray, path) -> Path:
    from PIL import Image
    path = Path(path)
    with output_path(path) as target:
        Image.fromarray(rgb).save(target, format="PNG")
    return path


def save_gif(frames: list[np.ndarray], path, *, ms_per_frame: int = 250) -> Path:
    from PIL import Image
    path = Path(path)
    images = [Image.fromarray(to_rgb8(f), "RGB") for f in frames]
    # ping-pong so the card swings back and forth like the seed's demo
    seq = images + images[-2:0:-1]
    with output_path(path) as target:
        seq[0].save(target, format="GIF", save_all=True, append_images=seq[1:], duration=ms_per_frame,
                    loop=0)
    return path
