"""A C-style preprocessor for shader text, as the native assembler reads it.

Directives: ``#define`` (object-like and with arguments), ``#undef``, ``#if``/``#ifdef``/
``#ifndef``/``#elif``/``#else``/``#endif`` (``defined X`` and ``defined(X)``; integer
expressions with C's operators and precedence, evaluated by precedence climbing below, never
``eval``), ``#include "x"`` (the including file's folder, then the search
path) and ``#include <x>`` (the search path), ``#line N ["file"]``, ``#error`` (a located
error), ``#pragma`` (ignored: no pragma changes how ps2asm reads a shader) and the null
directive ``#``.  A backslash at the end of a line continues it.  The ``#`` and ``##``
operators are not supported (shader sources do not use them).

Comments (``//``, ``;``, ``/* */``) are blanked first with ``comments.scan``, so a directive
or a macro name inside a comment does nothing.  The output text keeps the program lines only
(directive lines and skipped groups drop out); each output line carries an ``Origin`` (its
file, the columns of what was written verbatim and of each macro expansion, ``#line``'s
shift), so every later diagnostic points at the original file, line and column.

Hostile input stays bounded: a macro is not expanded again inside its own expansion (so
recursion ends), the text an expansion makes is capped (``MAX_EXPANDED`` a line,
``MAX_TOTAL_EXPANDED`` in all; the count of expansions too), as are the
include depth (``MAX_INCLUDE_DEPTH``, a cycle is named as such), the number of includes,
the nesting of ``#if`` and of parentheses in an expression.
"""
from __future__ import annotations

import os
import re
import stat
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from ..diagnostics import Diagnostic, Origin, SourceFile, Span
from .comments import BOM, ScannedText, scan, undecodable_byte

MAX_INCLUDE_DEPTH = 32
MAX_INCLUDES = 256
# Expansion work: per line (a bomb is stopped where it is used) and in all (many lines
# just under the line caps); characters count at every level of a nested expansion.
MAX_EXPANDED = 1 << 20  # characters the expansions of one line may make
MAX_EXPANSIONS = 100_000  # macro expansions in one line
MAX_TOTAL_EXPANDED = 16 << 20
MAX_TOTAL_EXPANSIONS = 250_000
MAX_NESTING = 256  # open #if groups, parentheses in an expression
MAX_FILE_BYTES = 16 << 20
MAX_ERRORS = 20

_DIRECTIVE_LINE = re.compile(r"(?m)^[ \t\f\v]*#")
_DIRECTIVE = re.compile(r"[ \t\f\v]*#[ \t\f\v]*([A-Za-z_]\w*)?")
_IDENT = re.compile(r"[A-Za-z_]\w*")
# A C pp-number (1, 0x1F, 1.5e-3, 2.f): no macro expands inside one.
_TOKEN = re.compile(r"[A-Za-z_]\w*|\.?\d(?:[eEpP][+-]|[\w.])*")
_MACRO_HEAD = re.compile(r"[ \t\f\v]*([A-Za-z_]\w*)(\()?")
_INCLUDE = re.compile(r'[ \t\f\v]*(?:"([^"\n]*)"|<([^>\n]*)>)[ \t\f\v]*$')
_LINE = re.compile(r'[ \t\f\v]*(\d+)(?:[ \t\f\v]+"([^"\n]*)")?[ \t\f\v]*$')


def has_directives(code: str) -> bool:
    """Whether comment-free code text holds a line that starts with ``#`` (else the
    preprocessor is skipped entirely)."""
    return "#" in code and _DIRECTIVE_LINE.search(code) is not None


@dataclass(frozen=True)
class Macro:
    name: str
    params: tuple[str, ...] | None  # None: object-like
    body: str


@dataclass
class Preprocessed:
    """The program text, its ``SourceFile`` with a line map, and what went wrong."""

    source: SourceFile
    problems: list[Diagnostic] = field(default_factory=list)

    @property
    def scanned(self) -> ScannedText:
        return ScannedText(self.source.text, (), (), None)


