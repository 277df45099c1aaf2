"""Hostile inputs for the engines and the scene renderer: loop counts that would hang, inf/NaN
positions, out-of-range scene values, deep documents, huge indices, paths outside the scene."""
from __future__ import annotations

import pytest

from .conftest import assert_handled, run_cli

LIMIT = 60  # seconds; each case finishes in a few


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


# -- 1. loop counts --------------------------------------------------------------------------
HUGE_REP = "vs_2_0\ndefi i0, 2147483647, 0, 0, 0\ndcl_position v0\n{body}mov oPos, v0\n"
BODIES = {"empty": "rep i0\nendrep\n",
          "false-if": "defb b0, false\nrep i0\nif b0\nmov r0, v0\nendif\nendrep\n"}


@pytest.mark.parametrize("body", sorted(BODIES))
@pytest.mark.parametrize("command", [["run"], ["report", "accuracy", "--no-gl", "--repeat", "1"]])
def test_huge_defi_count_is_a_located_error(tmp_path, body, command):
    shader = _write(tmp_path / "loop.vsh", HUGE_REP.format(body=BODIES[body]))
    out = run_cli([*command, shader, *(["-o", tmp_path / "o.npz"] if command == ["run"] else [])],
                  timeout=LIMIT)
    assert_handled(out)
    assert out.returncode == 1
    assert "loop.vsh:2:1: error:" in out.stderr and "[definition-range]" in out.stderr
    assert not (tmp_path / "o.npz").exists()


def test_defi_step_out_of_range(tmp_path):
    shader = _write(tmp_path / "step.vsh", "vs_2_0\ndefi i0, 1, 0, 200, 0\ndcl_position v0\n"
                    "loop aL, i0\nendloop\nmov oPos, v0\n")
    out = run_cli(["run", shader, "-o", tmp_path / "o.npz"], timeout=LIMIT)
    assert out.returncode == 1 and "step (z)" in out.stderr and "step.vsh:2:1" in out.stderr


def test_calls_in_a_rep_past_the_executed_cap(tmp_path):
    routine = "add r0, r0, c1\n" * 23
    text = ("vs_2_0\ndef c1, 1, 0, 0, 0\ndcl_position v0\nmov r0, c0\n"
            "rep i0\n" + "call l1\n" * 12 + "endrep\nmov oPos, r0\nret\nlabel l1\n" + routine
            + "ret\n")
    shader = _write(tmp_path / "calls.vsh", text)
    out = run_cli(["run", shader, "-c", "i0=255", "-o", tmp_path / "o.npz"], timeout=LIMIT)
    assert_handled(out)
    assert out.returncode == 1
    assert "calls.vsh:5:1: error:" in out.stderr and "65535" in out.stderr
    assert not (tmp_path / "o.npz").exists()
