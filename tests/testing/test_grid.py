"""The grid helper and the pytest plugin's fixtures (loaded through the pytest11 entry point)."""
import numpy as np
import pytest

import ps2asm
from ps2asm.testing import run_on_grid, uv_grid

UV_COPY = "ps_2_0\ndcl t0.xy\nmov r0.xy, t0\nmov r0.zw, t0.y\nmov oC0, r0\n"


def test_uv_grid_is_pixel_centres():
    uv = uv_grid(4, 2)
    assert uv.shape == (2, 4, 2)
    np.testing.assert_array_equal(uv[0, :, 0], [0.125, 0.375, 0.625, 0.875])
    np.testing.assert_array_equal(uv[:, 0, 1], [0.25, 0.75])


def test_run_on_grid_keeps_the_image_shape():
    res = run_on_grid(ps2asm.parse(UV_COPY), 8, 3, inputs={"t0": "uv"})
    assert res["oC0"].shape == (3, 8, 4)
    np.testing.assert_array_equal(res["oC0"][..., :2], uv_grid(8, 3))


def test_callable_and_constant_inputs():
    sh = ps2asm.parse("ps_2_0\ndcl t0.xy\ndcl t1.x\nmov r1, t1.x\nadd r0, t0.x, r1\nmov oC0, r0\n")
    res = run_on_grid(sh, 5, 5, inputs={"t0": "uv", "t1": lambda uv: uv[..., 1:] * 2})
    uv = uv_grid(5, 5)
    np.testing.assert_array_equal(res["oC0"][..., 0], uv[..., 0] + uv[..., 1] * 2)
    res = run_on_grid(sh, 2, 2, inputs={"t0": "uv", "t1": 0.25})
    np.testing.assert_array_equal(res["oC0"][..., 3], uv_grid(2, 2)[..., 0] + np.float32(0.25))


def test_bad_grid_arguments_name_the_argument():
    sh = ps2asm.parse(UV_COPY)
    with pytest.raises(ps2asm.UsageError, match="size"):
        run_on_grid(sh, 0, 4, inputs={"t0": "uv"})
    with pytest.raises(ps2asm.UsageError, match="inputs"):
        run_on_grid(sh, 2, 2, inputs={"t0": "xy"})


def test_plugin_fixtures(shader_grid, load_shader, root):
    res = shader_grid(load_shader(UV_COPY), 2, 2, inputs={"t0": "uv"})
    assert res["oC0"].shape == (2, 2, 4)
    assert load_shader(root / "shaders" / "hologram.psh").profile == "ps_2_0"