class _Stop(Exception):
    """Too many errors, or a cap reached: the rest is not read."""


@dataclass
class _Line:
    """A logical line: its text (continuations joined) and where each physical piece
    starts (position in ``text``, offset in the file)."""

    text: str
    starts: list[tuple[int, int]]
    file: SourceFile

    def piece(self, pos: int) -> int:
        """The index of the physical piece that holds ``pos``."""
        return max(0, bisect_right(self.starts, (pos, 1 << 62)) - 1)

    def offset(self, pos: int) -> int:
        start, offset = self.starts[self.piece(pos)]
        return offset + pos - start

    def span(self, start: int, end: int) -> Span:
        return Span(self.file, self.offset(start), self.offset(max(start, end - 1)) + 1)


class _ExpansionError(Exception):
    """A macro call that cannot be expanded; ``fatal`` when a cap is reached (the rest of
    the text is not read), else only its line is dropped."""

    def __init__(self, message: str, start: int, end: int, fatal: bool = True):
        super().__init__(message)
        self.message, self.start, self.end, self.fatal = message, start, end, fatal


class _SkipLine(Exception):
    """The line had an error (already recorded): it is left out."""


class _Preprocessor:
    def __init__(self, include_dirs: Sequence[str | os.PathLike[str]]):
        self.include_dirs = [Path(d) for d in include_dirs]
        self.macros: dict[str, Macro] = {}
        self.problems: list[Diagnostic] = []
        self.out: list[str] = []
        self.origins: list[Origin] = []
        self.includes = 0
        self.expanded = self.expansions = 0  # this line's
        self.total_expanded = self.total_expansions = 0  # earlier lines'

    # -- diagnostics -----------------------------------------------------------------
    def error(self, message: str, span: Span, rule: str = "preprocessor") -> None:
        self.problems.append(Diagnostic(message, span, rule))
        if len(self.problems) >= MAX_ERRORS:
            raise _Stop

    # -- files -----------------------------------------------------------------------
    def run_file(self, source: SourceFile, scanned: ScannedText, stack: tuple[str, ...]) -> None:
        if scanned.unclosed_comment is not None:
            opener = scanned.unclosed_comment
            self.error("this /* comment is never closed with */",
                       Span(source, opener, opener + 2), "syntax")
        for bad in scanned.bad_bytes[:MAX_ERRORS]:
            self.error(f"byte 0x{undecodable_byte(source.text[bad]) or 0:02X} is not UTF-8 "
                       "text (other encodings are read only inside comments)",
                       Span(source, bad, bad + 1), "encoding")
        name, shift = source.name, 0
        groups: list[tuple[bool, bool, bool, Span]] = []  # active, taken, seen_else, at
        for line in _logical_lines(source, scanned.code):
            try:
                name, shift = self.line(line, groups, source, stack, name, shift)
            except _SkipLine:
                continue
        for *_, opened in groups:
            self.error("this #if is never closed with #endif", opened)

    def line(self, line: _Line, groups: list[tuple[bool, bool, bool, Span]],
             source: SourceFile, stack: tuple[str, ...], name: str,
             shift: int) -> tuple[str, int]:
        """Read one logical line: a directive, or program text if its group is active.
        Returns the file name and line shift to report from here on (``#line``)."""
        active = all(g[0] for g in groups)
        directive = _DIRECTIVE.match(line.text)
        if directive is None:
            if active and line.text.strip():
                self.emit(line, name, shift)
            return name, shift
        word = directive.group(1) or ""
        rest_at = directive.end()
        rest = line.text[rest_at:]
        at = line.span(0, len(line.text.rstrip()))
        if word in ("if", "ifdef", "ifndef"):
            if len(groups) >= MAX_NESTING:
                self.error(f"more than {MAX_NESTING} nested #if groups", at)
                raise _Stop
            value = active and self.condition(word, line, rest_at)
            groups.append((value, value, False, at))
        elif word in ("elif", "else"):
            if not groups:
                self.error(f"#{word} without #if", at)
                return name, shift
            _, taken, seen_else, opened = groups[-1]
            if seen_else:
                self.error(f"#{word} after #else", at)
            outer = all(g[0] for g in groups[:-1])
            value = outer and not taken and (
                word == "else" or self.condition("if", line, rest_at))
            groups[-1] = (value, taken or value, word == "else", opened)
        elif word == "endif":
            if not groups:
                self.error("#endif without #if", at)
            else:
                groups.pop()
        elif not active:
            return name, shift  # any other directive of a skipped group is not read
        elif word == "define":
            self.define(line, rest_at)
        elif word == "undef":
            ident = _MACRO_HEAD.match(rest)
            if ident is None:
                self.error("#undef takes a macro name", at)
            else:
                self.macros.pop(ident.group(1), None)
        elif word == "include":
            self.include(line, rest_at, source, stack)
        elif word == "line":
            match = _LINE.match(line.text, rest_at) or _LINE.match(
                self.expand_text(line, rest_at)[0])
            if match is None:
                self.error('#line takes a line number and an optional "file name"', at)
                return name, shift
            real_next = source.location(line.offset(len(line.text)))[0] + 1
            shift = int(match.group(1)) - real_next
            name = match.group(2) if match.group(2) is not None else name
        elif word == "error":
            self.error(f"#error{rest.rstrip()}" if rest.strip() else "#error", at,
                       "preprocessor-error")
        elif word == "pragma" or word == "":
            return name, shift  # no pragma changes how ps2asm reads a shader; '#' alone is null
        else:
            self.error(f"unknown preprocessor directive '#{word}'",
                       line.span(directive.start(1), directive.end(1)))
        return name, shift

    def include(self, line: _Line, rest_at: int, source: SourceFile,
                stack: tuple[str, ...]) -> None:
        at = line.span(0, len(line.text.rstrip()))
        match = _INCLUDE.match(line.text, rest_at)  # no macro expands inside "x" or <x>
        if match is None:
            match = _INCLUDE.match(self.expand_text(line, rest_at)[0])
        if match is None:
            self.error('#include takes "file" or <file>', at)
            return
        quoted, wanted = match.group(1) is not None, match.group(1) or match.group(2) or ""
        path = self.find(wanted, source.name if quoted else None)
        if path is None:
            where = ", ".join(str(d) for d in self.include_dirs) or "no search path (-I)"
            self.error(f"cannot find include file '{wanted}' (searched: "
                       f"{'its folder, ' if quoted else ''}{where})", at, "include")
            return
        key = os.path.realpath(path)
        if len(stack) >= MAX_INCLUDE_DEPTH:  # a guarded cycle never gets this deep
            last = len(stack) - 1 - stack[::-1].index(key) if key in stack else -1
            chain = stack[last:] + (key,) if last >= 0 else ()
            what = ("an include cycle: " + " -> ".join(os.path.basename(p) for p in chain)
                    if chain else f"includes nested deeper than {MAX_INCLUDE_DEPTH}")
            self.error(what, at, "include")
            raise _Stop
        self.includes += 1
        if self.includes > MAX_INCLUDES:
            self.error(f"more than {MAX_INCLUDES} includes", at, "include")
            raise _Stop
        text, problem = _read(path)
        if problem:
            self.error(f"cannot read include file '{wanted}': {problem}", at, "include")
            return
        included = SourceFile(str(path), text)
        self.run_file(included, scan(included.text), stack + (key,))

    def find(self, wanted: str, including: str | None) -> Path | None:
        if not wanted:
            return None
        folders = list(self.include_dirs)
        if including is not None and not including.startswith("<"):
            folders.insert(0, Path(including).parent)
        if os.path.isabs(wanted):
            folders = [Path("/")]
        for folder in folders:
            candidate = folder / wanted
            if candidate.exists():  # _read refuses what is not a regular file
                return candidate
        return None

    # -- macros ----------------------------------------------------------------------
    def next_line(self) -> None:
        """Start the per-line expansion counts afresh (the totals keep counting)."""
        self.total_expanded += self.expanded
        self.total_expansions += self.expansions
        self.expanded = self.expansions = 0

    def define(self, line: _Line, rest_at: int) -> None:
        head = _MACRO_HEAD.match(line.text, rest_at)
        if head is None:
            self.error("#define takes a macro name", line.span(0, len(line.text.rstrip())))
            return
        name, params = head.group(1), None
        pos = head.end()
        if head.group(2):  # NAME( with no blank: a macro with arguments
            close = line.text.find(")", pos)
            if close < 0:
                self.error(f"the parameter list of '{name}' is not closed",
                           line.span(head.start(1), len(line.text)))
                return
            names = [p.strip() for p in line.text[pos:close].split(",")]
            if names == [""]:
                names = []
            bad = [p for p in names if _IDENT.fullmatch(p) is None]
            if bad or len(set(names)) != len(names):
                self.error(f"bad parameter list of '{name}': '{line.text[pos:close]}'",
                           line.span(pos, close))
                return
            params, pos = tuple(names), close + 1
        if name == "defined":
            self.error("'defined' cannot be a macro name", line.span(head.start(1), head.end(1)))
            return
        self.macros[name] = Macro(name, params, line.text[pos:].strip())

    def emit(self, line: _Line, name: str, shift: int) -> None:
        text, pieces = self.expand_text(line, 0)
        if not text.strip():
            return
        self.out.append(text)
        self.origins.append(Origin(line.file, tuple(pieces), name, shift))

    def expand_text(self, line: _Line, start: int) -> tuple[str, list[tuple[int, int, int, bool]]]:
        """The line from ``start`` with every macro expanded, and its pieces for ``Origin``."""
        text = line.text
        pieces: list[tuple[int, int, int, bool]] = []
        out: list[str] = []
        size = 0

        def verbatim(a: int, b: int) -> None:
            nonlocal size
            # one piece per physical line, so continued lines map column by column
            for k in range(line.piece(a), len(line.starts)):
                pos, offset = line.starts[k]
                if pos >= b:
                    break
                end = line.starts[k + 1][0] if k + 1 < len(line.starts) else len(text)
                lo, hi = max(a, pos), min(b, end)
                if lo < hi:
                    pieces.append((size, offset + lo - pos, offset + hi - pos, True))
                    size += hi - lo
            out.append(text[a:b])

        if not self.macros:
            verbatim(start, len(text))
            return "".join(out), pieces
        self.next_line()
        pos = start
        for match in _TOKEN.finditer(text, start):
            word = match.group()
            macro = self.macros.get(word)
            if macro is None:
                continue
            try:
                result, end = self.invoke(macro, text, match.end(), set())
            except _ExpansionError as exc:
                self.error(exc.message, line.span(match.start(), max(exc.end, match.end())))
                raise (_Stop if exc.fatal else _SkipLine) from None
            if end is None:
                continue  # a macro with arguments, not called
            verbatim(pos, match.start())
            pieces.append((size, line.offset(match.start()), line.offset(end - 1) + 1, False))
            out.append(result)
            size += len(result)
            pos = end
        verbatim(pos, len(text))
        return "".join(out), pieces

    def invoke(self, macro: Macro, text: str, after: int,
               disabled: set[str]) -> tuple[str, int | None]:
        """Expand ``macro`` named just before ``after`` in ``text``: (result, end of the
        call), or end None when a macro with arguments is not followed by '('."""
        self.expansions += 1
        if self.expansions > MAX_EXPANSIONS or \
                self.total_expansions + self.expansions > MAX_TOTAL_EXPANSIONS:
            total = self.expansions <= MAX_EXPANSIONS
            raise _ExpansionError(
                f"more than {MAX_TOTAL_EXPANSIONS if total else MAX_EXPANSIONS} macro "
                f"expansions{' in the whole text' if total else ' in one line'}", after, after)
        if len(disabled) >= MAX_NESTING:  # a chain A -> B -> C ... (each one level deeper)
            raise _ExpansionError(f"macros expand inside each other more than {MAX_NESTING} "
                                  "levels deep", after, after)
        if macro.params is None:
            body, end = macro.body, after
        else:
            parsed = _arguments(text, after)
            if parsed is None:
                return "", None
            args, end = parsed
            if len(args) == 1 and not args[0].strip() and not macro.params:
                args = []
            if len(args) != len(macro.params):
                raise _ExpansionError(
                    f"macro '{macro.name}' takes {len(macro.params)} argument(s), "
                    f"found {len(args)}", after, end, fatal=False)
            values = {p: self.rescan(a.strip(), disabled) for p, a in zip(macro.params, args)}
            body = _IDENT.sub(lambda m: values.get(m.group(), m.group()), macro.body)
        disabled.add(macro.name)  # while its own expansion is rescanned (O(1), not a copy)
        try:
            return self.rescan(body, disabled), end
        finally:
            disabled.discard(macro.name)

    def rescan(self, text: str, disabled: set[str]) -> str:
        """``text`` with its macros expanded; those in ``disabled`` (being expanded) stay."""
        out, pos = [], 0
        for match in _TOKEN.finditer(text):
            if match.start() < pos:
                continue
            macro = self.macros.get(match.group())
            if macro is None or macro.name in disabled:
                continue
            result, end = self.invoke(macro, text, match.end(), disabled)
            if end is None:
                continue
            out.append(text[pos:match.start()])
            out.append(result)
            pos = end
        out.append(text[pos:])
        result = "".join(out)
        self.expanded += len(result)
        if self.total_expanded + self.expanded > MAX_TOTAL_EXPANDED:
            raise _ExpansionError(f"macro expansions make more than {MAX_TOTAL_EXPANDED} "
                                  "characters in the whole text", 0, 0)
        if self.expanded > MAX_EXPANDED:
            raise _ExpansionError(f"macro expansion makes more than {MAX_EXPANDED} "
                                  "characters", 0, 0)
        return result

    # -- #if -------------------------------------------------------------------------
    def condition(self, word: str, line: _Line, rest_at: int) -> bool:
        at = line.span(0, len(line.text.rstrip()))
        rest = line.text[rest_at:]
        if word in ("ifdef", "ifndef"):
            ident = _MACRO_HEAD.match(rest)
            if ident is None or rest[ident.end():].strip():
                self.error(f"#{word} takes one macro name", at)
                return False
            return (ident.group(1) in self.macros) == (word == "ifdef")
        replaced = _DEFINED.sub(lambda m: "1" if (m.group(1) or m.group(2)) in self.macros
                                else "0", rest)
        self.next_line()
        try:
            expanded = self.rescan(replaced, set())
        except _ExpansionError as exc:
            self.error(exc.message, at)
            raise _Stop from None
        try:
            return evaluate(expanded) != 0
        except ExpressionError as exc:
            self.error(f"#{word}: {exc}", at)
            return False


