"""The interpreter's scene pipeline (vs -> D3D9 rasteriser -> ps -> render target) on tiny
scenes whose pictures are known from first principles: the card's footprint from the pinhole
projection, flat colours, texkill, oD# saturation, and the hologram's frame at angle 0."""
from __future__ import annotations

import colorsys
import math
from dataclasses import replace

import numpy as np
import pytest

from ps2asm.assets import frame_hue
from ps2asm.scene.config import Sweep, load_scene
from ps2asm.scene.pipeline import render_view_interp
from ps2asm.scene.render import prepare

SIZE = 16
DISTANCE = 3.0
FOV = 50.0
CARD = 1.0
CLEAR = (0.1, 0.2, 0.3, 1.0)

VS_UV = """vs_2_0
dcl_position v0
dcl_texcoord v2
m4x4 oPos, v0, c0
mov oT0, v2
"""


def tiny_scene(tmp_path, ps: str, vs: str = VS_UV, *, vertex_constants: str = "",
               pixel_constants: str = "c0 = [0.2, 0.4, 0.6, 1.0]", extra: str = ""):
    (tmp_path / "t.vsh").write_text(vs)
    (tmp_path / "t.psh").write_text(ps)
    text = f"""
[scene]
width = {SIZE}
height = {SIZE}
clear = {list(CLEAR)}
{extra}

[vertex]
shader = "t.vsh"
wvp = "c0"
[vertex.constants]
{vertex_constants}

[pixel]
shader = "t.psh"
[pixel.constants]
{pixel_constants}

[mesh]
kind = "quad"
size = [{CARD}, {CARD}]

[camera]
distance = {DISTANCE}
fov_y = {FOV}
"""
    path = tmp_path / "t.scene.toml"
    path.write_text(text)
    return load_scene(path)


def render(scene, eye=None):
    prepared = prepare(scene, specialize=False)
    eye = scene.camera.eye if eye is None else eye
    return render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh, eye,
                              prepared.textures)


def card_rectangle():
    """Screen-space extent (X0, X1) = (Y0, Y1) of the card seen head-on, from the pinhole
    model (not the code's matrices): half-width / distance * cot(fov / 2) in NDC, then D3D9's
    viewport X = (x + 1) W / 2 with pixel centres on integers."""
    e = (CARD / 2) / DISTANCE / math.tan(math.radians(FOV) / 2)
    return (1 - e) * SIZE / 2, (1 + e) * SIZE / 2


def expected_footprint():
    lo, hi = card_rectangle()
    centres = np.arange(SIZE)
    inside = (centres >= lo) & (centres < hi)  # left/top edges in, right/bottom out
    return inside[:, None] & inside[None, :]


def q8(v):
    """An RGBA8 render target's value: round half up to a multiple of 1/255."""
    return np.floor(np.clip(np.asarray(v, np.float64), 0, 1) * 255 + 0.5) / 255


FLAT_PS = """ps_2_0
mov oC0, c0
"""


def test_card_fills_the_projected_rectangle(tmp_path):
    view = render(tiny_scene(tmp_path, FLAT_PS))
    lo, hi = card_rectangle()
    assert 5 < lo < 6 and 10 < hi < 11  # the set-up: edges well away from pixel centres
    np.testing.assert_array_equal(view.covered, expected_footprint())
    assert view.covered.sum() == 25


def test_flat_colour_in_covered_pixels_and_clear_colour_elsewhere(tmp_path):
    view = render(tiny_scene(tmp_path, FLAT_PS))
    inside = expected_footprint()
    assert view.color.shape == (SIZE, SIZE, 4) and view.color.dtype == np.float32
    np.testing.assert_array_equal(view.color[inside], np.broadcast_to(
        q8([0.2, 0.4, 0.6, 1.0]).astype(np.float32), (int(inside.sum()), 4)))
    np.testing.assert_array_equal(view.color[~inside], np.broadcast_to(
        q8(CLEAR).astype(np.float32), (int((~inside).sum()), 4)))


def test_texkill_pixels_keep_the_clear_colour(tmp_path):
    # t0 = (u - 0.45, v, 0, 1): texkill discards the pixels left of u = 0.45.  Seen head-on
    # the card's w is the same at every vertex, so u is affine in screen x.
    vs = VS_UV.replace("mov oT0, v2", "add oT0, v2, c5")
    ps = "ps_2_0\ndcl t0\ntexkill t0\nmov oC0, c0\n"
    view = render(tiny_scene(tmp_path, ps, vs, vertex_constants="c5 = [-0.45, 0, 0, 0]"))
    lo, hi = card_rectangle()
    u = (np.arange(SIZE) - lo) / (hi - lo)
    kept = expected_footprint() & (u >= 0.45)[None, :]
    killed = expected_footprint() & ~kept
    assert killed.sum() == 10 and kept.sum() == 15  # columns 6, 7 go; 8, 9, 10 stay
    np.testing.assert_array_equal(view.covered, kept)
    np.testing.assert_array_equal(view.color[killed], np.broadcast_to(
        q8(CLEAR).astype(np.float32), (10, 4)))
    np.testing.assert_array_equal(view.color[kept], np.broadcast_to(
        q8([0.2, 0.4, 0.6, 1.0]).astype(np.float32), (15, 4)))


