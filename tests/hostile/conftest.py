"""The hostile-input suite: each reproducer runs the real CLI in a subprocess under a time limit.

A hostile case passes when the command ends in time with exit 0 or 1, prints no traceback and
no "internal error", and leaves nothing damaged (the tests check their own files).
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class CliOutcome:
    returncode: int
    stdout: str
    stderr: str
    seconds: float


def run_cli(args, *, timeout: float = 30.0, cwd=None, env=None, stdin=None) -> CliOutcome:
    """``python -m ps2asm ARGS`` with a hard time limit; a hang fails the test."""
    full_env = dict(os.environ)
    full_env.pop("PS2ASM_DEBUG", None)
    full_env["PYTHONPATH"] = str(ROOT) + os.pathsep + full_env.get("PYTHONPATH", "")
    if env:
        full_env.update(env)
    start = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-m", "ps2asm", *map(str, args)],
                              capture_output=True, text=True, timeout=timeout, cwd=cwd,
                              env=full_env, stdin=subprocess.DEVNULL if stdin is None else stdin,
                              errors="replace")
    except subprocess.TimeoutExpired:
        pytest.fail(f"ps2asm {' '.join(map(str, args))} did not finish within {timeout} s")
    return CliOutcome(proc.returncode, proc.stdout, proc.stderr, time.perf_counter() - start)


def assert_handled(outcome: CliOutcome, *, expect: tuple[int, ...] = (0, 1)) -> None:
    """Exit 0 or 1 (or what the case names), no traceback, no internal error."""
    assert outcome.returncode in expect, (outcome.returncode, outcome.stderr[-2000:])
    assert "Traceback" not in outcome.stderr, outcome.stderr[-2000:]
    assert "internal error" not in outcome.stderr, outcome.stderr[-2000:]


@pytest.fixture
def cli():
    return run_cli