_DEFINED = re.compile(r"\bdefined\s*(?:\(\s*([A-Za-z_]\w*)\s*\)|([A-Za-z_]\w*))")


def _arguments(text: str, after: int) -> tuple[list[str], int] | None:
    """The arguments of a call whose '(' follows ``after`` (blanks allowed), split at
    top-level commas, and the end of the call; None when no '(' follows."""
    pos = after
    while pos < len(text) and text[pos] in " \t\f\v":
        pos += 1
    if pos >= len(text) or text[pos] != "(":
        return None
    depth, args, start = 0, [], pos + 1
    for k in range(pos, len(text)):
        ch = text[k]
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth == 0:
                args.append(text[start:k])
                return args, k + 1
        elif ch == "," and depth == 1:
            args.append(text[start:k])
            start = k + 1
    raise _ExpansionError("the arguments of this macro call are not closed on its line",
                          after, len(text), fatal=False)


def _logical_lines(source: SourceFile, code: str) -> list[_Line]:
    """The lines of comment-free code, each joined with the lines its backslashes continue."""
    lines: list[_Line] = []
    pos, size = 0, len(code)
    while pos < size:
        parts: list[str] = []
        starts: list[tuple[int, int]] = []
        length = 0
        while True:
            end = code.find("\n", pos)
            end = size if end < 0 else end
            stop = end - 1 if end > pos and code[end - 1] == "\r" else end
            piece = code[pos:stop]
            continued = piece.endswith("\\") and end < size
            if continued:
                piece = piece[:-1]
            starts.append((length, pos))
            parts.append(piece)
            length += len(piece)
            pos = end + 1
            if not continued:
                break
        lines.append(_Line("".join(parts), starts, source))
    return lines


