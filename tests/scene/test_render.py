"""The GL scene pipeline (Mesa llvmpipe) against the interpreter pipeline, and the render
command end to end.

The bound claimed for the shipped hologram scene, interior pixels (both engines cover the
pixel and its 8 neighbours), RGBA8 target:
- at most 2 8-bit steps, in at most 5% of the interior pixels.  Why: the shaders' arithmetic
  is bit-exact in glsl450 (``precise``), so what differs is (a) llvmpipe's bilinear filter,
  which weights RGBA8 texels in 1/255 steps (<= 1.8/255 from a float bilinear, measured in
  shared/notes/headless-gl.md) and (b) the varyings, interpolated by llvmpipe in float32 plane
  equations where the interpreter interpolates in float64 and rounds once: a colour near a
  rounding midpoint can land one step either way.
- with the same texels uploaded as float (``float_textures=True``, removing (a)): at most 1
  step in at most 0.2% of the interior pixels (only (b) is left).
Measured at 256 x 256 over the 9 views: 3115 of 246550 interior pixels differ, by 1 step
(mean 0.0126 steps); with float texels 23 differ; 4 edge pixels differ in coverage.
"""
from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest
from test_pipeline import DISTANCE, FLAT_PS, VS_UV, expected_footprint, q8, tiny_scene

from ps2asm.scene.agreement import Agreement, compare_views, interior_mask
from ps2asm.scene.config import Sweep, load_scene
from ps2asm.scene.pipeline import render_view_interp
from ps2asm.scene.render import prepare

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def gl(gl_renderer):
    from ps2asm.scene.gl_pipeline import GlScenePipeline
    return GlScenePipeline


def both(gl, scene, eyes=None, **options):
    prepared = prepare(scene)
    pipeline = gl(prepared, **options)
    out = []
    for eye in eyes or [scene.camera.eye]:
        a = render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh, eye,
                               prepared.textures)
        out.append((a, pipeline.render(eye)))
    pipeline.release()
    return out


def shipped_small(root, size=96, steps=3):
    scene = load_scene(root / "shaders" / "hologram.scene.toml")
    return replace(scene, width=size, height=size, sweep=Sweep("y", -60, 60, steps))


def check_coverage_edges(a, b):
    """Coverage may differ only on the boundary: each pixel one engine covers alone has an
    uncovered 4-neighbour in that engine; and the count stays a sliver of the perimeter."""
    for mine, other in ((a.covered, b.covered), (b.covered, a.covered)):
        alone = mine & ~other
        edge = mine & ~interior_mask(mine)
        assert not (alone & ~edge).any()
        assert alone.sum() <= max(2, 0.02 * edge.sum())


def test_gl_agrees_with_the_interpreter_on_the_hologram_scene(gl, root):
    scene = shipped_small(root)
    pairs = both(gl, scene, [eye for _, eye in scene.eyes()])
    agreements = []
    for a, b in pairs:
        assert b.color.shape == a.color.shape and b.color.dtype == np.float32
        check_coverage_edges(a, b)
        agreements.append(compare_views(a, b))
    total = Agreement.combine(agreements)
    assert total.interior_pixels > 3 * 96 * 96 // 5  # the card fills much of each view
    assert total.interior_max_steps <= 2
    assert total.interior_differing <= 0.05 * total.interior_pixels


def test_float_texels_leave_only_interpolation_rounding(gl, root):
    scene = shipped_small(root)
    pairs = both(gl, scene, [eye for _, eye in scene.eyes()], float_textures=True)
    total = Agreement.combine([compare_views(a, b) for a, b in pairs])
    assert total.interior_max_steps <= 1
    assert total.interior_differing <= 0.002 * total.interior_pixels


def test_gl_card_footprint_and_flat_colour_are_exact(gl, tmp_path):
    # Edges lie ~0.14 pixel from the nearest centres, far beyond llvmpipe's 1/256 snapping:
    # the footprint must be exactly the pinhole projection, with D3D9's pixel centres.
    ((a, b),) = both(gl, tiny_scene(tmp_path, FLAT_PS))
    inside = expected_footprint()
    np.testing.assert_array_equal(b.covered, inside)
    np.testing.assert_array_equal(b.color[inside], np.broadcast_to(
        q8([0.2, 0.4, 0.6, 1.0]).astype(np.float32), (25, 4)))
    np.testing.assert_array_equal(b.color, a.color)


def test_gl_pixel_centres_follow_d3d9_not_gl(gl, tmp_path):
    """A card whose left edge sits 0.25 pixel right of a D3D9 pixel centre column (and
    0.25 left of GL's centre): D3D9 leaves that column out, GL without the fix-up would fill
    it.  Rows likewise (D3D9's y points down)."""
    size = 16
    card = 2 * 5.25 / size * DISTANCE * np.tan(np.radians(25.0))  # NDC half-width 2.75/8
    scene = tiny_scene(tmp_path, FLAT_PS)
    scene = replace(scene, mesh={"kind": "quad", "size": [card, card]})
    ((a, b),) = both(gl, scene)
    cols = np.nonzero(b.covered.any(0))[0]
    rows = np.nonzero(b.covered.any(1))[0]
    # X = (1 -+ 2.75/8) * 8 = 5.25 .. 10.75: centres 6..10 in, columns 5 and 11 out
    assert (cols.min(), cols.max(), rows.min(), rows.max()) == (6, 10, 6, 10)
    np.testing.assert_array_equal(b.covered, a.covered)


