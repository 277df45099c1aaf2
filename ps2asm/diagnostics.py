"""Located diagnostics: one type for every user-facing error, one renderer.

A diagnostic names a rule, a message and a span into a source file; it renders as
``FILE:LINE:COL: error: MESSAGE [rule]`` followed by the source line and a caret (or a
range of carets) under the offending text.  The CLI and the snapshot tests use the same
renderer, so what a test pins is exactly what a user sees.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property


class Severity(StrEnum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"


@dataclass(frozen=True)
class SourceFile:
    """The text a span points into (kept once, shared by every span of a file).  The line
    starts are found once, so locating any number of diagnostics stays linear."""

    name: str
    text: str
    # Preprocessed text: where each of its lines came from (``Origin``), else None.
    origins: tuple[Origin, ...] | None = field(default=None, compare=False, repr=False)

    @cached_property
    def _starts(self) -> list[int]:
        starts, find, at = [0], self.text.find, -1
        while (at := find("\n", at + 1)) >= 0:
            starts.append(at + 1)
        return starts

    def line_starts(self) -> list[int]:
        return list(self._starts)

    def location(self, offset: int) -> tuple[int, int]:
        """1-based (line, column) of a character offset."""
        offset = max(0, min(offset, len(self.text)))
        line = bisect_right(self._starts, offset)
        return line, offset - self._starts[line - 1] + 1

    def line_text(self, line: int) -> str:
        starts = self._starts
        if not 1 <= line <= len(starts):
            return ""
        end = starts[line] - 1 if line < len(starts) else len(self.text)
        return self.text[starts[line - 1]:end].rstrip("\r")

    def original(self, offset: int, end: bool = False) -> tuple[SourceFile, int, str, int]:
        """Where an offset of this text was written: (file, offset there, name to report,
        line shift of a ``#line``).  Text that was not preprocessed is its own original;
        ``end`` places an offset inside a macro expansion at the end of the macro's name."""
        if self.origins is None:
            return self, offset, self.name, 0
        offset = max(0, min(offset, len(self.text)))
        line = bisect_right(self._starts, offset)
        origin = self.origins[min(line, len(self.origins)) - 1]
        column = offset - self._starts[line - 1]
        return origin.file, origin.offset(column, end), origin.name, origin.line_shift


@dataclass(frozen=True)
class Origin:
    """Where one line of preprocessed text came from: ``pieces`` are (column in the line,
    start and end offsets in ``file``, verbatim).  A verbatim piece maps column by column;
    a macro expansion maps to the macro's name (and arguments) as written."""

    file: SourceFile
    pieces: tuple[tuple[int, int, int, bool], ...]
    name: str  # the file name to report (``#line`` may change it)
    line_shift: int = 0  # the line to report minus the file's line (``#line``)

    def offset(self, column: int, end: bool = False) -> int:
        pieces = self.pieces
        k = bisect_right(pieces, (column, 1 << 62)) - 1
        if k < 0:
            return pieces[0][1] if pieces else 0
        out, start, stop, verbatim = pieces[k]
        if verbatim:
            return min(start + column - out, max(start, stop))
        return max(start, stop - 1) if end else start


@dataclass(frozen=True)
class Span:
    """A half-open character range ``[start, end)`` of a source file."""

    source: SourceFile = field(repr=False)
    start: int
    end: int

    @property
    def line(self) -> int:
        """The line as written (in the original file of preprocessed text)."""
        source = self.source
        if source.origins is None:  # text as written (the emitter asks for every statement)
            return bisect_right(source._starts, max(0, min(self.start, len(source.text))))
        file, offset, _, shift = source.original(self.start)
        return file.location(offset)[0] + shift

    @property
    def column(self) -> int:
        file, offset, _, _ = self.source.original(self.start)
        return file.location(offset)[1]

    def cover(self, other: Span | None) -> Span:
        if other is None or other.source is not self.source:
            return self
        return Span(self.source, min(self.start, other.start), max(self.end, other.end))


@dataclass(frozen=True)
class Diagnostic:
    message: str
    span: Span | None = None
    rule: str = ""
    severity: Severity = Severity.ERROR
    filename: str | None = None  # used when there is no span (e.g. an unreadable file)
    echo: bool = True  # False: do not quote the source line (a file that is not a shader)

    def render(self) -> str:
        return render(self)


def escape_char(ch: str) -> str:
    """A character as it may reach a terminal: control characters, lone surrogates (bytes
    that were not UTF-8) and other invisible code points escaped (``\\x1b``, ``\\xb2``)."""
    code = ord(ch)
    if 0xDC80 <= code <= 0xDCFF:  # an undecodable byte (surrogateescape)
        return f"\\x{code - 0xDC00:02x}"
    if ch.isprintable() or ch == " ":
        return ch
    if code < 0x100:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def escape_text(text: str, *, keep: str = "") -> str:
    """``text`` with every character passed through ``escape_char``, except those in
    ``keep`` (e.g. the newlines of a tool's multi-line message)."""
    if text.isprintable():
        return text
    return "".join(ch if ch in keep else escape_char(ch) for ch in text)


def plural(count: int, noun: str, plural_form: str | None = None) -> str:
    """``1 instruction``, ``2 instructions``, ``0 instructions`` (``plural_form`` for irregular
    nouns)."""
    return f"{count} {noun if count == 1 else plural_form or noun + 's'}"


def render(diag: Diagnostic) -> str:
    """``FILE:LINE:COL: error: MESSAGE [rule]`` + source line + caret range.  What comes from
    the input (file name, message, source line) is escaped, so no byte reaches the terminal
    raw; a diagnostic with ``echo=False`` quotes no source line."""
    rule = f" [{diag.rule}]" if diag.rule else ""
    message = escape_text(diag.message, keep="\n")  # messages may run over lines
    if diag.span is None:
        name = escape_text(diag.filename or "<input>")
        return f"{name}: {diag.severity}: {message}{rule}"
    # Preprocessed text is reported where it was written (file, line, column, line text).
    src, start, name, shift = diag.span.source.original(diag.span.start)
    end_src, end, _, _ = diag.span.source.original(max(diag.span.start, diag.span.end - 1),
                                                    end=True)
    line, col = src.location(start)
    head = f"{escape_text(name)}:{line + shift}:{col}: {diag.severity}: {message}{rule}"
    if not diag.echo:
        return head
    text = src.line_text(line)
    end_line, end_col = src.location(end)
    if end_line != line or end_src is not src or end_col < col:
        end_col = len(text) if end_line != line or end_src is not src else col
    # Each character is echoed escaped; the caret spans the escaped width of the range.
    shown = [("\t" if ch == "\t" else escape_char(ch)) for ch in text]
    before = shown[: col - 1]
    width = max(1, sum(len(s) for s in shown[col - 1:end_col]))
    # Tabs in the source line keep the caret aligned when echoed in the gutter.
    pad = "".join("\t" if s == "\t" else " " * len(s) for s in before)
    caret = "^" + "~" * (width - 1) if width > 1 else "^"
    return f"{head}\n    {''.join(shown)}\n    {pad}{caret}"


def render_all(diags: list[Diagnostic] | tuple[Diagnostic, ...]) -> str:
    return "\n".join(render(d) for d in diags)


class ShaderError(Exception):
    """The one exception bad shader input raises; it carries every diagnostic found."""

    def __init__(self, diagnostics: list[Diagnostic] | Diagnostic):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__(render_all(self.diagnostics))

    def __str__(self) -> str:
        return render_all(self.diagnostics)


class UsageError(ValueError):
    """Wrong arguments to an API call (unknown register, bad array shape, missing texture).

    It names the argument at fault; the CLI prints it without a traceback and exits 1.
    """

    def __init__(self, argument: str, message: str):
        self.argument = argument
        super().__init__(f"{argument}: {message}")