def _read(path: Path) -> tuple[str, str]:
    """An include file's text (UTF-8; other bytes kept as lone surrogates) and "", or ""
    and why it cannot be read.  Only regular files of bounded size are read, so a device
    or FIFO cannot hang the reader."""
    try:  # O_NONBLOCK: opening a FIFO does not wait for a writer
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            return "", "not a regular file"
        with open(fd, "rb") as handle:
            info = os.fstat(handle.fileno())
            if info.st_size > MAX_FILE_BYTES:
                return "", f"larger than {MAX_FILE_BYTES >> 20} MiB"
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        return "", str(exc.strerror or exc)
    return data.decode("utf-8", errors="surrogateescape").removeprefix(BOM), ""


def preprocess(source: SourceFile, scanned: ScannedText | None = None,
               include_dirs: Sequence[str | os.PathLike[str]] = ()) -> Preprocessed:
    """Run the directives of ``source``; the result's text holds the program lines only."""
    pre = _Preprocessor(include_dirs)
    key = os.path.realpath(source.name) if not source.name.startswith("<") else source.name
    try:
        pre.run_file(source, scanned if scanned is not None else scan(source.text), (key,))
    except _Stop:
        pass
    text = "".join(line + "\n" for line in pre.out)
    # The end of the text (after the last line) is the end of the file as written.
    end = len(source.text.rstrip())
    origins = (*pre.origins, Origin(source, ((0, end, end, False),), source.name))
    return Preprocessed(SourceFile(source.name, text, origins), pre.problems)


