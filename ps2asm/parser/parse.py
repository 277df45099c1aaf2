"""``parse_program``: text → ``ir.Program``, or ``ShaderError`` with every problem found.

The cost is bounded by construction:

* ``comments.scan`` removes comments in one linear pass (nothing can backtrack);
* a statement is a line of the remaining code text, so the version line is parsed with the
  grammar's ``start`` rule and every later line alone with ``statement_line``: a syntax error
  costs that line only, and parsing goes on with the next line (the errors of up to
  ``MAX_SYNTAX_ERRORS`` lines are reported, with every bad statement before the last);
* reading stops once the program certainly breaks the profile's limits: more slot-costing
  instructions than ``slot_instruction_cap(profile)`` (several times the SM2 slot limits,
  the most a device may give for the others: ``profiles.most_slots``), or more than
  ``statement_cap(profile)`` statements in all.

The version line is checked before anything after it, because text for another profile
(``ps_1_4``, ``vs_3_0``) is not expected to follow this grammar at all.  Text that is not a
shader at all (binary data, a scene file) gets one diagnostic that does not echo it.
"""
from __future__ import annotations

import bisect
import os
import re
from collections.abc import Iterator, Sequence
from functools import cache, lru_cache

from lark import Token, Tree
from lark.exceptions import UnexpectedInput

from ..diagnostics import Diagnostic, ShaderError, SourceFile, Span, UsageError
from ..ir import INSTRUCTIONS, Comment, Instruction, Opcode, Profile, Program
from ..ir.profiles import most_slots, profile_limits, supports
from .builder import ProgramBuilder, Statement, token_bounds
from .comments import CommentText, ScannedText, scan, undecodable_byte
from .fast_lines import FastLines, forget_operands, version_line
from .grammar import sm2_parser
from .names import FOREIGN_MNEMONICS, SETUP_KEYWORDS, WordProblem, opcode_of, split_mnemonic
from .preprocess import has_directives, preprocess
from .syntax_errors import SyntaxProblem, syntax_problem

MAX_SYNTAX_ERRORS = 20
# The largest slot limit of any profile (vs_2_0's 256, ps2asm.validate.limits.VS_SLOTS; the
# parser sits below the validator, so the figure is repeated here and a test pins the two).
LARGEST_SLOT_LIMIT = 256
MAX_SLOT_INSTRUCTIONS = 4 * LARGEST_SLOT_LIMIT
MAX_STATEMENTS = 16 * LARGEST_SLOT_LIMIT  # def/dcl/label lines cost no slot but are few
SUPPORTED = tuple(p.value for p in Profile if supports("parser", p))
_SM2 = (Profile.VS_2_0, Profile.PS_2_0)


def slot_instruction_cap(profile: Profile) -> int:
    """How many slot-costing instructions are read before the file is given up, following the
    profile's limits: four times the budget (every phase of ps_1_4) for shader model 1, whose
    budgets are a dozen slots; ``MAX_SLOT_INSTRUCTIONS`` for vs_2_0/ps_2_0; for vs_3_0/ps_3_0
    the most a device gives (``most_slots``: 32768, so a long fxc listing loads); four times
    the widest caps' slots for 2_x."""
    if profile.major == 1:
        limits = profile_limits(profile)
        return 4 * limits.slots * limits.phases
    if profile in _SM2:
        return MAX_SLOT_INSTRUCTIONS
    slots = most_slots(profile)
    return slots if profile.major == 3 else 4 * slots


def statement_cap(profile: Profile | None) -> int:
    """Statements read in all (dcl/def/label lines cost no slot but are few)."""
    if profile is None or profile in _SM2 or profile.major == 1:
        return MAX_STATEMENTS
    return 4 * slot_instruction_cap(profile)


# A statement's tree depends on its text alone (positions are relative to the line), so the
# trees and statement cuts of lines seen before are kept: a reloaded or edited shader, and
# repeated lines, skip the LALR parse.  Only short lines (every real statement) and the last
# 1024 of them: a kept line costs about 4 KiB (tracemalloc, hologram.psh), so near 4 MiB.
MEMO_LINE_LENGTH = 160
MEMO_LINES = 1024

