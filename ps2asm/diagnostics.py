"""Located diagnostics: one type for every user-facing error, one renderer.

A diagnostic names a rule, a message and a span into a source file; it renders as
``FILE:LINE:COL: error: MESSAGE [rule]`` followed by the source line and a caret (or a
range of carets) under the offending text.  The CLI and the snapshot tests use the same
renderer, so what a test pins is exactly what a user sees.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum


class Severity(StrEnum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"


@dataclass(frozen=True)
class SourceFile:
    """The text a span points into (kept once, shared by every span of a file)."""

    name: str
    text: str

    def line_starts(self) -> list[int]:
        starts = [0]
        for i, ch in enumerate(self.text):
            if ch == "\n":
                starts.append(i + 1)
        return starts

    def location(self, offset: int) -> tuple[int, int]:
        """1-based (line, column) of a character offset."""
        offset = max(0, min(offset, len(self.text)))
        line = self.text.count("\n", 0, offset) + 1
        start = self.text.rfind("\n", 0, offset) + 1
        return line, offset - start + 1

    def line_text(self, line: int) -> str:
        lines = self.text.split("\n")
        if 1 <= line <= len(lines):
            return lines[line - 1].rstrip("\r")
        return ""


@dataclass(frozen=True)
class Span:
    """A half-open character range ``[start, end)`` of a source file."""

    source: SourceFile = field(repr=False)
    start: int
    end: int

    @property
    def line(self) -> int:
        return self.source.location(self.start)[0]

    @property
    def column(self) -> int:
        return self.source.location(self.start)[1]

    def cover(self, other: "Span | None") -> "Span":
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

    def render(self) -> str:
        return render(self)


def render(diag: Diagnostic) -> str:
    """``FILE:LINE:COL: error: MESSAGE [rule]`` + source line + caret range."""
    rule = f" [{diag.rule}]" if diag.rule else ""
    if diag.span is None:
        name = diag.filename or "<input>"
        return f"{name}: {diag.severity}: {diag.message}{rule}"
    src = diag.span.source
    line, col = src.location(diag.span.start)
    head = f"{src.name}:{line}:{col}: {diag.severity}: {diag.message}{rule}"
    text = src.line_text(line)
    end_line, end_col = src.location(max(diag.span.start, diag.span.end - 1))
    if end_line != line:
        width = max(1, len(text) - col + 1)
    else:
        width = max(1, end_col - col + 1)
    # Tabs in the source line keep the caret aligned when echoed in the gutter.
    pad = "".join("\t" if ch == "\t" else " " for ch in text[: col - 1])
    caret = "^" + "~" * (width - 1) if width > 1 else "^"
    return f"{head}\n    {text}\n    {pad}{caret}"


def render_all(diags: "list[Diagnostic] | tuple[Diagnostic, ...]") -> str:
    return "\n".join(render(d) for d in diags)


class ShaderError(Exception):
    """The one exception bad shader input raises; it carries every diagnostic found."""

    def __init__(self, diagnostics: "list[Diagnostic] | Diagnostic"):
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