# -- #if expressions: precedence climbing over C's integer operators ---------------------
class ExpressionError(Exception):
    pass


_EXPR_TOKEN = re.compile(
    r"\s*(?:(0[xX][0-9A-Fa-f]+|\d+)[uUlL]*|([A-Za-z_]\w*)|"
    r"(<<|>>|<=|>=|==|!=|&&|\|\||[-+*/%<>&^|!~?:()]))")
_BINARY = {  # C's precedence, higher binds tighter; all left-associative
    "*": 10, "/": 10, "%": 10, "+": 9, "-": 9, "<<": 8, ">>": 8,
    "<": 7, ">": 7, "<=": 7, ">=": 7, "==": 6, "!=": 6, "&": 5, "^": 4, "|": 3,
    "&&": 2, "||": 1,
}


def _wrap(value: int) -> int:
    """C's intmax_t arithmetic: 64-bit two's complement."""
    value &= (1 << 64) - 1
    return value - (1 << 64) if value >= 1 << 63 else value


def _tokens(text: str) -> list[tuple[str, int | str]]:
    tokens: list[tuple[str, int | str]] = []
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        match = _EXPR_TOKEN.match(text, pos)
        if match is None:
            raise ExpressionError(f"unexpected '{text[pos:].strip()[:20]}' in the expression")
        number, ident, op = match.groups()
        if number is not None:
            tokens.append(("num", _wrap(int(number, 0) if not number.startswith("0")
                                        or number.lower().startswith("0x") or number == "0"
                                        else int(number, 8))))
        elif ident is not None:
            tokens.append(("num", 0))  # an identifier left after expansion is 0, as in C
        else:
            tokens.append(("op", op))
        pos = match.end()
    return tokens