_WORD = re.compile(r"[ \t\r\f\v]*([A-Za-z][A-Za-z0-9_]*)")
_VERSION_ANYWHERE = re.compile(r"(?im)^[ \t\r\f\v]*[vp]s[_.]\d+[_.](\d+|x|sw)\b")
_OPCODE_NAMES = frozenset(op.value for op in Opcode)
_UTF16_MARKS = ("\udcff\udcfe", "\udcfe\udcff")  # FF FE / FE FF, undecodable as UTF-8


def profile_name(version_text: str) -> str:
    """``PS.2.0`` → ``ps_2_0``."""
    return version_text.lower().replace(".", "_")


def _check_profile(source: SourceFile, token: Token, base: int) -> None:
    name = profile_name(str(token))
    if name not in SUPPORTED:
        start, end = token_bounds(token)
        raise ShaderError(Diagnostic(
            f"profile '{name}' is not supported yet (ps2asm reads {', '.join(SUPPORTED)})",
            Span(source, base + start, base + end), "unsupported-profile"))


def code_lines(code: str) -> Iterator[tuple[int, int]]:
    """``(start, end)`` of each non-blank statement line of the code text; a preprocessor
    line continued with a backslash takes the lines it continues into."""
    pos, size = 0, len(code)
    while pos < size:
        end = code.find("\n", pos)
        end = size if end < 0 else end
        stripped = code[pos:end].strip()
        if stripped.startswith("#"):
            while end < size and _continued(code, end):  # O(1) a line: no re-slicing
                end = code.find("\n", end + 1)
                end = size if end < 0 else end
        if stripped:
            yield pos, end
        pos = end + 1


def _continued(code: str, end: int) -> bool:
    """Whether the line ending at ``end`` ends with a backslash (before any '\\r')."""
    if code[end - 1] == "\r":
        end -= 1
    return code[end - 1] == "\\"


# Several statements on one line (Microsoft's conformance sources write
# ``mov r0.x, t0.x  mov r0.y, t0.y``): a line is cut before an instruction word that
# follows a complete operand (or a mnemonic that takes none), outside brackets; a '+'
# (co-issue) or '(' (predicate) before such a word is cut with it.  Operands are separated
# by commas, so a word after an operand with no comma between is never an operand.
_PIECE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z]*)?|[0-9.][0-9A-Za-z_.]*|\S")


def _is_mnemonic(word: str) -> bool:
    base, _ = split_mnemonic(word)
    name = base.text
    return name in SETUP_KEYWORDS or name in FOREIGN_MNEMONICS or name in _OPCODE_NAMES


def _takes_operands(word: str) -> bool:
    base, _ = split_mnemonic(word)
    try:
        return bool(INSTRUCTIONS[Opcode(base.text)].roles)
    except ValueError:
        return True  # def/dcl and comparison forms take operands


def statement_ranges(code: str, start: int, end: int) -> Iterator[tuple[int, int]]:
    """``(start, end)`` of each statement of the line ``code[start:end]``: one unless the
    line holds several instructions one after another (see ``_PIECE`` above)."""
    if end - start > MEMO_LINE_LENGTH:
        yield from _cut_line(code, start, end)
        return
    for cut_start, cut_end in _line_cuts(code[start:end]):
        yield start + cut_start, start + cut_end


@lru_cache(maxsize=MEMO_LINES)
def _line_cuts(line: str) -> tuple[tuple[int, int], ...]:
    """``statement_ranges`` of one line, relative to its start (kept: a pure function of
    the line's text)."""
    return tuple(_cut_line(line, 0, len(line)))


