"""``--demo`` on purpose, missing inputs, and messages that name flags, not API arguments."""
from __future__ import annotations

import numpy as np
import pytest

from ps2asm import UsageError
from ps2asm.assets import atlas, frame_box
from ps2asm.cli import main
from ps2asm.cli.run import cli_error

MULTI = ("ps_2_0\ndcl t0.xy\ndcl t1.xy\ndcl_2d s0\ndcl_2d s1\ntexld r0, t0, s0\n"
         "texld r1, t1, s1\nadd r0, r0, r1\nmov oC0, r0\n")


def test_demo_runs_the_hologram_sweep(root, tmp_path):
    out = tmp_path / "demo.npz"
    assert main(["run", str(root / "shaders" / "hologram.psh"), "--demo", "-o", str(out)]) == 0
    img = np.load(out)["oC0"]
    assert img.shape == (576, 576, 4)
    frames = atlas(3, 768).astype(np.float64) / 255
    for k in range(9):
        r, c = divmod(k, 3)
        x0, y0, x1, y1 = frame_box(k, 3, 768)
        # the panel's point 7/8 across, 1/8 down shows frame k's background
        got = img[r * 192 + 24, c * 192 + 168, :3]
        want = frames[y0 + (y1 - y0) // 8, x0 + (x1 - x0) * 7 // 8, :3]
        assert np.abs(got - want).max() <= 2 / 255, k


def test_without_demo_the_hologram_gets_the_plain_defaults(root, tmp_path):
    # no heuristic: t0 and t1 are both the uv grid and c0 = 0, not the sweep
    out = tmp_path / "plain.npz"
    assert main(["run", str(root / "shaders" / "hologram.psh"), "-o", str(out)]) == 0
    assert np.load(out)["oC0"].shape == (256, 256, 4)


def test_a_multi_sampler_shader_runs_on_its_defaults(tmp_path, capsys):
    src = tmp_path / "multi.psh"
    src.write_text(MULTI)
    assert main(["run", str(src)]) == 0
    assert "oC0  shape (256, 256, 4)" in capsys.readouterr().out


@pytest.mark.parametrize("argv,needle", [
    (["--demo", "-i", "t0={uv}"], "--demo: the demo builds every input itself"),
    (["-i", "t0={uv}"], "-i t1: the shader reads t1: give -i t1=FILE.npy"),
    (["-i", "t5={uv}"], "-i t5: the shader declares no input t5 (its inputs: t0, t1)"),
    (["-i", "t0={uv}", "-i", "t1={uv}", "--trace", "99,0"], "--trace: pixel (99, 0)"),
    (["-i", "t0={uv}", "-i", "t1={bad}"], "-i t1: the last axis"),
])
def test_messages_name_the_flag(tmp_path, capsys, argv, needle):
    np.save(tmp_path / "uv.npy", np.zeros((4, 4, 2), np.float32))
    np.save(tmp_path / "bad.npy", np.zeros((4, 4, 9), np.float32))
    src = tmp_path / "multi.psh"
    src.write_text(MULTI)
    argv = [a.format(uv=tmp_path / "uv.npy", bad=tmp_path / "bad.npy") for a in argv]
    assert main(["run", str(src), *argv]) == 1
    err = capsys.readouterr().err
    assert needle in err, err
    for python in ("inputs[", "textures[", "textures=", "inputs="):
        assert python not in err, err


def test_demo_on_a_vertex_shader_is_an_error(root, capsys):
    assert main(["run", str(root / "shaders" / "hologram.vsh"), "--demo"]) == 1
    assert "is not a pixel shader" in capsys.readouterr().err


def test_demo_needs_the_hologram_inputs(tmp_path, capsys):
    src = tmp_path / "cube.psh"
    src.write_text("ps_2_0\ndcl t0.xyz\ndcl_cube s0\ntexld r0, t0, s0\nmov oC0, r0\n")
    assert main(["run", str(src), "--demo"]) == 1
    err = capsys.readouterr().err
    assert "--demo: the hologram sweep needs" in err
    assert "declares no t1, has no dcl_2d s0" in err


@pytest.mark.parametrize("api,flag", [
    ("textures['s1']", "-t s1"), ("inputs['t0']", "-i t0"), ("constants['c3']", "-c c3"),
    ("textures", "-t"), ("trace", "--trace"), ("target_format", "--target-format"),
    ("profile", "--profile"),
])
def test_api_errors_are_readdressed_to_flags(api, flag):
    exc = cli_error(UsageError(api, "something is wrong"))
    assert exc.argument == flag and str(exc) == f"{flag}: something is wrong"


def test_other_errors_keep_their_argument():
    exc = UsageError("-o", "bad")
    assert cli_error(exc) is exc