class _Evaluator:
    def __init__(self, tokens: list[tuple[str, int | str]]):
        self.tokens, self.pos, self.depth = tokens, 0, 0
        self.unevaluated = 0  # inside the operand C does not evaluate (0 && x, 1 || x, ?:)

    def peek(self) -> str | None:
        if self.pos < len(self.tokens) and self.tokens[self.pos][0] == "op":
            return str(self.tokens[self.pos][1])
        return None

    def expect(self, op: str) -> None:
        if self.peek() != op:
            raise ExpressionError(f"expected '{op}'")
        self.pos += 1

    def conditional(self) -> int:
        condition = self.binary(1)
        if self.peek() != "?":
            return condition
        self.pos += 1
        self.enter()
        yes = self.operand(self.conditional, skipped=not condition)
        self.expect(":")
        no = self.operand(self.conditional, skipped=bool(condition))
        self.depth -= 1
        return yes if condition else no

    def operand(self, parse: Callable[[], int], skipped: bool) -> int:
        """Parse an operand; one C does not evaluate raises no error (``0 && 1 / 0``)."""
        self.unevaluated += skipped
        try:
            return parse()
        finally:
            self.unevaluated -= skipped

    def enter(self) -> None:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise ExpressionError(f"nested deeper than {MAX_NESTING}")

    def binary(self, lowest: int) -> int:
        left = self.unary()
        while (op := self.peek()) in _BINARY and _BINARY[op] >= lowest:
            self.pos += 1
            level = _BINARY[op] + 1
            skipped = (op == "&&" and not left) or (op == "||" and bool(left))
            right = self.operand(partial(self.binary, level), skipped)
            left = _apply(op, left, right, self.unevaluated > 0 or skipped)
        return left

    def unary(self) -> int:
        if self.pos >= len(self.tokens):
            raise ExpressionError("the expression ends too early")
        kind, value = self.tokens[self.pos]
        self.pos += 1
        if kind == "num":
            return int(value)
        self.enter()
        try:
            if value == "(":
                inner = self.conditional()
                self.expect(")")
                return inner
            if value in ("-", "+", "!", "~"):
                operand = self.unary()
                return {"-": _wrap(-operand), "+": operand, "!": int(not operand),
                        "~": _wrap(~operand)}[str(value)]
            raise ExpressionError(f"unexpected '{value}'")
        finally:
            self.depth -= 1


