"""ps2asm.files.processes: time limits, crashes and exit statuses of external tools."""
from __future__ import annotations

import os
import time

import pytest

from ps2asm.files import ToolError, run_tool
from ps2asm.files.processes import DEFAULT_TIMEOUT, signal_name, tool_timeout


def script(tmp_path, body: str) -> str:
    path = tmp_path / "tool"
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(0o755)
    return str(path)


def test_status_and_output_are_returned(tmp_path):
    res = run_tool([script(tmp_path, "echo out; echo err >&2; exit 3")])
    assert (res.returncode, res.stdout, res.stderr) == (3, "out\n", "err\n")


def test_a_crash_is_an_error_naming_the_signal(tmp_path):
    with pytest.raises(ToolError, match=r"crashed \(killed by SIGSEGV\) with no output"):
        run_tool([script(tmp_path, "kill -SEGV $$")])


def test_a_hang_is_stopped_with_its_children(tmp_path):
    marker = tmp_path / "child-still-ran"
    # the child sleeps, then would leave a marker: killing the group must stop it too
    tool = script(tmp_path, f"(sleep 2; touch {marker}) & sleep 30")
    start = time.monotonic()
    with pytest.raises(ToolError, match="did not finish within 0.5 s"):
        run_tool([tool], timeout=0.5)
    assert time.monotonic() - start < 10
    time.sleep(2.5)
    assert not marker.exists()


def test_a_missing_tool_is_an_error(tmp_path):
    with pytest.raises(ToolError, match="cannot run"):
        run_tool([str(tmp_path / "no-such-tool")])


def test_timeout_from_the_environment(monkeypatch):
    monkeypatch.setenv("PS2ASM_TOOL_TIMEOUT", "2.5")
    assert tool_timeout() == 2.5
    for bad in ("", "soon", "-1", "0"):
        monkeypatch.setenv("PS2ASM_TOOL_TIMEOUT", bad)
        assert tool_timeout() == DEFAULT_TIMEOUT


def test_signal_names():
    assert signal_name(-11) == "SIGSEGV"
    assert signal_name(0) is None and signal_name(2) is None


def test_sigterm_handler_exits_143():
    import signal
    import subprocess
    import sys
    code = ("import os, signal, time\n"
            "from ps2asm.files import unwind_on_sigterm\n"
            "unwind_on_sigterm()\n"
            "try:\n"
            "    os.kill(os.getpid(), signal.SIGTERM)\n"
            "    time.sleep(5)\n"
            "finally:\n"
            "    print('cleaned up')\n")
    from pathlib import Path
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True,
                          timeout=30, env=env)
    assert proc.returncode == 128 + signal.SIGTERM
    assert proc.stdout == "cleaned up\n"
