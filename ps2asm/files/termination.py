"""SIGTERM unwinds like Ctrl-C: ``finally`` blocks run and temporary files are removed.

Python's default for SIGTERM is to die at once, leaving half-written hidden temp files beside
the outputs.  ``unwind_on_sigterm`` (called once by the CLI's ``main``) raises
``SystemExit(143)`` instead — like KeyboardInterrupt it is no ``Exception``, so only cleanup
code sees it, and the process ends with the status a shell reports for SIGTERM (128 + 15).
"""
from __future__ import annotations

import signal
import threading
from types import FrameType

SIGTERM_STATUS = 128 + signal.SIGTERM


def _terminate(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(SIGTERM_STATUS)


def unwind_on_sigterm() -> None:
    """Install the SIGTERM handler (main thread only: signals are delivered there)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
