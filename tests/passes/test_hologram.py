"""The seed's hologram: with blend 0 only frame k is looked up; with blend 1 all three."""
from __future__ import annotations

import numpy as np
import pytest

import ps2asm
from ps2asm.passes import specialize

from .helpers import assert_same, body


@pytest.fixture(scope="module")
def hologram(root):
    return ps2asm.load(root / "shaders" / "hologram.psh")


@pytest.mark.parametrize("blend, lookups", [(0.0, 1), (1.0, 3)])
def test_hologram_lookups_left_for_a_blend(hologram, blend, lookups):
    consts = {"c0": (3, 0, 0, 0), "c1": (blend, 0, 0, 0)}
    res = specialize(hologram, constants=consts, consume="oC0.rgb", textures={"s0": "rgba8"})
    assert sum(ln.startswith("texld") for ln in body(res)) == lookups
    assert res.after.texture_slots == lookups
    rng = np.random.default_rng(7)
    uv = rng.random((64, 4), dtype=np.float32)
    dp = rng.random((64, 4), dtype=np.float32)
    dp[:4, 0] = [0.0, 1.0, 1 / 9, 0.5]  # frame edges
    atlas = rng.integers(0, 256, (12, 12, 4), dtype=np.uint8)
    assert_same(hologram.text(), res, {"oC0": [0, 1, 2]}, constants=consts,
                inputs={"t0": uv, "t1": dp}, textures={"s0": atlas})


def test_hologram_without_texture_knowledge_keeps_all_lookups(hologram):
    consts = {"c0": (3, 0, 0, 0), "c1": (0, 0, 0, 0)}
    res = specialize(hologram, constants=consts, consume="oC0.rgb")
    assert res.after.texture_slots == 3  # an rgba32f texel may be inf: 0 * inf is NaN