def _cut_line(code: str, start: int, end: int) -> Iterator[tuple[int, int]]:
    line = code[start:end]
    if "," not in line and " " not in line.strip() and "\t" not in line.strip():
        yield start, end  # one word: nothing to cut (the common endif/else/nop)
        return
    depth, cut = 0, start
    mnemonic = False  # the current statement's instruction word has been seen
    after_operand = False  # the last piece ends an operand (or a mnemonic that takes none)
    pending: int | None = None  # a '+' or '(' that may open the next statement
    for match in _PIECE.finditer(code, start, end):
        piece, at = match.group(), match.start()
        if piece == "[" or piece == "(":
            if depth == 0:
                pending = at if piece == "(" and after_operand else None
            depth += 1
            after_operand = False
            continue
        if piece == "]" or piece == ")":
            depth = max(0, depth - 1)
            after_operand = depth == 0
            continue
        if depth:
            continue
        if piece[0].isalpha() or piece[0] == "_":
            if not mnemonic:
                mnemonic, after_operand, pending = True, not _takes_operands(piece), None
                continue
            if after_operand and _is_mnemonic(piece.split(".")[0]):
                at = pending if pending is not None else at
                if cut < at:
                    yield cut, at
                cut, pending, after_operand = at, None, not _takes_operands(piece)
                continue
            after_operand, pending = True, None  # an operand word (r0.xyz, oC0, b0)
        elif piece == "+" and after_operand:
            pending = at  # co-issue '+': a cut here if an instruction word follows
        else:
            after_operand = piece[0].isdigit() or piece[0] == "."  # a number ends an operand
            pending = None
    yield cut, end


@lru_cache(maxsize=MEMO_LINES)
def _parsed_line(text: str, rule: str) -> Tree[Token]:
    """The tree of one line (a syntax error is raised, and not kept); callers never mutate
    a tree (the builder makes new records from it)."""
    return sm2_parser().parse(text, start=rule)


def forget_parsed_lines() -> None:
    """Empty the memo of line trees, cuts and operands (benchmarks time the parse of
    never-seen text)."""
    _parsed_line.cache_clear()
    _line_cuts.cache_clear()
    forget_operands()


def _costs_a_slot(stmt: Statement, profile: Profile) -> bool:
    return isinstance(stmt, Instruction) and _slot_cost(stmt.opcode, profile) > 0


@cache  # a few hundred (opcode, profile) pairs; the table is fixed
def _slot_cost(opcode: Opcode, profile: Profile) -> int:
    return INSTRUCTIONS[opcode].slots(profile) or 0


def _looks_like_a_statement(line: str) -> bool:
    """Whether a line starts with an instruction or setup word (a shader that lost its
    version line), as opposed to text of some other kind."""
    match = _WORD.match(line)
    if match is None:
        return False
    base, _ = split_mnemonic(match.group(1))
    if base.text in SETUP_KEYWORDS:
        return True
    try:
        opcode_of(base)
    except WordProblem:
        return False
    return True


