"""The fast line reader: the common statement lines read by hand, straight to IR.

The grammar of record stays ``grammars/sm2.lark`` (Lark's LALR parser, then ``builder``):
this module only takes the lines whose reading is certain and cheap, and gives back
exactly the statement (and every span) the Lark path would build.  A line it does not
recognise in full, or one the builder would refuse, is not read here at all (``None``):
``parse.py`` hands it to the Lark path, so every diagnostic stays Lark's or the builder's,
located as before.

Taken: the version line; ``def``/``defi``/``defb``; ``dcl`` forms; instructions with their
modifiers, write masks, swizzles, ``-``/``!`` and the SM1 source suffixes (``r0_bx2``) and
SM3's ``_abs``, relative addressing (``c[a0.x + 4]``, ``v[aL]``), a predicate guard
(``(!p0.x)``, 2_x/SM3) and ps_1_x co-issue (``+``).  Left to Lark: several statements on
one line, ``1 - r0``, preprocessor lines, non-ASCII text, and anything out of the ordinary.

The word decoders are shared with the builder (``names.register_name``,
``builder.mnemonic_meaning``, ``builder.float_value``...), so a word means one thing on
both paths; what is written twice is the operand checks' happy path, and
``tests/parser/test_parser_fast_lines.py`` holds the two paths to the same IR and spans.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from functools import lru_cache

from ..diagnostics import SourceFile, Span
from ..ir import (
    IDENTITY,
    Declaration,
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Predicate,
    Profile,
    Register,
    RegisterFile,
    RelativeAddress,
    SourceModifier,
    Src,
    Swizzle,
    WriteMask,
)
from ..ir.profiles import SM3_2X
from .builder import (
    ANY_INDEX_LIMIT,
    SOURCE_SUFFIXES,
    Mnemonic,
    Statement,
    ValueProblem,
    bool_value,
    float_value,
    int_value,
    mnemonic_meaning,
)
from .names import RegisterName, WordProblem, register_name
from .numbers import integer_value

# Every pattern matches ASCII text only: Unicode digits and spaces are left to the grammar.
_BL = r"[ \t\r\f\v]*"  # the grammar's BLANK
_NAME = r"[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)*(?![A-Za-z0-9_])"  # a whole NAME token
_SWIZZLE = r"\.[A-Za-z]*(?![A-Za-z])"
# An operand: sign, register word, optional [...] and swizzle; the groups are positions.
_OPERAND_BODY = (rf"(?P<sign>[-!])?{_BL}(?P<word>{_NAME})"
                 rf"(?:{_BL}\[(?P<address>[^\[\]]*)\])?(?:{_BL}(?P<swizzle>{_SWIZZLE}))?")
_OPERAND = re.compile(rf"{_BL}{_OPERAND_BODY}{_BL}(?:,|\Z)")
_TERM = re.compile(rf"{_BL}(?:(?P<number>[0-9]+)|(?P<word>{_NAME})(?:{_BL}"
                   rf"(?P<swizzle>{_SWIZZLE}))?){_BL}(?:\+|\Z)")
# A statement's head: '+' (co-issue) or a '(...)' guard, then the instruction word.
_HEAD = re.compile(rf"{_BL}(?:(?P<plus>\+){_BL}|(?P<open>\(){_BL}(?P<guard>{_OPERAND_BODY}){_BL}\)"
                   rf"{_BL})?(?P<mnemonic>{_NAME}){_BL}")
_NUMBER = (r"0[xX][0-9A-Fa-f]+|(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?[fF]?")
_VALUE = re.compile(rf"{_BL},{_BL}(?P<sign>-)?{_BL}(?:(?P<number>{_NUMBER})|(?P<name>{_NAME}))"
                    rf"{_BL}(?=,|\Z)")
_VERSION = re.compile(rf"{_BL}(?P<version>[vp]s[_.][0-9]+[_.](?:[0-9]+|x|sw))"
                      rf"(?![A-Za-z0-9_.]){_BL}\Z", re.IGNORECASE | re.ASCII)
_DEF_KINDS = {kind.value: kind for kind in DefinitionKind}
_VALUE_READERS: dict[DefinitionKind, Callable[[str, bool, bool], float | int | bool]] = {
    DefinitionKind.FLOAT: float_value, DefinitionKind.INT: int_value,
    DefinitionKind.BOOL: bool_value}
_BOOLEAN_FILES = (RegisterFile.CONST_BOOL, RegisterFile.PREDICATE)
_SM3_INDEXED = (RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.OUTPUT)


class _Unsure(Exception):
    """The line is left to the Lark path (raised from deep inside an operand)."""


def version_line(code: str, start: int, end: int,
                 supported: tuple[str, ...]) -> tuple[str, int] | None:
    """``(profile name, end of the version word)`` of a line holding a supported version
    word alone; None for anything else (the Lark path reads it and reports)."""
    match = _VERSION.match(code, start, end)  # ASCII only, as every pattern here
    if match is None:
        return None
    name = match.group("version").lower().replace(".", "_")
    return (name, match.end("version")) if name in supported else None


@lru_cache(maxsize=4096)
def _register_name(word: str, sm3: bool) -> RegisterName | None:
    try:
        return register_name(word, sm3)
    except WordProblem:
        return None


@lru_cache(maxsize=4096)
def _meaning(word: str, profile: Profile) -> Mnemonic | None:
    try:
        meaning = mnemonic_meaning(word, profile)
    except WordProblem:
        return None
    return None if meaning.foreign else meaning


@lru_cache(maxsize=256)
def _mask(letters: str) -> WriteMask | None:
    if not letters:
        return None
    try:
        return WriteMask.parse(letters)
    except ValueError:
        return None


@lru_cache(maxsize=1024)
def _swizzle(letters: str) -> Swizzle | None:
    if not letters:
        return None
    try:
        return Swizzle.parse(letters)
    except ValueError:
        return None


@lru_cache(maxsize=4096)
def _source_suffix(word: str, sm1: bool) -> tuple[str, SourceModifier | None]:
    """SM1: ``r0_bx2`` → ``r0`` and its modifier (as ``builder._source_suffix``)."""
    if not sm1 or "_" not in word:
        return word, None
    head, _, tail = word.partition("_")
    modifier = SOURCE_SUFFIXES.get(tail.lower())
    return (word, None) if modifier is None else (head, modifier)


class FastLines:
    """Reads the statement lines of one program's code text (``statement``)."""

    def __init__(self, source: SourceFile, code: str, profile: Profile):
        self.source, self.code, self.profile = source, code, profile
        self.sm1 = profile.major == 1
        self.ps1 = self.sm1 and profile.is_pixel
        self.sm3 = profile in SM3_2X

    def statement(self, start: int, end: int) -> Statement | None:
        """The statement of the line ``code[start:end]`` (one statement, nothing else on
        it), or None: the line is the Lark path's."""
        try:
            return self._statement(start, end)
        except _Unsure:
            return None

    def _statement(self, start: int, end: int) -> Statement | None:
        code = self.code
        head = _HEAD.match(code, start, end)
        if head is None:
            return None
        word = head.group("mnemonic")
        at = head.end()
        kind = _DEF_KINDS.get(word.lower())
        plus, guard = head.group("plus"), head.group("guard")
        if kind is not None:
            # 'def' after '+' or '(p0)' is a NAME to the grammar, not the DEF keyword
            return None if plus or guard else self._definition(kind, head, at, end)
        meaning = _meaning(word, self.profile)
        if meaning is None:
            return None
        operands = []
        while at < end:
            operand = _OPERAND.match(code, at, end)
            if operand is None:
                return None
            operands.append(operand)
            at = operand.end()
        if operands and code[at - 1] == ",":
            return None  # a trailing comma
        word_start = head.start("mnemonic")
        last = self._operand_end(operands[-1]) if operands else head.end("mnemonic")
        span = Span(self.source, word_start, last)
        if meaning.declaration is not None:
            if len(operands) != 1 or plus or guard:
                return None
            suffix = meaning.declaration
            return Declaration(self._dst(operands[0]), suffix.usage, suffix.usage_index,
                               suffix.sampler_type, suffix.partial, suffix.centroid, span)
        has_dst = meaning.has_dst
        if len(operands) != int(has_dst) + meaning.sources:
            return None
        dst = self._dst(operands[0]) if has_dst else None
        srcs = tuple([self._src(op) for op in operands[int(has_dst):]])
        assert meaning.opcode is not None  # every word but dcl names an opcode
        coissue, predicate = False, None
        if plus:
            if not self.ps1:
                return None
            coissue, span = True, Span(self.source, head.start("plus"), last)
        elif guard:
            if not self.sm3:
                return None
            predicate = self._predicate(head)
            span = Span(self.source, head.start("open"), last)
        return Instruction(meaning.opcode, dst, srcs, meaning.saturate, meaning.partial,
                           meaning.centroid, span, Span(self.source, word_start,
                                                        head.end("mnemonic")),
                           meaning.shift, coissue, predicate, meaning.comparison)

    def _definition(self, kind: DefinitionKind, head: re.Match[str], at: int,
                    end: int) -> Definition | None:
        code = self.code
        target = _OPERAND.match(code, at, end)
        if target is None or code[target.end() - 1] != ",":
            return None
        dst = self._dst(target)
        if not dst.mask.is_full:
            return None
        read = _VALUE_READERS[kind]
        values: list[float | int | bool] = []
        at = last = target.end() - 1  # each value is read with the comma before it
        while at < end:
            value = _VALUE.match(code, at, end)
            if value is None:
                return None
            number = value.group("number")
            try:
                values.append(read(number if number is not None else value.group("name"),
                                   number is not None, value.group("sign") is not None))
            except ValueProblem:
                return None
            at = value.end()
            last = value.end("number") if number is not None else value.end("name")
        if len(values) != (1 if kind is DefinitionKind.BOOL else 4):
            return None
        return Definition(kind, dst.register, tuple(values),
                          Span(self.source, head.start("mnemonic"), last))

    # -- operands (builder._dst, _src, _register, as their happy paths) ---------------
    def _operand_end(self, match: re.Match[str]) -> int:
        if match.group("swizzle") is not None:
            return match.end("swizzle")
        if match.group("address") is not None:
            return match.end("address") + 1
        return match.end("word")

    def _span(self, match: re.Match[str], group: str = "sign") -> Span:
        start = match.start(group) if match.group(group) is not None else match.start("word")
        return Span(self.source, start, self._operand_end(match))

    def _dst(self, match: re.Match[str]) -> Dst:
        if match.group("sign") is not None:
            raise _Unsure
        address = match.group("address")
        if address is not None and not self.sm3:
            raise _Unsure
        name = _register_name(match.group("word"), self.sm3)
        if name is None or name.absolute:
            raise _Unsure
        register, relative = self._register(name, match, "address")
        swizzle = match.group("swizzle")
        mask = WriteMask() if swizzle is None else _mask(swizzle[1:])
        if mask is None:
            raise _Unsure
        return Dst(register, mask, self._span(match), relative)

    def _src(self, match: re.Match[str]) -> Src:
        word, modifier = _source_suffix(match.group("word"), self.sm1)
        name = _register_name(word, self.sm3)
        if name is None:
            raise _Unsure
        register, relative = self._register(name, match, "address")
        if modifier is None:
            modifier = SourceModifier.ABS if self.sm3 and name.absolute else SourceModifier.NONE
        sign = match.group("sign")
        if sign is not None:
            is_bool = register.file in _BOOLEAN_FILES
            if (sign == "!") != is_bool:
                raise _Unsure
        letters = match.group("swizzle")
        swizzle = IDENTITY if letters is None else _swizzle(letters[1:])
        if swizzle is None:
            raise _Unsure
        return Src(register, swizzle, sign is not None, relative, self._span(match), modifier)

    def _predicate(self, head: re.Match[str]) -> Predicate:
        sign = head.group("sign")
        if sign == "-" or head.group("address") is not None:
            raise _Unsure
        name = _register_name(head.group("word"), self.sm3)
        if name is None or name.index is None or name.file is not RegisterFile.PREDICATE:
            raise _Unsure
        letters = head.group("swizzle")
        swizzle = IDENTITY if letters is None else _swizzle(letters[1:])
        if swizzle is None:
            raise _Unsure
        return Predicate(Register(name.file, name.index), swizzle, sign is not None,
                         self._span(head))

    def _register(self, name: RegisterName, match: re.Match[str],
                  group: str) -> tuple[Register, RelativeAddress | None]:
        if match.group(group) is None:
            if name.index is None:
                raise _Unsure
            return Register(name.file, name.index), None
        indexed = _SM3_INDEXED if self.sm3 else (RegisterFile.CONST,)
        if name.index is None and name.file not in indexed:
            raise _Unsure
        index, address = name.index or 0, None
        at, end = match.start(group), match.end(group)
        while True:
            term = _TERM.match(self.code, at, end)
            if term is None:
                raise _Unsure
            number = term.group("number")
            if number is not None:
                value = integer_value(number)
                if value is None:
                    raise _Unsure
                index += value
            elif address is not None:
                raise _Unsure
            else:
                address = self._address(term)
            at = term.end()
            if at >= end and self.code[at - 1] != "+":
                break
        if index >= ANY_INDEX_LIMIT:
            raise _Unsure
        return Register(name.file, index), address

    def _address(self, term: re.Match[str]) -> RelativeAddress:
        name = _register_name(term.group("word"), self.sm3)
        letters = term.group("swizzle")
        if name is None:
            raise _Unsure
        if name.file is RegisterFile.LOOP:
            if letters is not None:
                raise _Unsure
            return RelativeAddress(Register(RegisterFile.LOOP))
        if name.file is not RegisterFile.ADDR or name.index is None:
            raise _Unsure
        swizzle = IDENTITY if letters is None else _swizzle(letters[1:])
        if swizzle is None:
            raise _Unsure
        return RelativeAddress(Register(RegisterFile.ADDR, name.index), swizzle)