def test_vertex_colours_reach_the_pixel_shader_saturated(tmp_path):
    # SM2 clamps oD# to [0, 1] before interpolation: (2, -1, 0.25, 3) arrives as
    # (1, 0, 0.25, 1) and the render target stores (255, 0, 64, 255) / 255.
    vs = VS_UV + "mov oD0, c6\n"
    ps = "ps_2_0\ndcl v0\nmov oC0, v0\n"
    view = render(tiny_scene(tmp_path, ps, vs, vertex_constants="c6 = [2, -1, 0.25, 3]"))
    inside = expected_footprint()
    want = np.array([255, 0, 64, 255], np.float32) / np.float32(255)
    np.testing.assert_array_equal(view.color[inside],
                                  np.broadcast_to(want, (int(inside.sum()), 4)))


def test_inputs_the_vertex_shader_does_not_write_read_0001(tmp_path):
    ps = "ps_2_0\ndcl t3\nmov oC0, t3\n"
    view = render(tiny_scene(tmp_path, ps))
    inside = expected_footprint()
    np.testing.assert_array_equal(view.color[inside],
                                  np.broadcast_to(np.float32([0, 0, 0, 1]), (25, 4)))


def test_culling_follows_the_screen_winding(tmp_path):
    # The quad's triangles run clockwise as the viewer sees them from +z (mesh.py's order).
    counts = {}
    for cull in ("none", "cw", "ccw"):
        scene = tiny_scene(tmp_path, FLAT_PS, extra=f'cull = "{cull}"')
        counts[cull] = int(render(scene).covered.sum())
        behind = render(scene, eye=(0.0, 0.0, -DISTANCE))
        counts[cull + " behind"] = int(behind.covered.sum())
    assert counts == {"none": 25, "none behind": 25, "cw": 0, "cw behind": 25,
                      "ccw": 25, "ccw behind": 0}


def shipped(root, size=64):
    scene = load_scene(root / "shaders" / "hologram.scene.toml")
    return replace(scene, width=size, height=size)


def test_hologram_at_angle_0_shows_the_middle_frame(root):
    """Seen head-on, the card's centre column has Eye.T = 0, so DP = 1/2 exactly and the
    seed's frame index floor(N^2 DP) = floor(4.5) = 4: the middle of frames 0..8.  Every
    mark drawn on a frame is neutral grey (assets.py), so the column's mean colour has the
    hue of frame 4's background, and its neighbours' hues are 1/9 away."""
    scene = shipped(root)
    prepared = prepare(scene)
    eyes = dict(scene.eyes())
    view = render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh, eyes["+0°"],
                              prepared.textures)
    column = view.covered[:, scene.width // 2]
    assert column.sum() > scene.height // 3
    mean = view.color[column, scene.width // 2, :3].astype(np.float64).mean(0)
    hue = colorsys.rgb_to_hsv(*mean)[0]
    assert abs(hue - frame_hue(4, 3)) < 0.02, (hue, frame_hue(4, 3))


def test_hologram_sweep_changes_frames(root):
    """The frame at the card's centre changes with the orbit angle: the hue of the centre
    column's mean colour (see above) lands on a different frame's hue at each view."""
    scene = replace(shipped(root, 48), sweep=Sweep("y", -45, 45, 3))
    prepared = prepare(scene)
    hues = []
    for _, eye in scene.eyes():
        view = render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh, eye,
                                  prepared.textures)
        c = scene.width // 2
        column = view.color[view.covered[:, c], c, :3].astype(np.float64)
        hues.append(colorsys.rgb_to_hsv(*column.mean(0))[0])
    frames = [h * 9 for h in hues]
    assert all(abs(f - round(f)) < 0.2 for f in frames), frames  # each one frame's hue
    assert len({round(f) % 9 for f in frames}) == 3, frames


@pytest.mark.parametrize("label", ["-60°", "+60°"])
def test_card_rows_have_no_holes_at_steep_angles(root, label):
    """A convex card covers one run of pixels per row.  Regression: the two triangles'
    shared diagonal used to drop pixels that rounding put outside both triangles."""
    scene = shipped(root, 96)
    prepared = prepare(scene, specialize=False)
    view = render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh,
                              dict(scene.eyes())[label], prepared.textures)
    for row in view.covered:
        xs = np.nonzero(row)[0]
        if xs.size:
            assert xs[-1] - xs[0] + 1 == xs.size
