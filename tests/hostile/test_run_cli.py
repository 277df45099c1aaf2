"""Hostile input to ``ps2asm run``: odd -t/-i specs, arrays of the wrong kind, --demo misuse.

Every case must end with exit 0 or 1, no traceback, and write no file when it fails.
"""
from __future__ import annotations

import numpy as np
import pytest

from .conftest import assert_handled, run_cli

KINDS_PS = ("ps_2_0\ndcl t0.xyz\ndcl v0\ndcl_2d s0\ndcl_cube s1\ndcl_volume s2\n"
            "texld r0, t0, s0\ntexld r1, t0, s1\ntexld r2, t0, s2\nadd r0, r0, r1\n"
            "add r0, r0, r2\nmul r0, r0, v0\nmov oC0, r0\n")


@pytest.fixture
def files(tmp_path):
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    np.save(tmp_path / "i64.npy", np.ones((8, 8, 4), np.int64))
    np.save(tmp_path / "u16.npy", np.ones((8, 8, 4), np.uint16))
    np.save(tmp_path / "cplx.npy", np.ones((8, 8, 4), np.complex64))
    np.save(tmp_path / "bool.npy", np.ones((8, 8, 4), bool))
    np.save(tmp_path / "five.npy", np.ones((2, 2, 2, 2, 4), np.float32))
    np.save(tmp_path / "emptyvol.npy", np.ones((0, 8, 8, 4), np.float32))
    np.save(tmp_path / "emptycube.npy", np.ones((6, 0, 0, 4), np.float32))
    np.save(tmp_path / "scalar.npy", np.float32(0.5))
    np.save(tmp_path / "wide.npy", np.ones((8, 8, 9), np.float32))
    np.save(tmp_path / "nan.npy", np.full((6, 4, 4, 4), np.nan, np.float32))
    np.savez(tmp_path / "odd.npz", **{"killed": np.ones(3), "t0": np.ones((3, 3))})
    np.savez(tmp_path / "none.npz")
    (tmp_path / "trunc.npy").write_bytes(b"\x93NUMPY\x01\x00")
    (tmp_path / "dir").mkdir()
    src = tmp_path / "kinds.psh"
    src.write_text(KINDS_PS)
    return tmp_path


CASES = [
    ["-t", "s0="], ["-t", "=x"], ["-t", "s0"], ["-t", "s0=builtin:"],
    ["-t", "s1=builtin:cube:linear:clamp:extra"], ["-t", "s99999999999999999999=builtin:cube"],
    ["-t", "s0=/dev/null"], ["-t", "s0={d}/dir"], ["-t", "s0={d}/obj.npy"],
    ["-t", "s0={d}/i64.npy"], ["-t", "s0={d}/u16.npy"], ["-t", "s0={d}/five.npy"],
    ["-t", "s2={d}/emptyvol.npy"], ["-t", "s1={d}/emptycube.npy"], ["-t", "s1={d}/trunc.npy"],
    ["-t", "s1={d}/nan.npy"], ["-t", "s2={d}/nan.npy:linear:border"], ["-t", "s1={d}/odd.npz"],
    ["-t", "s0=builtin:atlas3x3:point:nowhere"], ["-t", "s1=builtin:cube::"],
    ["-i", "t0={d}/cplx.npy"], ["-i", "t0={d}/bool.npy", "-i", "v0={d}/bool.npy"],
    ["-i", "t0={d}/scalar.npy", "-i", "v0={d}/scalar.npy"], ["-i", "t0={d}/wide.npy"],
    ["-i", "{d}/odd.npz"], ["-i", "{d}/none.npz"], ["-i", "t0={d}/obj.npy"],
    ["-i", "=x"], ["-i", "t0="], ["-i", "T0={d}/scalar.npy"],
    ["--demo"], ["--demo", "-i", "t0={d}/scalar.npy"],
    ["--trace", "a,b"], ["--trace", "-1"], ["--trace", "1,2,3"], ["--trace", "300,0"],
    [],
]


@pytest.mark.parametrize("argv", CASES, ids=lambda a: " ".join(a) or "defaults")
def test_run_survives_hostile_arguments(files, argv):
    argv = [a.format(d=files) for a in argv]
    out = files / "out.npz"
    outcome = run_cli(["run", files / "kinds.psh", *argv, "-o", out], timeout=60)
    assert_handled(outcome)
    if outcome.returncode == 1:
        assert not out.exists() and "error:" in outcome.stderr
        for python in ("textures={", "inputs={", "textures[", "inputs["):
            assert python not in outcome.stderr, outcome.stderr


def test_run_without_output_writes_nothing_even_when_cwd_is_read_only(files, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        outcome = run_cli(["run", files / "kinds.psh"], cwd=ro, timeout=60)
    finally:
        ro.chmod(0o755)
    assert_handled(outcome, expect=(0,))
    assert list(ro.iterdir()) == [] and "nothing written" in outcome.stdout


def test_demo_on_a_vertex_shader(tmp_path):
    src = tmp_path / "v.vsh"
    src.write_text("vs_2_0\ndcl_position v0\nmov oPos, v0\n")
    outcome = run_cli(["run", src, "--demo"], timeout=60)
    assert_handled(outcome, expect=(1,))
    assert "--demo" in outcome.stderr
