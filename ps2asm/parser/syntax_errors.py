"""Lark's syntax exceptions as located diagnostics with human messages.

``expected a register, found ','`` rather than ``Unexpected token Token('COMMA', ',')``.
Only this module and ``grammar``/``parse`` know about Lark's exception types.
"""
from __future__ import annotations

from dataclasses import dataclass

from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ..diagnostics import Diagnostic, SourceFile, Span

# How each terminal reads in "expected ..." (in this order); None: not worth listing.
_TERMINAL_WORDS: dict[str, str | None] = {
    "VERSION": "the version line (vs_2_0 or ps_2_0)",
    "NAME": "a register",
    "NUMBER": "a number",
    "MINUS": None,
    "BANG": None,
    "COMMA": "','",
    "LSQB": "'['",
    "PLUS": "'+'",
    "RSQB": "']'",
    "RPAR": None,  # only after '(p0': listing it after every operand would mislead
    "SWIZZLE": "a swizzle/mask",
    "_NL": "the end of the line",
    "$END": "the end of the file",
    "PREPROC": None,
    "DEF": None,
    "LPAR": None,
}


@dataclass(frozen=True)
class SyntaxProblem:
    diagnostic: Diagnostic
    offset: int  # where the parse stopped
    recoverable: bool  # whether dropping the offending line and parsing on makes sense


def describe_expected(expected: set[str]) -> str:
    if "DEF" in expected:
        return "an instruction"  # the start of a statement
    if "VERSION" in expected:
        return _TERMINAL_WORDS["VERSION"]  # type: ignore[return-value]
    if "NAME" in expected and "NUMBER" in expected and "BANG" not in expected:
        # def values, or the terms of a relative address
        words = ["a number"] if "MINUS" in expected else ["a0.x, aL or an integer offset"]
    else:
        words = []
    for name, word in _TERMINAL_WORDS.items():
        if name in expected and word is not None and not (words and name in ("NAME", "NUMBER")):
            words.append(word)
    if not words:
        return "something else"
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def _describe_found(text: str) -> str:
    if len(text) > 24:
        text = text[:21] + "..."
    return f"'{text}'"


def _describe_char(ch: str) -> str:
    if ch.isprintable() and not ch.isspace():
        return f"'{ch}'"
    return f"the character U+{ord(ch):04X}"


def syntax_problem(source: SourceFile, exc: UnexpectedInput, base: int = 0,
                   length: int | None = None) -> SyntaxProblem:
    """The diagnostic for Lark's ``exc`` raised on ``source.text[base:base + length]`` (one
    line: its end reads as the end of the line, or of the file on the last line)."""
    text = source.text
    length = len(text) - base if length is None else length
    line_end = base + length
    at_file_end = not text.startswith("\n", line_end)
    if isinstance(exc, UnexpectedToken):
        token = exc.token
        # the line was parsed alone: its end is where the full text has a newline
        expected = {"_NL" if name == "$END" else name for name in exc.expected}
        if token.type == "$END" and at_file_end:
            at = len(text.rstrip())
            found, span = "the end of the file", Span(source, at, at)
        elif token.type in ("$END", "_NL"):
            at = line_end if token.type == "$END" else base + token.start_pos
            found, span = "the end of the line", Span(source, at, at)
        else:
            found = _describe_found(str(token))
            span = Span(source, base + token.start_pos, base + token.end_pos)
        message = f"expected {describe_expected(expected)}, found {found}"
        if expected == {"_NL"}:
            message = f"expected the end of the line (one statement per line), found {found}"
        recoverable = "VERSION" not in expected
        return SyntaxProblem(Diagnostic(message, span, "syntax"), span.start, recoverable)
    if isinstance(exc, UnexpectedCharacters):
        assert exc.pos_in_stream is not None  # the lexer always says where it stopped
        pos = base + exc.pos_in_stream
        expected = set(exc.allowed or ())
        message = (f"expected {describe_expected(expected)}, found {_describe_char(text[pos])}"
                   if expected else f"unexpected {_describe_char(text[pos])}")
        return SyntaxProblem(Diagnostic(message, Span(source, pos, pos + 1), "syntax"), pos,
                             "VERSION" not in expected)
    if isinstance(exc, UnexpectedEOF):
        at = len(text.rstrip()) if at_file_end else line_end
        found = "file" if at_file_end else "line"
        return SyntaxProblem(Diagnostic(f"unexpected end of the {found}", Span(source, at, at),
                                        "syntax"), at, False)
    pos = base + (getattr(exc, "pos_in_stream", None) or 0)
    return SyntaxProblem(Diagnostic(f"syntax error: {exc}", Span(source, pos, pos + 1), "syntax"),
                         pos, False)
