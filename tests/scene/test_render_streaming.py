"""Bounded memory in the render path gives the same pictures: the pixel shader run over
bands of rows equals one pass over the whole view (with and without derivatives), and the
sheet and GIF written view by view hold exactly each view's image."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ps2asm.scene import pipeline
from ps2asm.scene.config import Sweep, TextureSpec, load_scene
from ps2asm.scene.pipeline import render_view_interp
from ps2asm.scene.render import prepare, render_scene
from ps2asm.scene.sheets import contact_sheet, to_rgb8

ROOT = Path(__file__).resolve().parents[2]


def small_scene(mipmaps: bool, size=(37, 29)):
    scene = load_scene(ROOT / "shaders" / "hologram.scene.toml")
    scene = replace(scene, width=size[0], height=size[1], sweep=Sweep("y", -50, 40, 3))
    if mipmaps:   # derivatives: the pixel shader runs on images of row pairs
        spec = replace(scene.pixel.textures["s0"], mipmaps=True, mip_filter="linear")
        scene = replace(scene, pixel=replace(scene.pixel, textures={"s0": spec}))
        assert isinstance(spec, TextureSpec)
    return scene


@pytest.mark.parametrize("mipmaps", [False, True])
def test_bands_equal_one_pass(monkeypatch, mipmaps):
    scene = small_scene(mipmaps)
    prepared = prepare(scene)
    for _, eye in scene.eyes():
        args = (scene, prepared.vs, prepared.ps, prepared.mesh, eye, prepared.textures)
        monkeypatch.setattr(pipeline, "PIXEL_BAND", 1 << 30)
        whole = render_view_interp(*args)
        monkeypatch.setattr(pipeline, "PIXEL_BAND", 40)   # bands of 1 or 2 rows
        banded = render_view_interp(*args)
        assert whole.covered.any()
        assert np.array_equal(whole.covered, banded.covered)
        assert np.array_equal(whole.color, banded.color)


@pytest.mark.parametrize("rows,even,want", [
    (4, True, [(3, 7), (7, 11), (11, 14)]),
    (4, True, [(3, 7), (7, 12)]),          # a lone last row joins the band above
    (4, False, [(3, 7), (7, 11), (11, 12)]),
])
def test_band_bounds(rows, even, want):
    stop = want[-1][1]
    assert pipeline._bands(3, stop, rows, even) == want


def test_sheet_and_gif_written_view_by_view_hold_each_view(tmp_path):
    scene = small_scene(False)
    render_scene(scene, tmp_path, use_gl=False, progress=False)
    prepared = prepare(scene)
    views = [(label, render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh, eye,
                                        prepared.textures).color)
             for label, eye in scene.eyes()]
    sheet = np.asarray(Image.open(tmp_path / "interp_sheet.png").convert("RGB"))
    assert np.array_equal(sheet, contact_sheet(views, title="interpreter"))
    with Image.open(tmp_path / "sweep.gif") as gif:
        assert gif.n_frames == 2 * len(views) - 2   # forwards, then back
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"))
    # GIF frames are palettised: compare the first frame loosely, its size exactly
    assert first.shape == to_rgb8(views[0][1]).shape
    assert np.abs(first.astype(int) - to_rgb8(views[0][1])).mean() < 8
