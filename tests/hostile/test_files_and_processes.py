"""Hostile files and processes (issue 15): special files as -o, failing and hanging external
tools, SIGTERM during a write, full disks, unreadable and bomb inputs, modes, argument order.

Each case runs the real CLI in a subprocess; the file-system state after it is the check.
"""
from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from .conftest import ROOT, assert_handled, run_cli

PSH = ROOT / "shaders" / "hologram.psh"
VSH = ROOT / "shaders" / "hologram.vsh"
SCENE = ROOT / "shaders" / "hologram.scene.toml"


def glsl_text(target: str = "glsl330") -> str:
    out = run_cli(["glsl", PSH, "--target", target])
    assert out.returncode == 0, out.stderr
    return out.stdout


def cli_to_stdout(args, stdout_path: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    """Like run_cli, but with stdout going to ``stdout_path`` (e.g. /dev/full)."""
    env = dict(os.environ)
    env.pop("PS2ASM_DEBUG", None)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    with open(stdout_path, "w") as out:
        return subprocess.run([sys.executable, "-m", "ps2asm", *map(str, args)], check=False,
                              stdout=out, stderr=subprocess.PIPE, text=True, timeout=timeout,
                              env=env, stdin=subprocess.DEVNULL)


def hidden_temps(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def device_node(folder: Path, name: str, major: int, minor: int) -> Path:
    """A private copy of a character device (1,3 is null, 1,7 is full), so a regression that
    renames over its -o damages this copy and never the system's /dev."""
    path = folder / name
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(major, minor))
        os.chmod(path, 0o666)  # mknod applied the umask
        with open(path, "wb"):
            pass
    except OSError as exc:
        pytest.skip(f"cannot make a device node here ({exc.strerror})")
    return path


# --- 1. special files are written, never replaced ------------------------------------------

def test_output_to_a_null_device_keeps_the_device(tmp_path):
    null = device_node(tmp_path, "null", 1, 3)
    out = run_cli(["glsl", PSH, "-o", null])
    assert_handled(out)
    assert out.returncode == 0
    after = os.lstat(null)
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == os.makedev(1, 3)
    assert stat.S_IMODE(after.st_mode) == 0o666
    assert hidden_temps(tmp_path) == []


@pytest.mark.skipif(not Path("/proc/self/fd/1").exists(), reason="no /proc/self/fd")
def test_output_to_a_stdout_link_writes_the_pipe_and_keeps_the_link(tmp_path):
    # the shape of /dev/stdout, made here so a regression cannot replace the real one
    link = tmp_path / "stdout"
    link.symlink_to("/proc/self/fd/1")
    out = run_cli(["glsl", PSH, "-o", link])
    assert out.returncode == 0, out.stderr
    assert out.stdout == glsl_text()
    assert link.is_symlink() and os.readlink(link) == "/proc/self/fd/1"
    assert hidden_temps(tmp_path) == []


def test_output_to_a_fifo_writes_into_the_fifo(tmp_path):
    fifo = tmp_path / "pipe.glsl"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()
    out = run_cli(["glsl", PSH, "-o", fifo])
    reader.join(10)
    assert out.returncode == 0, out.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert received and received[0].decode() == glsl_text()
    assert hidden_temps(tmp_path) == []


def test_output_through_a_symlink_replaces_the_target_and_keeps_the_link(tmp_path):
    real = tmp_path / "real.glsl"
    real.write_text("old\n")
    real.chmod(0o640)
    link = tmp_path / "link.glsl"
    link.symlink_to(real)
    out = run_cli(["glsl", PSH, "-o", link])
    assert out.returncode == 0, out.stderr
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text() == glsl_text()
    assert stat.S_IMODE(real.stat().st_mode) == 0o640


# --- 2. external tools: exit status, crashes, hangs -------------------------------------------

def fake_tool(folder: Path, name: str, body: str) -> None:
    path = folder / name
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(0o755)


def with_fake_path(folder: Path, **extra) -> dict:
    return {"PATH": f"{folder}{os.pathsep}{os.environ.get('PATH', '')}", **extra}


@pytest.mark.parametrize("body, words", [
    ("kill -SEGV $$", "crashed (killed by SIGSEGV)"),
    ("exit 2", "exit status 2 without reporting an error"),
])
def test_failing_validator_is_an_error_and_writes_nothing(tmp_path, body, words):
    fake_tool(tmp_path, "glslangValidator", body)
    target = tmp_path / "out.glsl"
    out = run_cli(["glsl", PSH, "--validate", "-o", target], env=with_fake_path(tmp_path))
    assert_handled(out)
    assert out.returncode == 1
    assert words in out.stderr
    assert "glslangValidator: error:" in out.stderr
    assert not target.exists()


def test_hanging_validator_is_stopped_after_the_time_limit(tmp_path):
    fake_tool(tmp_path, "glslangValidator", "sleep 60")
    target = tmp_path / "out.glsl"
    out = run_cli(["glsl", PSH, "--validate", "-o", target], timeout=30,
                  env=with_fake_path(tmp_path, PS2ASM_TOOL_TIMEOUT="1"))
    assert_handled(out)
    assert out.returncode == 1
    assert "did not finish within 1 s" in out.stderr
    assert out.seconds < 20
    assert not target.exists()


def test_silent_validator_on_the_vulkan_route_is_not_valid(tmp_path):
    # glslang names a file only when it has messages, so "exit 0, no output" is how it accepts
    # plain GLSL; but -V must write a SPIR-V module, and a missing one is a failure
    fake_tool(tmp_path, "glslangValidator", "exit 0")
    target = tmp_path / "out.glsl"
    out = run_cli(["glsl", PSH, "--target", "glsl450", "--validate", "-o", target],
                  env=with_fake_path(tmp_path))
    assert_handled(out)
    assert out.returncode == 1
    assert "wrote no SPIR-V" in out.stderr
    assert not target.exists()


@pytest.mark.skipif(not Path("/usr/bin/glslangValidator").exists()
                    and not any((Path(d) / "glslangValidator").exists()
                                for d in os.environ.get("PATH", "").split(os.pathsep)),
                    reason="glslangValidator is not installed")
def test_crashing_spirv_val_is_an_error(tmp_path):
    fake_tool(tmp_path, "spirv-val", "kill -SEGV $$")
    out = run_cli(["glsl", PSH, "--target", "glsl450", "--validate"],
                  env=with_fake_path(tmp_path))
    assert_handled(out)
    assert out.returncode == 1
    assert "spirv-val crashed (killed by SIGSEGV)" in out.stderr


# --- 3. SIGTERM cleans up like Ctrl-C ----------------------------------------------------------

def test_sigterm_during_a_write_leaves_no_temp_file_and_the_target_untouched(tmp_path):
    n = 2048
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    uv = np.stack([(x + 0.5) / n, (y + 0.5) / n, 0 * x, 1 + 0 * x], -1).astype(np.float32)
    np.save(tmp_path / "uv.npy", uv)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    target = out_dir / "r.npz"
    target.write_bytes(b"previous result")
    env = dict(os.environ)
    env.pop("PS2ASM_DEBUG", None)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen([sys.executable, "-m", "ps2asm", "run", PSH,
                             "-i", f"t0={tmp_path / 'uv.npy'}", "-i", f"t1={tmp_path / 'uv.npy'}",
                             "-c", "c0=3", "-t", "s0=builtin:atlas3x3", "-o", target],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            stdin=subprocess.DEVNULL, text=True)
    seen = None
    deadline = time.monotonic() + 60
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            temps = hidden_temps(out_dir)
            if temps:
                seen = temps
                proc.send_signal(signal.SIGTERM)
                break
            time.sleep(0.001)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert seen, "the run ended before its temporary file was seen: no SIGTERM was sent"
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr
    assert hidden_temps(out_dir) == []
    assert target.read_bytes() == b"previous result"


# --- 4. full disks: checked flushes, atomic summaries ------------------------------------------

@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.parametrize("args", [["fmt", PSH], ["glsl", PSH], ["specialize", PSH],
                                  ["check", PSH], ["report", "accuracy", PSH, "--no-gl",
                                                   "--repeat", "1"],
                                  ["render", SCENE, "-o", "{tmp}", "--no-gl", "--quiet"]])
def test_stdout_on_a_full_disk_is_an_error(args, tmp_path):
    proc = cli_to_stdout([str(a).replace("{tmp}", str(tmp_path)) for a in args], "/dev/full",
                         timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "<stdout>: error: cannot write: no space left on device" in proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr


def test_output_file_on_a_full_disk_is_an_error(tmp_path):
    full = device_node(tmp_path, "full", 1, 7)
    out = run_cli(["glsl", PSH, "-o", full])
    assert_handled(out)
    assert out.returncode == 1
    assert f"{full}: error: cannot write: no space left on device" in out.stderr
    assert stat.S_ISCHR(os.lstat(full).st_mode)


def test_render_summary_on_a_full_disk_is_an_error(tmp_path):
    full = device_node(tmp_path, "full", 1, 7)
    out_dir = tmp_path / "render"
    out_dir.mkdir()
    (out_dir / "summary.json").symlink_to(full)
    out = run_cli(["render", SCENE, "-o", out_dir, "--no-gl", "--quiet"], timeout=120)
    assert_handled(out)
    assert out.returncode == 1
    assert "summary.json: error: cannot write: no space left on device" in out.stderr
    assert hidden_temps(out_dir) == []


# --- 5. OS and decoding errors are located diagnostics, not exit 3 -----------------------------

def test_output_path_that_is_a_directory(tmp_path):
    (tmp_path / "r.npz").mkdir()
    (tmp_path / "fig.png").mkdir()
    # the report cases fail before the (slow) report runs: the time limit would catch them
    for args in (["glsl", PSH, "-o", tmp_path], ["run", PSH, "-o", tmp_path / "r.npz"],
                 ["report", "accuracy", PSH, "--no-gl", "--json", tmp_path],
                 ["report", "accuracy", PSH, "--no-gl", "--plot", tmp_path / "fig.png"],
                 ["report", "stability", "--heatmap", tmp_path / "fig.png"]):
        out = run_cli(args, timeout=20)
        assert_handled(out)
        assert out.returncode == 1
        assert "error: cannot write: is a directory" in out.stderr


@pytest.mark.skipif(not Path("/sys/kernel").is_dir(), reason="no sysfs")
def test_output_path_without_permission():
    # sysfs refuses new files even to root, so this holds for every user
    out = run_cli(["glsl", PSH, "-o", "/sys/kernel/ps2asm-test.glsl"])
    assert_handled(out)
    assert out.returncode == 1
    assert "/sys/kernel/ps2asm-test.glsl: error: cannot write: permission denied" in out.stderr


def write_npy_header(path: Path, shape) -> None:
    header = f"{{'descr': '<f4', 'fortran_order': False, 'shape': {tuple(shape)}, }}"
    header += " " * (117 - len(header)) + "\n"
    path.write_bytes(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little")
                     + header.encode() + b"\0" * 64)


def test_bad_input_arrays(tmp_path):
    (tmp_path / "corrupt.npz").write_bytes(b"PK\x03\x04" + b"garbage" * 20)
    write_npy_header(tmp_path / "huge.npy", (400000, 1000000))  # 1.6 TB of float32
    np.savez(tmp_path / "empty.npz")
    np.save(tmp_path / "objects.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    cases = {
        "corrupt.npz": ("-i", "corrupt.npz", "not a valid .npz (zip) archive"),
        "huge.npy": ("-i", "t0=huge.npy", "the header claims 1600000000000 bytes"),
        "empty.npz": ("-i", "empty.npz", "the archive holds no arrays"),
        "objects.npy": ("-i", "t0=objects.npy", "pickles are refused"),
    }
    for name, (flag, value, words) in cases.items():
        out = run_cli(["run", PSH, flag, value, "-o", "r.npz"], cwd=tmp_path)
        assert_handled(out)
        assert out.returncode == 1, name
        assert f"{name}: error: cannot read" in out.stderr and words in out.stderr, out.stderr
        assert not (tmp_path / "r.npz").exists()


def test_decompression_bomb_and_non_image_textures(tmp_path):
    from PIL import Image
    Image.new("L", (9000, 8000)).save(tmp_path / "bomb.png")  # 72 Mpx, 70 kB on disk
    (tmp_path / "text.png").write_text("not a PNG\n")
    for name, words in (("bomb.png", "more than the limit of 67108864 (8192 x 8192)"),
                        ("text.png", "not an image file")):
        out = run_cli(["run", PSH, "-t", f"s0={name}", "-o", "r.png"], cwd=tmp_path)
        assert_handled(out)
        assert out.returncode == 1
        assert f"{name}: error: cannot read image:" in out.stderr and words in out.stderr
        assert not (tmp_path / "r.png").exists()


def scene_with_texture(tmp_path: Path, image: str) -> Path:
    text = SCENE.read_text().replace('image = "builtin:atlas3x3"', f'image = "{image}"')
    text = text.replace('shader = "hologram.vsh"', f'shader = "{VSH}"')
    text = text.replace('shader = "hologram.psh"', f'shader = "{PSH}"')
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_corrupt_scene_texture(tmp_path):
    (tmp_path / "tex.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    out = run_cli(["render", scene_with_texture(tmp_path, str(tmp_path / "tex.png")),
                   "-o", tmp_path / "r", "--no-gl", "--quiet"], timeout=120)
    assert_handled(out)
    assert out.returncode == 1
    assert "tex.png: error: cannot read image:" in out.stderr


# --- 6. 16-bit images at their depth -----------------------------------------------------------

def test_sixteen_bit_grey_texture_is_scaled_not_clipped(tmp_path):
    from PIL import Image
    grey = np.full((4, 4), 32768, np.uint16)
    Image.fromarray(grey).save(tmp_path / "g16.png")
    # the texture's texel reaches oC0 through a plain `texld r0, t0, s0; mov oC0, r0`
    (tmp_path / "tex.psh").write_text("ps_2_0\ndcl t0.xy\ndcl_2d s0\n"
                                      "texld r0, t0, s0\nmov oC0, r0\n")
    np.save(tmp_path / "uv.npy", np.full((2, 2, 2), 0.5, np.float32))
    out = run_cli(["run", "tex.psh", "-i", "t0=uv.npy", "-t", "s0=g16.png", "-o", "r.npy"],
                  cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    colour = np.load(tmp_path / "r.npy")
    np.testing.assert_allclose(colour[..., :3], 32768 / 65535, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(colour[..., 3], 1.0)


# --- 8. modes -----------------------------------------------------------------------------------

def test_new_outputs_get_the_umask_mode_and_replaced_ones_keep_theirs(tmp_path):
    old = os.umask(0o027)
    try:
        fresh = tmp_path / "fresh.glsl"
        kept = tmp_path / "kept.glsl"
        kept.write_text("old\n")
        kept.chmod(0o644)
        assert run_cli(["glsl", PSH, "-o", fresh]).returncode == 0
        assert run_cli(["glsl", PSH, "-o", kept]).returncode == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o640
    assert stat.S_IMODE(kept.stat().st_mode) == 0o644
    assert kept.read_text() == glsl_text()


# --- 9. every argument checked before anything is run or written ------------------------------

def test_bad_compare_engine_fails_before_the_output_is_written(tmp_path):
    out = run_cli(["run", PSH, "--compare", "bogus", "-o", "r.npz"], cwd=tmp_path)
    assert_handled(out)
    assert out.returncode == 1
    assert "--compare" in out.stderr and "bogus" in out.stderr
    assert not (tmp_path / "r.npz").exists()


def test_bad_output_suffix_fails_before_the_run(tmp_path):
    out = run_cli(["run", PSH, "-o", "r.txt"], cwd=tmp_path)
    assert out.returncode == 1 and "unsupported output type '.txt'" in out.stderr


def test_render_output_that_names_a_file_is_a_usage_error(tmp_path):
    for target in (tmp_path / "r.png", tmp_path / "existing"):
        if target.name == "existing":
            target.write_text("keep me\n")
        out = run_cli(["render", SCENE, "-o", target, "--no-gl", "--quiet"])
        assert_handled(out)
        assert out.returncode == 1
        assert "-o names the output folder" in out.stderr
    assert not (tmp_path / "r.png").exists()
    assert (tmp_path / "existing").read_text() == "keep me\n"


def test_render_removes_stale_files_and_lists_every_file_written(tmp_path):
    out_dir = tmp_path / "r"
    out_dir.mkdir()
    for stale in ("gl_sheet.png", "diff_sheet.png"):
        (out_dir / stale).write_bytes(b"from an earlier run")
    out = run_cli(["render", SCENE, "-o", out_dir, "--no-gl", "--quiet"], timeout=120)
    assert out.returncode == 0, out.stderr
    assert not (out_dir / "gl_sheet.png").exists() and not (out_dir / "diff_sheet.png").exists()
    assert "removed stale files of an earlier render" in out.stdout
    wrote = next(line for line in out.stdout.splitlines() if line.startswith("wrote "))
    listed = {Path(p).name for p in wrote[len("wrote "):].split(", ")}
    on_disk = {p.name for p in out_dir.iterdir()}
    assert listed == on_disk == {"interp_sheet.png", "sweep.gif", "summary.txt", "summary.json"}


# --- input decoding ------------------------------------------------------------------------------

def test_scene_file_that_is_not_utf8_or_not_a_file(tmp_path):
    (tmp_path / "latin1.toml").write_bytes(b"# caf\xe9\n[scene]\n")
    for target, words in ((tmp_path / "latin1.toml", "not UTF-8 text (byte 5)"),
                          (tmp_path, "is a directory")):
        out = run_cli(["render", target, "-o", tmp_path / "r", "--no-gl", "--quiet"])
        assert_handled(out)
        assert out.returncode == 1
        assert f"{target}: error: cannot read: {words} [io]" in out.stderr
