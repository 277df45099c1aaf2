"""The vectorised rasteriser equals the per-triangle one it replaced (raster_reference.py,
the previous implementation kept verbatim) bit for bit, on random meshes that cross the near
and far planes, overlap, share edges and touch pixel centres exactly; and it drops triangles
with inf/NaN positions the way D3D9 does."""
from __future__ import annotations

import numpy as np
import pytest
from raster_reference import rasterize_reference

from ps2asm.scene import raster
from ps2asm.scene.raster import rasterize


def random_mesh(seed, n_vertices=60, n_triangles=120, snap=False):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.3, 3.0, n_vertices)
    xy = rng.uniform(-1.3, 1.3, (n_vertices, 2)) * w[:, None]
    if snap:   # vertices on pixel centres and edges through them: the fill rule decides
        xy = np.round(xy * 8) / 8
    z = rng.uniform(-0.4, 1.4, n_vertices) * w   # some in front of near, some beyond far
    pos = np.column_stack([xy, z, w])
    tris = rng.integers(0, n_vertices, (n_triangles, 3))
    varyings = {"oT0": rng.normal(size=(n_vertices, 4)), "oD0": rng.uniform(0, 1, (n_vertices, 4))}
    return pos, tris, varyings


def assert_same(got, want):
    assert np.array_equal(got.covered, want.covered)
    assert np.array_equal(got.triangle, want.triangle)
    assert np.array_equal(got.depth, want.depth, equal_nan=True)
    assert got.varyings.keys() == want.varyings.keys()
    for name in want.varyings:
        assert np.array_equal(got.varyings[name], want.varyings[name], equal_nan=True), name


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("options", [{}, {"cull": "cw"}, {"cull": "ccw"},
                                     {"depth_test": False}, {"color_mode": "linear"}])
def test_equals_the_per_triangle_rasteriser(seed, options):
    pos, tris, vary = random_mesh(seed, snap=seed % 2 == 1)
    size = (32, 24) if seed < 3 else (16, 16)
    assert_same(rasterize(pos, tris, vary, *size, **options),
                rasterize_reference(pos, tris, vary, *size, **options))


@pytest.mark.parametrize("depth_test", [True, False])
def test_batches_split_big_triangles_the_same(monkeypatch, depth_test):
    pos, tris, vary = random_mesh(11, n_triangles=40)
    want = rasterize_reference(pos, tris, vary, 40, 30, depth_test=depth_test)
    monkeypatch.setattr(raster, "BATCH_PIXELS", 7)   # many batches, spans split across them
    monkeypatch.setattr(raster, "TRIANGLE_BATCH", 3)  # and the set-up in pieces
    assert_same(rasterize(pos, tris, vary, 40, 30, depth_test=depth_test), want)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 1e300])
@pytest.mark.parametrize("component", [0, 1, 2, 3])
def test_non_finite_positions_drop_their_triangles(bad, component):
    pos, tris, vary = random_mesh(5)
    pos[7, component] = bad
    pos[30, component] = bad
    with np.errstate(over="ignore"):  # beyond float32: inf in float32, as a shader sees it
        pos = pos.astype(np.float32).astype(np.float64)
    dropped = (tris == 7).any(1) | (tris == 30).any(1)
    frags = rasterize(pos, tris, vary, 32, 24)
    assert frags.dropped == int(dropped.sum())
    kept = np.flatnonzero(~dropped)
    want = rasterize_reference(pos, tris[kept], vary, 32, 24)
    # the reference numbers the kept triangles 0..k-1; map them back to mesh indices
    want.triangle = np.where(want.triangle >= 0, kept[np.maximum(want.triangle, 0)], -1)
    assert_same(frags, want)


def test_only_non_finite_triangles_give_an_empty_target():
    pos = np.array([[0, 0, 0.5, 0], [1, 0, 0.5, 1], [0, 1, 0.5, 1]], float)
    with np.errstate(divide="ignore"):
        pos[0] = 1 / pos[0]      # rcp of 0 in the vertex shader: inf and nan
    pos[0, 2] = np.nan
    frags = rasterize(pos, np.array([[0, 1, 2]]), {}, 8, 8)
    assert frags.dropped == 1 and not frags.covered.any()