def _apply(op: str, a: int, b: int, unevaluated: bool = False) -> int:
    if unevaluated and ((op in ("/", "%") and b == 0) or (op in ("<<", ">>")
                                                          and not 0 <= b < 64)):
        return 0  # C never computes it
    if op in ("/", "%"):
        if b == 0:
            raise ExpressionError("division by zero")
        quotient = abs(a) // abs(b) * (1 if (a < 0) == (b < 0) else -1)  # C truncates
        return _wrap(quotient if op == "/" else a - quotient * b)
    if op in ("<<", ">>"):
        if not 0 <= b < 64:
            raise ExpressionError(f"shift by {b} is outside 0..63")
        return _wrap(a << b) if op == "<<" else a >> b
    results = {
        "*": a * b, "+": a + b, "-": a - b, "<": int(a < b), ">": int(a > b),
        "<=": int(a <= b), ">=": int(a >= b), "==": int(a == b), "!=": int(a != b),
        "&": a & b, "^": a ^ b, "|": a | b, "&&": int(bool(a) and bool(b)),
        "||": int(bool(a) or bool(b)),
    }
    return _wrap(results[op])


def evaluate(text: str) -> int:
    """The value of a ``#if`` integer expression (after macro expansion)."""
    tokens = _tokens(text)
    if not tokens:
        raise ExpressionError("the expression is empty")
    evaluator = _Evaluator(tokens)
    value = evaluator.conditional()
    if evaluator.pos != len(tokens):
        raise ExpressionError(f"unexpected '{tokens[evaluator.pos][1]}'")
    return value
