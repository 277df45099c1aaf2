"""Running external tools (glslangValidator, spirv-val): a time limit, the exit status read,
and a diagnostic when the tool hangs, crashes or cannot be started.

The tool runs in its own process group, so a time-out (or Ctrl-C / SIGTERM of ps2asm) kills
it together with anything it started — a shell script's ``sleep`` would otherwise keep the
pipes open and the wait going.
"""
from __future__ import annotations

import os
import signal
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..diagnostics import Diagnostic, ShaderError

if TYPE_CHECKING:
    import subprocess

DEFAULT_TIMEOUT = 60.0  # seconds; glslang takes 10-400 ms per shader
TIMEOUT_ENV = "PS2ASM_TOOL_TIMEOUT"


class ToolError(ShaderError):
    """An external tool could not do its job (exit 1 with ``TOOL: error: …``)."""

    def __init__(self, tool: str, message: str):
        self.tool = tool
        super().__init__(Diagnostic(message, filename=tool, rule="tool"))


@dataclass(frozen=True)
class ToolResult:
    returncode: int
    stdout: str
    stderr: str

    @property
    def output(self) -> str:
        return self.stdout + self.stderr


def tool_timeout() -> float:
    """The time limit: ``PS2ASM_TOOL_TIMEOUT`` seconds when set (and positive), else 60."""
    text = os.environ.get(TIMEOUT_ENV, "")
    try:
        value = float(text)
    except ValueError:
        return DEFAULT_TIMEOUT
    return value if value > 0 else DEFAULT_TIMEOUT


def signal_name(returncode: int) -> str | None:
    """``SIGSEGV`` for a child killed by signal 11 (returncode -11), else None."""
    if returncode >= 0:
        return None
    try:
        return signal.Signals(-returncode).name
    except ValueError:
        return f"signal {-returncode}"


def _kill_group(proc: subprocess.Popen[Any]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def run_tool(argv: list[str], *, timeout: float | None = None) -> ToolResult:
    """Run ``argv`` to completion and return its status and output.

    Raises ``ToolError`` when it cannot start, runs past ``timeout`` (default
    ``tool_timeout()``) or is killed by a signal (a crash); a non-zero exit status is returned
    for the caller to judge, since tools report bad input that way.
    """
    import subprocess  # here: `ps2asm check` runs no tool and skips its start-up cost

    tool = os.path.basename(argv[0])
    limit = tool_timeout() if timeout is None else timeout
    try:
        proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, errors="replace",
                                start_new_session=True)
    except OSError as exc:
        raise ToolError(tool, f"cannot run {argv[0]}: {exc.strerror or exc}") from None
    try:
        stdout, stderr = proc.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        proc.communicate()
        raise ToolError(tool, f"{tool} did not finish within {limit:g} s and was stopped "
                              f"(set {TIMEOUT_ENV} to allow longer)") from None
    except BaseException:
        _kill_group(proc)  # interrupted or terminated: leave no tool running
        proc.wait()
        raise
    # the group may still hold children of a tool that exited: end them too
    _kill_group(proc)
    killed = signal_name(proc.returncode)
    if killed is not None:
        tail = (stdout + stderr).strip()[-400:]
        raise ToolError(tool, f"{tool} crashed (killed by {killed})"
                              + (f"; its last output: {tail}" if tail else " with no output"))
    return ToolResult(proc.returncode, stdout, stderr)
