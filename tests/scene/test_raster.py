"""The D3D9 rasteriser against independent references: exact coverage with Fractions,
the partition property of shared edges, and ray-plane intersection for perspective."""
from fractions import Fraction

import numpy as np
import pytest

from ps2asm.scene.camera import look_at, perspective
from ps2asm.scene.raster import rasterize


def ndc_quad():
    pos = np.array([[-1, -1, 0.5, 1], [-1, 1, 0.5, 1], [1, -1, 0.5, 1], [1, 1, 0.5, 1]], float)
    return pos, np.array([[0, 1, 2], [2, 1, 3]])


@pytest.mark.parametrize("w,h", [(8, 6), (7, 5), (64, 48), (33, 17)])
def test_full_screen_quad_covers_every_pixel_exactly_once(w, h):
    pos, tris = ndc_quad()
    count = np.zeros((h, w), int)
    for t in tris:
        count += rasterize(pos, t[None], {}, w, h).covered
    # D3D9 pixel centres are integer screen coordinates: the quad spans [0, W] x [0, H], so
    # pixel columns 0..W-1 and rows 0..H-1 all lie inside or on a top/left edge.
    assert (count == 1).all()


def test_jittered_mesh_partitions_the_screen():
    rng = np.random.default_rng(3)
    n = 6
    gx, gy = np.meshgrid(np.linspace(-1.4, 1.4, n), np.linspace(-1.4, 1.4, n))
    jitter = rng.uniform(-0.15, 0.15, (2, n, n))
    jitter[:, [0, -1], :] = 0
    jitter[:, :, [0, -1]] = 0
    xs, ys = gx + jitter[0], gy + jitter[1]
    pos = np.stack([xs.ravel(), ys.ravel(), np.full(n * n, 0.5), np.ones(n * n)], 1)
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i, (j + 1) * n + i + 1
            tris += [[a, b, c], [c, b, d]] if (i + j) % 2 else [[a, d, c], [a, b, d]]
    count = np.zeros((40, 50), int)
    for t in tris:
        count += rasterize(pos, np.array([t]), {}, 50, 40).covered
    assert (count == 1).all(), "shared edges must be drawn exactly once (top-left rule)"


def exact_coverage(verts, w, h):
    """Coverage with exact rational arithmetic and the top-left rule, written independently."""
    sx = [(Fraction(x) + 1) * Fraction(w, 2) for x, _ in verts]
    sy = [(1 - Fraction(y)) * Fraction(h, 2) for _, y in verts]
    pts = list(zip(sx, sy))
    area = (pts[1][0] - pts[0][0]) * (pts[2][1] - pts[0][1]) - \
        (pts[2][0] - pts[0][0]) * (pts[1][1] - pts[0][1])
    if area < 0:  # make it clockwise on screen (y down)
        pts = [pts[0], pts[2], pts[1]]
    out = np.zeros((h, w), bool)
    for py in range(h):
        for px in range(w):
            ok = True
            for i in range(3):
                (ax, ay), (bx, by) = pts[i], pts[(i + 1) % 3]
                e = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
                top = by == ay and bx > ax
                left = by < ay
                ok &= e > 0 or (e == 0 and (top or left))
            out[py, px] = ok
    return out


@pytest.mark.parametrize("verts", [
    [(-1, 1), (0, 1), (-1, 0)],  # edges through pixel centres: top and left edges included
    [(-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)],
    [(0.25, 0.75), (-0.75, -0.25), (0.75, -0.75)],
    [(-1, -1), (1, 1), (1, -1)],
])
def test_coverage_matches_exact_arithmetic(verts):
    w, h = 16, 12
    pos = np.array([[x, y, 0.5, 1.0] for x, y in verts])
    got = rasterize(pos, np.array([[0, 1, 2]]), {}, w, h).covered
    np.testing.assert_array_equal(got, exact_coverage(verts, w, h))


def test_ndc_origin_is_the_centre_of_pixel_w2_h2():
    # a tiny triangle around NDC (0, 0) covers exactly pixel (320, 240) of 640 x 480
    e = 0.001
    pos = np.array([[-e, -e, 0.5, 1], [0, e, 0.5, 1], [e, -e, 0.5, 1]], float)
    cov = rasterize(pos, np.array([[0, 1, 2]]), {}, 640, 480).covered
    assert cov.sum() == 1 and cov[240, 320]


def test_perspective_correct_uv_matches_ray_plane_intersection():
    w, h = 64, 48
    # a unit quad in the z = 0 plane seen at an angle
    verts = np.array([[-1, 1, 0, 1], [1, 1, 0, 1], [-1, -1, 0, 1], [1, -1, 0, 1]], float)
    uv = np.array([[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [1, 1, 0, 1]], float)
    eye = np.array([1.5, 0.3, 2.5])
    view = look_at(eye, (0, 0, 0), (0, 1, 0))
    proj = perspective(60, w / h, 0.1, 10)
    m = proj @ view
    clip = verts @ m.T
    frags = rasterize(clip, np.array([[0, 1, 2], [2, 1, 3]]), {"oT0": uv}, w, h)
    inv = np.linalg.inv(m)
    ys, xs = np.nonzero(frags.covered)
    worst = 0.0
    for y, x in zip(ys, xs):
        # the ray through the D3D9 pixel centre (x, y): unproject two depths, cut z = 0
        ndc = np.array([x / (w / 2) - 1, 1 - y / (h / 2)])
        p0 = inv @ np.array([ndc[0], ndc[1], 0.0, 1.0])
        p1 = inv @ np.array([ndc[0], ndc[1], 1.0, 1.0])
        p0, p1 = p0[:3] / p0[3], p1[:3] / p1[3]
        t = -p0[2] / (p1[2] - p0[2])
        hit = p0 + t * (p1 - p0)
        expect = np.array([(hit[0] + 1) / 2, (1 - hit[1]) / 2])
        worst = max(worst, np.abs(frags.varyings["oT0"][y, x, :2] - expect).max())
    # float32 output of float64 set-up: a few float32 ulps of values in [0, 1]
    assert worst < 4 * np.finfo(np.float32).eps
    assert frags.covered.sum() > 500


def test_near_plane_clipping_keeps_the_visible_part():
    # one vertex behind the eye (w < 0): the visible part is still drawn, nothing crashes
    pos = np.array([[-0.5, -0.5, 0.5, 1], [0.5, -0.5, 0.5, 1], [0.0, 0.5, -1.0, -0.5]], float)
    frags = rasterize(pos, np.array([[0, 1, 2]]), {"oT0": np.eye(3, 4)}, 32, 32)
    assert 0 < frags.covered.sum() < 32 * 32
    assert np.isfinite(frags.varyings["oT0"]).all()
    assert (frags.depth[frags.covered] >= 0).all()


def test_culling_by_screen_winding():
    pos, tris = ndc_quad()
    cw = rasterize(pos, tris[:1], {}, 8, 8, cull="cw").covered.sum()
    ccw = rasterize(pos, tris[:1], {}, 8, 8, cull="ccw").covered.sum()
    none = rasterize(pos, tris[:1], {}, 8, 8).covered.sum()
    assert none > 0 and sorted([cw, ccw]) == [0, none]
