"""``ps2asm run`` with nothing but a shader: every declared input and sampler gets a default.

Expected values come from the formulas the help text documents (pixel centres
u = (x + 0.5) / 256, v = (y + 0.5) / 256, in float64), not from the code that builds them.
"""
from __future__ import annotations

import numpy as np
import pytest

from ps2asm.assets import colour_volume, cube_face_colour
from ps2asm.cli import main

N = 256


def centres():
    y, x = np.mgrid[0:N, 0:N].astype(np.float64)
    return x, y, (x + 0.5) / N, (y + 0.5) / N


def run_default(tmp_path, text, *extra, name="s.psh"):
    src = tmp_path / name
    src.write_text(text)
    out = tmp_path / "out.npz"
    assert main(["run", str(src), *extra, "-o", str(out)]) == 0
    return np.load(out)


def test_texture_coordinates_are_the_pixel_centre_grid(tmp_path):
    got = run_default(tmp_path, "ps_2_0\ndcl t0\ndcl t3\nmov r0, t0\nmov r1, t3\n"
                                "add r0, r0, r1\nmov oC0, r0\n", "--precision", "ref")
    _, _, u, v = centres()
    oc0 = got["oC0"]
    assert oc0.shape == (N, N, 4)
    # t0 + t3, both (u, v, 0, 1)
    np.testing.assert_array_equal(oc0[..., 0], 2 * u)
    np.testing.assert_array_equal(oc0[..., 1], 2 * v)
    assert (oc0[..., 2] == 0).all() and (oc0[..., 3] == 2).all()
    assert oc0[0, 0, 0] == 1 / 256 and oc0[0, 255, 0] == 511 / 256  # row 0 is v = 0.5/256


def test_colour_inputs_are_ramps(tmp_path):
    got = run_default(tmp_path, "ps_2_0\ndcl v0\ndcl v1\nmov oC0, v0\nmov oC1, v1\n",
                      "--precision", "ref")
    _, _, u, v = centres()
    np.testing.assert_allclose(got["oC0"], np.stack([u, v, 1 - u, np.ones_like(u)], -1),
                               rtol=0, atol=1e-7)
    np.testing.assert_allclose(got["oC1"], np.stack([1 - v, u, v, np.ones_like(u)], -1),
                               rtol=0, atol=1e-7)


def test_vertex_inputs_by_usage(tmp_path):
    vs = ("vs_2_0\ndcl_position v0\ndcl_normal v1\ndcl_texcoord0 v2\ndcl_color v3\n"
          "mov oPos, v0\nmov oT0, v1\nmov oT1, v2\nmov oD0, v3\n")
    got = run_default(tmp_path, vs, "--precision", "ref", name="s.vsh")
    x, y, u, v = centres()
    one, zero = np.ones_like(u), np.zeros_like(u)
    np.testing.assert_allclose(got["oPos"], np.stack([2 * u - 1, 1 - 2 * v, 0.5 * one, one], -1),
                               atol=1e-12)
    assert (got["oT0"] == [0, 0, -1, 0]).all()
    np.testing.assert_allclose(got["oT1"], np.stack([u, v, zero, one], -1), atol=1e-12)
    np.testing.assert_allclose(got["oD0"], np.stack([u, v, 1 - u, one], -1), atol=1e-12)


def test_a_cube_sampler_gets_the_builtin_cube(tmp_path):
    # t0 = (u, v, 0, 1): the major axis is x where u > v (face +X: s = (-z/|x| + 1)/2 = 0.5,
    # column S/2, the coloured half) and y where v > u (face +Y: t = (z/|y| + 1)/2 = 0.5)
    got = run_default(tmp_path, "ps_2_0\ndcl t0.xyz\ndcl_cube s0\ntexld r0, t0, s0\n"
                                "mov oC0, r0\n")["oC0"]
    _, _, u, v = centres()
    plus_x = np.array(cube_face_colour(0) + (255,)) / 255
    plus_y = np.array(cube_face_colour(2) + (255,)) / 255
    assert not np.allclose(plus_x, plus_y)
    np.testing.assert_allclose(got[u > v], np.broadcast_to(plus_x, got[u > v].shape), atol=1e-6)
    np.testing.assert_allclose(got[v > u], np.broadcast_to(plus_y, got[v > u].shape), atol=1e-6)


def test_a_volume_sampler_gets_the_colour_volume(tmp_path):
    text = "ps_2_0\ndcl t0.xyz\ndcl_volume s0\ntexld r0, t0, s0\nmov oC0, r0\n"
    got = run_default(tmp_path, text)["oC0"]
    vol = colour_volume().astype(np.float64) / 255
    _, _, u, v = centres()
    size = vol.shape[0]
    # point sampling, wrap: w = 0 reads slice 0; texel (floor(v*32), floor(u*32))
    cols = np.floor(u * size).astype(int)
    rows = np.floor(v * size).astype(int)
    np.testing.assert_allclose(got, vol[0][rows, cols], atol=1e-6)


def test_every_sampler_kind_at_once_runs(tmp_path):
    text = ("ps_2_0\ndcl t0.xyz\ndcl_2d s0\ndcl_cube s1\ndcl_volume s2\ntexld r0, t0, s0\n"
            "texld r1, t0, s1\ntexld r2, t0, s2\nadd r0, r0, r1\nadd r0, r0, r2\nmov oC0, r0\n")
    got = run_default(tmp_path, text)["oC0"]
    assert np.isfinite(got).all() and (got[..., 3] == 3).all()


def test_a_shader_with_no_inputs_still_runs_the_grid(tmp_path):
    got = run_default(tmp_path, "ps_2_0\ndef c0, 0.25, 0.5, 1, 1\nmov oC0, c0\n")
    assert got["oC0"].shape == (N, N, 4) and (got["oC0"] == [0.25, 0.5, 1, 1]).all()


def test_help_documents_the_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    for needle in ("(x+0.5)/256", "(u, v, 0, 1)", "(u, v, 1-u, 1)", "builtin:cube",
                   "builtin:volume", "--demo", "nothing is written", "(6, S, S, C)",
                   "(D, H, W, C)"):
        assert needle in text, needle
