"""One place that turns OS and decoding errors into located diagnostics.

``FileError`` is a ``ShaderError`` carrying one ``FILE: error: ACTION: REASON [io]``
diagnostic, so the CLI prints it like every other bad input and exits 1.
"""
from __future__ import annotations

import errno
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from ..diagnostics import Diagnostic, ShaderError, UsageError

# errno -> the words a user reads; strerror is the fallback
_REASONS = {
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EISDIR: "is a directory",
    errno.ENOTDIR: "a component of the path is not a directory",
    errno.ENOENT: "no such file or directory",
    errno.ENOSPC: "no space left on device",
    errno.EDQUOT: "disk quota exceeded",
    errno.EROFS: "read-only file system",
    errno.ENAMETOOLONG: "file name too long",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EFBIG: "file too large",
    errno.EIO: "input/output error",
}


class FileError(ShaderError):
    """A file could not be read, decoded or written (exit 1, like any other bad input)."""

    def __init__(self, path: str | os.PathLike[str], message: str) -> None:
        self.path = str(path)
        super().__init__(Diagnostic(message, filename=self.path, rule="io"))


def _pil_errors() -> tuple[type, ...]:
    pil = sys.modules.get("PIL.Image")
    if pil is None:
        return ()
    return tuple(t for t in (getattr(pil, "DecompressionBombError", None),
                             getattr(pil, "UnidentifiedImageError", None)) if t is not None)


def _bad_zip_errors() -> tuple[type, ...]:
    # zipfile costs start-up time and only an imported zipfile can have raised BadZipFile
    zipfile = sys.modules.get("zipfile")
    return () if zipfile is None else (zipfile.BadZipFile,)


def is_file_problem(exc: BaseException) -> bool:
    """True for what bad or unreachable files raise (as opposed to bugs)."""
    return isinstance(exc, (OSError, UnicodeError, EOFError, MemoryError, ValueError)
                      + _bad_zip_errors() + _pil_errors())


def reason(exc: BaseException) -> str:
    """The reason a user reads, without Python's type names or errno numbers."""
    if isinstance(exc, OSError) and exc.errno in _REASONS:
        return _REASONS[exc.errno]
    if isinstance(exc, UnicodeDecodeError):
        return f"not UTF-8 text (byte {exc.start})"
    if isinstance(exc, _bad_zip_errors()):
        return f"not a valid .npz (zip) archive ({exc})"
    if isinstance(exc, EOFError):
        return "the file ends early (truncated?)"
    if isinstance(exc, MemoryError):
        return "too large to load into memory"
    if type(exc).__name__ == "UnidentifiedImageError":
        return "not an image file Pillow can decode"
    if isinstance(exc, OSError):
        return exc.strerror or str(exc)
    return str(exc) or type(exc).__name__


def file_error(path: str | os.PathLike[str], action: str, exc: BaseException) -> FileError:
    """``FILE: error: ACTION: REASON [io]`` for an exception met on ``path``."""
    return FileError(path, f"{action}: {reason(exc)}")


@contextmanager
def reporting(path: str | os.PathLike[str], action: str) -> Iterator[None]:
    """Re-raise file problems met inside the block as a ``FileError`` naming ``path``."""
    try:
        yield
    except (ShaderError, UsageError, BrokenPipeError):
        raise  # already a diagnostic, or a closed pipe the CLI treats as success
    except Exception as exc:
        if not is_file_problem(exc):
            raise
        raise file_error(path, action, exc) from None
