"""The pre-pass before the grammar: comments out, undecodable bytes found, in one linear scan.

Comments are cut here by hand (``str.find``), not by a lexer regex, so no input can make the
lexer backtrack: an unclosed ``/*`` costs one search to the end of the text and becomes a
located error at the ``/*``.  The result is the *code text*: the same length as the source,
every comment character (the newlines inside a block comment included, since a block comment
does not end a statement) turned into a space, so every offset into it is an offset into the
source.  Lines of the code text are statements.

Text read from a file that is not valid UTF-8 arrives with each bad byte as a lone surrogate
(``surrogateescape``).  Inside a comment such a byte is read as Latin-1 (old shaders carry
``²`` in comments); anywhere else it is an error at its line and column.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

# Where something other than code may start: a comment opener or an undecodable byte.
_INTERESTING = re.compile(r"//|;|/\*|[\udc80-\udcff]")
_SURROGATES = re.compile(r"[\udc80-\udcff]")
BOM = "\ufeff"


@dataclass(frozen=True)
class CommentText:
    """One comment as written (``// ...``, ``; ...`` or ``/* ... */``), at ``[start, end)``."""

    text: str
    start: int
    end: int


@dataclass(frozen=True)
class ScannedText:
    code: str  # the source with comments blanked, same length
    comments: tuple[CommentText, ...]
    bad_bytes: tuple[int, ...]  # offsets of undecodable bytes outside comments
    unclosed_comment: int | None  # offset of a '/*' that is never closed


def undecodable_byte(ch: str) -> int | None:
    """The byte value a ``surrogateescape`` character stands for, else None."""
    code = ord(ch)
    return code - 0xDC00 if 0xDC80 <= code <= 0xDCFF else None


def as_latin1(text: str) -> str:
    """Undecodable bytes (lone surrogates) read as Latin-1 characters."""
    return _SURROGATES.sub(lambda m: chr(ord(m.group()) - 0xDC00), text)


def _blank(text: str) -> str:
    return " " * len(text)


def scan(text: str) -> ScannedText:
    pieces: list[str] = []
    comments: list[CommentText] = []
    bad: list[int] = []
    unclosed = None
    pos = 0
    undecodable = _SURROGATES.search(text) is not None  # one scan, not one per comment
    if text.startswith(BOM):  # a byte-order mark is not text
        pieces.append(" ")
        pos = 1
    while True:
        match = _INTERESTING.search(text, pos)
        if match is None:
            pieces.append(text[pos:])
            break
        start = match.start()
        pieces.append(text[pos:start])
        opener = match.group()
        if opener == "/*":
            close = text.find("*/", start + 2)
            if close < 0:
                unclosed = start
                end = len(text)
            else:
                end = close + 2
        elif opener in ("//", ";"):
            end = text.find("\n", start)
            end = len(text) if end < 0 else end
            if text[end - 1:end] == "\r":
                end -= 1
        else:  # an undecodable byte in code
            bad.append(start)
            pieces.append(" ")
            pos = start + 1
            continue
        # (CRLF inside a block comment is written back as the rest of the output: "\n")
        written = as_latin1(text[start:end]) if undecodable else text[start:end]
        comments.append(CommentText(written.replace("\r\n", "\n"), start, end))
        pieces.append(_blank(text[start:end]))
        pos = end
        if unclosed is not None:
            break
    code = "".join(pieces)
    assert len(code) == len(text)
    return ScannedText(code, tuple(comments), tuple(bad), unclosed)