class _Reader:
    def __init__(self, source: SourceFile, scanned: ScannedText, fast: bool = True):
        self.source, self.scanned, self.use_fast = source, scanned, fast
        self.code = scanned.code
        self.builder = ProgramBuilder(source)
        self.problems: list[Diagnostic] = []  # syntax and encoding
        self.syntax_errors = 0
        self.version_read = False  # lines after the version line may hold several statements
        self.fast: FastLines | None = None  # the fast line reader, once the profile is known

    def _statement_ranges(self) -> Iterator[tuple[int, int, Statement | None]]:
        """The statements of the code: its lines, each after the version line cut where
        several instructions share it, with the statement when the fast reader took the
        line (None: it is Lark's)."""
        code = self.code
        for start, end in code_lines(code):
            if self.version_read and not code[start:end].lstrip().startswith("#"):
                fast = self.fast.statement(start, end) if self.fast is not None else None
                if fast is not None:
                    yield start, end, fast
                    continue
                for piece_start, piece_end in statement_ranges(code, start, end):
                    yield piece_start, piece_end, None
            else:
                yield start, end, None

    def _parse(self, start: int, end: int, rule: str) -> Tree[Token] | None:
        text = self.code[start:end]
        try:
            if len(text) <= MEMO_LINE_LENGTH:
                return _parsed_line(text, rule)
            return sm2_parser().parse(text, start=rule)
        except UnexpectedInput as exc:
            self._syntax(exc, start, end)
            return None

    def _syntax(self, exc: UnexpectedInput, start: int, end: int) -> SyntaxProblem:
        problem = syntax_problem(self.source, exc, start, end - start)
        self.problems.append(problem.diagnostic)
        self.syntax_errors += 1
        return problem

    def _build(self, tree: Tree[Token], base: int) -> Statement | None:
        """Build one ``statement_line`` tree (never a Program: that is the ``start`` rule)."""
        self.builder.base = base
        built: Statement | None = self.builder.transform(tree)
        return built

    def _version(self, start: int, end: int) -> tuple[str | None, int]:
        """Parse the version line: (profile name or None, end of the version word).  An
        unsupported profile is refused at once, whatever follows."""
        read = version_line(self.code, start, end, SUPPORTED) if self.use_fast else None
        if read is not None:  # the version word alone: no parse needed
            return read
        interactive = sm2_parser().parse_interactive(self.code[start:end], start="start")
        version = None
        try:
            for token in interactive.iter_parse():
                if token.type == "VERSION":
                    _check_profile(self.source, token, start)
                    version = token
                    interactive.feed_token(token)
                    # Lark leaves resume_parse and feed_eof unannotated
                    interactive.resume_parse()  # type: ignore[no-untyped-call]
                    break
            else:
                state = interactive.lexer_thread.state
                assert state is not None  # iter_parse has started the lexer
                interactive.feed_eof(state.last_token)  # type: ignore[no-untyped-call]
        except UnexpectedInput as exc:
            problem = self._syntax(exc, start, end)
            if version is None or not problem.recoverable:
                self._not_a_shader(start, end)
                return None, end
        if version is None:
            return None, end
        return profile_name(str(version)), start + token_bounds(version)[1]

    def _not_a_shader(self, start: int, end: int) -> None:
        """Replace a missing-version diagnostic by one that does not echo a file that is
        not a shader at all (binary data, or text of another kind)."""
        text = self.source.text
        binary = "\x00" in text or bool(self.scanned.bad_bytes)
        if not binary and (_VERSION_ANYWHERE.search(self.code)
                           or _looks_like_a_statement(self.code[start:end])):
            return
        if text.startswith(_UTF16_MARKS):
            what = "UTF-16 text: save it as UTF-8"
        elif binary:
            what = "binary data"
        else:
            what = "text without a version line (vs_2_0 or ps_2_0)"
        self.problems = [Diagnostic(f"this is not a shader: the file holds {what}",
                                    Span(self.source, 0, 0), "not-a-shader", echo=False)]
        self.builder.diagnostics.clear()  # e.g. '#' comment lines of a TOML file

    def program(self) -> Program:
        scanned, source = self.scanned, self.source
        if scanned.unclosed_comment is not None:
            at = scanned.unclosed_comment
            self.problems.append(Diagnostic("this /* comment is never closed with */",
                                            Span(source, at, at + 2), "syntax"))
        for at in scanned.bad_bytes[:MAX_SYNTAX_ERRORS]:
            self.problems.append(Diagnostic(
                f"byte 0x{undecodable_byte(source.text[at]):02X} is not UTF-8 text (other "
                f"encodings are read only inside comments)", Span(source, at, at + 1),
                "encoding"))
        profile, statements, first, last = None, [], None, None
        slot_instructions = lines_read = 0
        cap, statements_cap = MAX_SLOT_INSTRUCTIONS, statement_cap(None)
        for start, end, fast in self._statement_ranges():
            if first is None:
                line = self.code[start:end]
                first = start + len(line) - len(line.lstrip())
            if profile is None and not self.code[start:end].lstrip().startswith("#"):
                self.version_read = True
                profile, last = self._version(start, end)
                version_end = last
                if profile is None:
                    break
                self.builder.profile = Profile(profile)
                if self.use_fast:
                    self.fast = FastLines(source, self.code, self.builder.profile)
                cap = slot_instruction_cap(Profile(profile))
                statements_cap = statement_cap(self.builder.profile)
                continue
            if self.syntax_errors >= MAX_SYNTAX_ERRORS:
                break
            lines_read += 1
            if lines_read > statements_cap:
                self.problems.append(Diagnostic(
                    f"more than {statements_cap} statements: far more "
                    f"than any {profile} program holds; the rest of the file is not read",
                    Span(source, start, end), "size-limit"))
                break
            if fast is not None:
                stmt: Statement | None = fast
                assert fast.span is not None  # the fast reader gives every statement its span
                last = fast.span.end
            else:
                tree = self._parse(start, end, "statement_line")
                if tree is None:
                    continue
                stmt = self._build(tree, start)
                last = start + tree.meta.end_pos if not tree.meta.empty else end
            if stmt is None:
                continue
            statements.append(stmt)
            if self.builder.profile is not None and _costs_a_slot(stmt, self.builder.profile):
                slot_instructions += 1
                if slot_instructions > cap:
                    self.problems.append(Diagnostic(
                        f"more than {cap} instructions: far beyond the slot "
                        f"limits of {profile}; the rest of the file is not read",
                        stmt.span, "slot-limit"))
                    break
        if first is None and scanned.unclosed_comment is None:  # only blanks and comments
            at = len(source.text.rstrip())
            self.problems.append(Diagnostic(
                "expected the version line (vs_2_0 or ps_2_0), found the end of the file",
                Span(source, at, at), "syntax"))
        diagnostics = self.problems + self.builder.diagnostics
        if diagnostics or profile is None:
            raise ShaderError(sorted(diagnostics, key=lambda d: d.span.start if d.span else 0))
        assert first is not None and last is not None  # set once the version line is read
        anchors = [(first, version_end)]
        for st in statements:
            assert st.span is not None  # the builder gives every statement its span
            anchors.append((st.span.start, st.span.end))
        comments = attach_comments(source.text, scanned.comments, anchors)
        return Program(Profile(profile), tuple(statements), Span(source, first, last),
                       comments)