def test_gl_texkill_and_vertex_colour_rules(gl, tmp_path):
    vs = VS_UV.replace("mov oT0, v2", "add oT0, v2, c5") + "mov oD0, c6\n"
    ps = "ps_2_0\ndcl t0\ndcl v0\ntexkill t0\nmov oC0, v0\n"
    scene = tiny_scene(tmp_path, ps, vs, vertex_constants="c5 = [-0.45, 0, 0, 0]\n"
                       "c6 = [2, -1, 0.25, 3]")
    ((a, b),) = both(gl, scene)
    assert 0 < b.covered.sum() < expected_footprint().sum()  # some pixels were discarded
    np.testing.assert_array_equal(b.covered, a.covered)
    want = np.array([255, 0, 64, 255], np.float32) / np.float32(255)  # oD0 saturated
    np.testing.assert_array_equal(b.color[b.covered],
                                  np.broadcast_to(want, (int(b.covered.sum()), 4)))
    np.testing.assert_array_equal(b.color, a.color)


def test_gl_inputs_the_vertex_shader_does_not_write_read_0001(gl, tmp_path):
    ((a, b),) = both(gl, tiny_scene(tmp_path, "ps_2_0\ndcl t3\nmov oC0, t3\n"))
    np.testing.assert_array_equal(b.color[b.covered],
                                  np.broadcast_to(np.float32([0, 0, 0, 1]), (25, 4)))


def test_gl_culling_matches_the_interpreter(gl, tmp_path):
    for cull in ("none", "cw", "ccw"):
        scene = tiny_scene(tmp_path, FLAT_PS, extra=f'cull = "{cull}"')
        for (a, b) in both(gl, scene, [(0.0, 0.0, DISTANCE), (0.0, 0.0, -DISTANCE)]):
            np.testing.assert_array_equal(b.covered, a.covered)


@pytest.mark.parametrize("mode", ["perspective", "linear"])
def test_gl_colour_interpolation_modes(gl, tmp_path, mode):
    """oD0 = (u, v, 0, 1) on a card seen at 60 degrees: the two modes give different
    pictures, and GL matches the interpreter in each within 1 step (interpolation rounding)."""
    vs = VS_UV + "mov oD0, v2\n"
    ps = "ps_2_0\ndcl v0\nmov oC0, v0\n"
    scene = tiny_scene(tmp_path, ps, vs, extra=f'color_interpolation = "{mode}"')
    scene = replace(scene, width=32, height=32)
    eye = (DISTANCE * np.sin(np.radians(60)), 0.0, DISTANCE * np.cos(np.radians(60)))
    ((a, b),) = both(gl, scene, [eye])
    ag = compare_views(a, b)
    assert ag.interior_pixels > 20 and ag.interior_max_steps <= 1
    other = replace(scene, color_interpolation="linear" if mode == "perspective"
                    else "perspective")
    ((c, _),) = both(gl, other, [eye])
    steps = np.abs(np.round(a.color * 255) - np.round(c.color * 255))[a.covered & c.covered]
    assert steps.max() >= 3  # the modes are told apart


def test_render_command_writes_every_file(gl, root, tmp_path):
    from PIL import Image

    from ps2asm.cli import main
    text = (root / "shaders" / "hologram.scene.toml").read_text()
    text = re.sub(r"(?m)^width = \d+", "width = 48", text)
    text = re.sub(r"(?m)^height = \d+", "height = 48", text)
    text = re.sub(r"(?m)^steps = \d+", "steps = 3", text)
    for name in ("hologram.vsh", "hologram.psh"):
        text = text.replace(f'"{name}"', json.dumps(str(root / "shaders" / name)))
    scene_file = tmp_path / "small.scene.toml"
    scene_file.write_text(text)
    out = tmp_path / "out"
    assert main(["render", str(scene_file), "-o", str(out), "--quiet"]) == 0
    for name in ("interp_sheet.png", "gl_sheet.png", "diff_sheet.png"):
        with Image.open(out / name) as im:
            assert im.format == "PNG" and im.width > 2 * 48  # 3 views: 2 columns
    with Image.open(out / "sweep.gif") as im:
        assert im.n_frames == 4  # 3 views, ping-pong: 0 1 2 1
    summary = json.loads((out / "summary.json").read_text())
    assert "llvmpipe" in summary["gl_renderer"]
    assert summary["agreement"]["views"] == 3
    text = (out / "summary.txt").read_text()
    pixel_table = text.split("specialisation of the pixel shader:")[1].split("specialisation")[0]
    row = re.search(r"(?m)^texture slots\s+(\d+)\s+(\d+)", pixel_table)
    assert row and (int(row[1]), int(row[2])) == (3, 1)  # blend 0: one lookup, not three
    assert "engine agreement:" in text and "time per view:" in text
