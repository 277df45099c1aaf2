"""The built-in atlases: layout, distinct frames, labels, background hues."""
from __future__ import annotations

import colorsys

import numpy as np
import pytest

from ps2asm import UsageError
from ps2asm.assets import LABEL_REGION, atlas, builtin_texture, frame_box


def cell(img, k, n):
    x0, y0, x1, y1 = frame_box(k, n, img.shape[0])
    return img[y0:y1, x0:x1]


def hue_of_mean(region) -> float:
    r, g, b = region[..., :3].reshape(-1, 3).astype(np.float64).mean(axis=0) / 255
    return colorsys.rgb_to_hsv(r, g, b)[0]


def hue_distance(a, b):
    d = abs(a - b) % 1.0
    return min(d, 1.0 - d)


@pytest.mark.parametrize("n, size", [(3, 1024), (4, 1024), (2, 256), (5, 300)])
def test_shape_dtype_and_opaque(n, size):
    img = atlas(n, size)
    assert img.shape == (size, size, 4) and img.dtype == np.uint8
    assert (img[..., 3] == 255).all()


def test_cells_tile_the_image():
    boxes = [frame_box(k, 5, 300) for k in range(25)]
    cover = np.zeros((300, 300), int)
    for x0, y0, x1, y1 in boxes:
        cover[y0:y1, x0:x1] += 1
    assert (cover == 1).all()
    assert frame_box(7, 5, 300) == (120, 60, 180, 120)  # column 2, row 1 (row 0 = top)


@pytest.mark.parametrize("n", [3, 4])
def test_frames_are_distinct(n):
    img = atlas(n, 512)
    frames = [cell(img, k, n) for k in range(n * n)]
    for i in range(n * n):
        for j in range(i + 1, n * n):
            assert frames[i].shape != frames[j].shape or not np.array_equal(frames[i], frames[j])


@pytest.mark.parametrize("n", [3, 4])
def test_label_areas_differ(n):
    # The label is the only pure white (255, 255, 255) ink: backgrounds are saturated and the
    # cube's greys stop at 235.  Its shape inside LABEL_REGION must differ between any two frames.
    img = atlas(n, 1024)
    masks = []
    for k in range(n * n):
        c = cell(img, k, n)
        h, w = c.shape[:2]
        fx0, fy0, fx1, fy1 = LABEL_REGION
        region = c[int(fy0 * h):int(fy1 * h), int(fx0 * w):int(fx1 * w), :3]
        mask = (region == 255).all(axis=2)
        assert mask.sum() > 0.01 * mask.size, f"frame {k} has no visible label"
        whole = (c[..., :3] == 255).all(axis=2).sum()
        assert mask.sum() == whole, f"frame {k}: label ink outside LABEL_REGION"
        masks.append(mask)
    for i in range(len(masks)):
        for j in range(i + 1, len(masks)):
            assert masks[i].shape != masks[j].shape or not np.array_equal(masks[i], masks[j]), (i, j)


@pytest.mark.parametrize("n", [3, 4])
def test_placement_by_background_hue(n):
    # Frame k's background hue is k / n**2 (the documented assignment).  Everything drawn on
    # top is neutral, so the mean colour of the cell keeps that hue; its nearest assigned
    # hue must be frame k's, which pins column k % n, row k // n with row 0 at the top.
    img = atlas(n, 1024)
    hues = [k / n ** 2 for k in range(n * n)]
    for k in range(n * n):
        got = hue_of_mean(cell(img, k, n))
        assert hue_distance(got, hues[k]) < 0.25 / n ** 2, (k, got, hues[k])
    # A pixel near the top-right corner of frame 0 is background: hue 0, red.
    x0, y0, x1, y1 = frame_box(0, n, 1024)
    r, g, b = img[y0 + 20, x1 - 20, :3]
    assert r > g and r > b


def test_thin_black_border_on_every_frame():
    n, img = 3, atlas(3, 1024)
    for k in range(n * n):
        c = cell(img, k, n)
        for edge in (c[0], c[-1], c[:, 0], c[:, -1]):
            assert (edge[:, :3] == 0).all(), k


def test_builtin_names_and_cache():
    a = builtin_texture("atlas3x3")
    assert a is atlas(3, 1024) and a.shape == (1024, 1024, 4)
    assert not a.flags.writeable
    assert builtin_texture("atlas4x4").shape == (1024, 1024, 4)
    assert not np.array_equal(builtin_texture("atlas2x2", size=256), builtin_texture("atlas16x16", size=256))


@pytest.mark.parametrize("name", ["atlas3x4", "atlas1x1", "atlas17x17", "atlas", "noise", 3])
def test_unknown_builtin_raises_usage_error(name):
    with pytest.raises(UsageError):
        builtin_texture(name)


@pytest.mark.parametrize("args", [(0, 64), (17, 1024), (3, 20), (2.5, 64), (3, 10 ** 6)])
def test_bad_atlas_arguments(args):
    with pytest.raises(UsageError):
        atlas(*args)