def attach_comments(text: str, comments: Sequence[CommentText],
                    anchors: list[tuple[int, int]]) -> tuple[Comment, ...]:
    """Each comment tied to the statement it trails (on that statement's last line) or else
    to the one it precedes; ``anchors`` are the spans of the version line and statements."""
    starts = [start for start, _ in anchors]
    attached, previous_end = [], 0
    for comment in comments:
        k = bisect.bisect_right(starts, comment.start) - 1  # the anchor begun before it
        if k >= 0:
            anchor_end = anchors[k][1]
            if "\n" not in text[anchor_end:comment.start] or comment.start < anchor_end:
                attached.append(Comment(comment.text, k - 1, trailing=True))
                previous_end = comment.end
                continue
            previous_end = max(previous_end, anchor_end)
        blank = text.count("\n", previous_end, comment.start) >= 2
        attached.append(Comment(comment.text, k, blank_line_before=blank))
        previous_end = comment.end
    return tuple(attached)


def parse_program(source: SourceFile,
                  include_dirs: Sequence[str | os.PathLike[str]] = (), *,
                  fast: bool = True) -> Program:
    """Parse shader assembly (no validation).  Raises ``ShaderError`` with located
    diagnostics.  Text with a ``#`` directive at a line start is preprocessed first
    (``preprocess``; ``#include`` searches the file's folder, then ``include_dirs``), and
    its diagnostics point at the lines as written.  ``fast=False`` reads every line with
    the grammar (``fast_lines`` takes the common ones otherwise, to the same result)."""
    if not isinstance(source.text, str):
        raise UsageError("text", f"shader text must be a str, not {type(source.text).__name__}")
    scanned = scan(source.text)
    if has_directives(scanned.code):
        result = preprocess(source, scanned, include_dirs)
        if not result.problems:
            return _Reader(result.source, result.scanned, fast).program()
        try:  # '#' lines of a file that is no shader (a TOML file) get 'not-a-shader'
            _Reader(source, scanned, fast).program()
        except ShaderError as exc:
            if [d.rule for d in exc.diagnostics] == ["not-a-shader"]:
                raise
        raise ShaderError(result.problems)
    return _Reader(source, scanned, fast).program()
