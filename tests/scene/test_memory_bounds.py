"""Memory bounds of large runs, measured with tracemalloc (which sees numpy's buffers):
texture set-up keeps one store of the whole mip chain plus bands of float64 work, and a
render keeps one view's buffers and the RGB8 sheets, not every view's float images.
The bounds are the ones stated in the modules (texture_levels.py, pipeline.py, render.py);
before streaming, the same runs took 88 bytes per texel and about 300 bytes per pixel."""
from __future__ import annotations

import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np

from ps2asm.interp.texture_levels import BAND_BYTES
from ps2asm.interp.textures import Texture
from ps2asm.scene.config import Sweep, load_scene
from ps2asm.scene.render import render_scene

ROOT = Path(__file__).resolve().parents[2]


def peak_bytes(fn) -> int:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_rgba8_texture_with_mips_costs_its_store_and_a_band():
    n = 2048
    data = np.random.default_rng(0).integers(0, 256, (n, n, 4), dtype=np.uint8)
    peak = peak_bytes(lambda: Texture(data, filter="linear", mipmaps=True))
    store = 4 * n * n * 4 / 3          # 4 bytes per texel, 1/3 more for the mip chain
    assert peak < store + 3 * BAND_BYTES, peak / (n * n)


def test_render_memory_does_not_grow_with_the_view_count(tmp_path):
    scene = load_scene(ROOT / "shaders" / "hologram.scene.toml")
    size = 768
    peaks = []
    for views in (2, 8):
        s = replace(scene, width=size, height=size, sweep=Sweep("y", -60, 60, views))
        peaks.append(peak_bytes(lambda s=s, views=views: render_scene(
            s, tmp_path / str(views), use_gl=False, progress=False)))
    pixels = size * size
    # per added view: its cell in the RGB8 sheet (3 bytes per pixel) and its GIF frames
    # (1 byte per pixel, shown twice), with room to spare; a float RGBA view is 16
    assert (peaks[1] - peaks[0]) / 6 < 8 * pixels, [p / pixels for p in peaks]
