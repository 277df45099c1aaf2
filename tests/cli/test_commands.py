"""The command line as a user meets it: exit codes, files written (or not), no tracebacks."""
import subprocess
import sys

import numpy as np
import pytest

import ps2asm
from ps2asm.assets import atlas
from ps2asm.cli import main

BROKEN = "ps_2_0\ndcl t0.xy\nadd r0, t0.xy, c0\nmov oC0, r1\n"


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "ps2asm", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_check_valid_and_broken(root, tmp_path):
    ok = run_cli("check", root / "shaders" / "hologram.psh", root / "shaders" / "hologram.vsh")
    assert ok.returncode == 0 and "40/64 arithmetic + 3/32 texture slots" in ok.stdout
    bad = tmp_path / "broken.psh"
    bad.write_text(BROKEN)
    res = run_cli("check", bad)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert f"{bad}:3:9: error:" in res.stderr and "[ps-swizzle]" in res.stderr
    assert f"{bad}:4:10: error:" in res.stderr and "^~" in res.stderr


def test_fmt_prints_canonical_text_that_parses_back(root):
    res = run_cli("fmt", root / "shaders" / "hologram.psh")
    assert res.returncode == 0
    again = ps2asm.parse(res.stdout)
    assert again.program == ps2asm.load(root / "shaders" / "hologram.psh").program


@pytest.mark.parametrize("command", ["check", "fmt", "run", "glsl", "specialize", "render",
                                     "report"])
def test_every_command_has_help(command):
    res = run_cli(command, "--help")
    assert res.returncode == 0 and "usage: ps2asm" in res.stdout


def test_run_default_writes_the_hologram_sweep(root, tmp_path):
    from PIL import Image
    out = tmp_path / "holo.png"
    assert main(["run", str(root / "shaders" / "hologram.psh"), "--demo", "-o", str(out)]) == 0
    img = np.asarray(Image.open(out)).astype(int)
    panel = img.shape[0] // 3
    frames = atlas(3, 768).astype(int)
    cell = 768 // 3
    for k in range(9):
        r, c = divmod(k, 3)
        # a point a quarter into the panel (away from the label) shows frame k's background
        y, x = r * panel + panel // 8, c * panel + panel * 7 // 8
        ay, ax = r * cell + cell // 8, c * cell + cell * 7 // 8
        assert np.abs(img[y, x, :3] - frames[ay, ax, :3]).max() <= 2, k


def test_run_with_inputs_matches_the_library(root, tmp_path):
    uv = np.random.default_rng(0).random((6, 5, 2), dtype=np.float32)
    dp = np.random.default_rng(1).random((6, 5, 1), dtype=np.float32)
    np.save(tmp_path / "uv.npy", uv)
    np.savez(tmp_path / "dp.npz", t1=dp)
    png = tmp_path / "atlas.png"
    from PIL import Image
    Image.fromarray(atlas(3, 96)).save(png)
    out = tmp_path / "out.npz"
    assert main(["run", str(root / "shaders" / "hologram.psh"), "-i", f"t0={tmp_path / 'uv.npy'}",
                 "-i", str(tmp_path / "dp.npz"), "-c", "c0=3,0,0,0", "-c", "c1=1",
                 "-t", f"s0={png}:linear:clamp", "--precision", "fp24", "-o", str(out)]) == 0
    got = np.load(out)
    ref = ps2asm.load(root / "shaders" / "hologram.psh").run(
        inputs={"t0": uv, "t1": dp}, constants={"c0": (3, 0, 0, 0), "c1": (1, 0, 0, 0)},
        textures={"s0": ps2asm.Texture(atlas(3, 96), filter="linear", address="clamp")},
        precision="fp24")
    np.testing.assert_array_equal(got["oC0"], ref["oC0"])
    np.testing.assert_array_equal(got["killed"], ref.killed)


def test_run_trace_prints_the_lane(root, tmp_path, capsys):
    assert main(["run", str(root / "shaders" / "hologram.psh"), "--trace", "10,20",
                 "-o", str(tmp_path / "t.npz")]) == 0
    out = capsys.readouterr().out
    assert "rcp r3.x, c0.x" in out and "0x" in out and "line 28" in out


@pytest.mark.parametrize("args,message", [
    (["-i", "t0={bad}", "-i", "t1={uv}"], "-i t0"),
    (["-i", "t9={uv}"], "t9"),
    (["-c", "c0=abc"], "-c c0"),
    (["-t", "s0=/nonexistent.png"], "no such file"),
    (["--profile", "nope"], "profile"),
])
def test_run_bad_arguments_exit_1_and_write_nothing(root, tmp_path, args, message):
    np.save(tmp_path / "bad.npy", np.zeros((4, 4, 7), np.float32))
    np.save(tmp_path / "uv.npy", np.zeros((4, 4, 2), np.float32))
    out = tmp_path / "out.npz"
    args = [a.format(bad=tmp_path / "bad.npy", uv=tmp_path / "uv.npy") for a in args]
    res = run_cli("run", root / "shaders" / "hologram.psh", *args, "-o", out)
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr and message in res.stderr
    assert not out.exists() and list(tmp_path.glob(".out*")) == []


def test_run_shader_without_inputs_uses_the_default_grid(tmp_path):
    from PIL import Image
    src = tmp_path / "flat.psh"
    src.write_text("ps_2_0\nmov oC0, c0\n")
    out = tmp_path / "flat.png"
    assert main(["run", str(src), "-c", "c0=1,0.5,0,1", "-o", str(out)]) == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (256, 256, 4) and (img == [255, 128, 0, 255]).all()


def test_written_files_have_ordinary_permissions(root, tmp_path):
    import os
    out = tmp_path / "holo.npz"
    assert main(["run", str(root / "shaders" / "hologram.psh"), "-o", str(out)]) == 0
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask
