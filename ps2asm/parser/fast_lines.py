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

import dataclasses
import re
from collections.abc import Callable
from functools import lru_cache

from ..diagnostics import SourceFile, Span
from ..ir import (
    FULL_MASK,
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
# Blanks and words are possessive (*+, ++): no token starts with a blank or continues a
# word, so nothing is lost, and a long run of blanks before a character that fails the
# match costs one pass, not one retry per way of splitting it between adjacent blanks.
_BL = r"[ \t\r\f\v]*+"  # the grammar's BLANK
_NAME = r"[A-Za-z][A-Za-z0-9]*+(?:_[A-Za-z0-9]++)*+(?![A-Za-z0-9_])"  # a whole NAME token
_SWIZZLE = r"\.[A-Za-z]*+"
# An operand: sign, register word, optional [...] and swizzle; the groups are positions.
_OPERAND_BODY = (rf"(?P<sign>[-!])?{_BL}(?P<word>{_NAME})"
                 rf"(?:{_BL}\[(?P<address>[^\[\]]*+)\])?(?:{_BL}(?P<swizzle>{_SWIZZLE}))?")
# An operand and the comma after it (or the end); group 'op' is the operand's span.
_OPERAND = re.compile(rf"{_BL}(?P<op>{_OPERAND_BODY}){_BL}(?:,|\Z)")
_BODY = re.compile(_OPERAND_BODY)
_TERM = re.compile(rf"{_BL}(?:(?P<number>[0-9]+)|(?P<word>{_NAME})(?:{_BL}"
                   rf"(?P<swizzle>{_SWIZZLE}))?){_BL}(?P<plus>\+)?")
# A statement's head: '+' (co-issue) or a '(...)' guard, then the instruction word.
_HEAD = re.compile(rf"{_BL}(?:(?P<plus>\+){_BL}|(?P<open>\(){_BL}(?P<guard>{_OPERAND_BODY})"
                   rf"{_BL}\){_BL})?(?P<mnemonic>{_NAME}){_BL}")
# A whole instruction line in one match: the head, then up to five operands (texldd's
# count; more is an operand-count error, Lark's to report), each a group o1 ... o5.
_OP = rf"[-!]?{_BL}{_NAME}(?:{_BL}\[[^\[\]]*+\])?(?:{_BL}{_SWIZZLE})?"
_OPERAND_GROUPS = ("o1", "o2", "o3", "o4", "o5")
_LINE = re.compile(
    rf"{_BL}(?:(?P<plus>\+){_BL}|(?P<open>\(){_BL}(?P<guard>{_OP}){_BL}\){_BL})?"
    rf"(?P<mnemonic>{_NAME}){_BL}(?:(?P<o1>{_OP})(?:{_BL},{_BL}(?P<o2>{_OP})"
    rf"(?:{_BL},{_BL}(?P<o3>{_OP})(?:{_BL},{_BL}(?P<o4>{_OP})"
    rf"(?:{_BL},{_BL}(?P<o5>{_OP}))?)?)?)?{_BL})?\Z")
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
_KEPT = 4096  # operand texts and words kept (a program repeats them: r0, c1.x, mov)

_Destination = tuple[Register, WriteMask, RelativeAddress | None]
_Source = tuple[Register, Swizzle, bool, RelativeAddress | None, SourceModifier]


def forget_operands() -> None:
    """Empty the memo of operand texts (benchmarks time the parse of never-seen text; the
    word memos stay, as names.py's do)."""
    for memo in (_destination, _source, _predicate):
        memo.cache_clear()


def version_line(code: str, start: int, end: int,
                 supported: tuple[str, ...]) -> tuple[str, int] | None:
    """``(profile name, end of the version word)`` of a line holding a supported version
    word alone; None for anything else (the Lark path reads it and reports)."""
    match = _VERSION.match(code, start, end)
    if match is None:
        return None
    name = match.group("version").lower().replace(".", "_")
    return (name, match.end("version")) if name in supported else None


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
        code, source = self.code, self.source
        line = _LINE.match(code, start, end)
        if line is None or line.group("mnemonic").lower() in _DEF_KINDS:
            return self._definition(start, end)
        word = line.group("mnemonic")
        meaning = _meaning(word, self.profile)
        if meaning is None:
            return None
        word_start, word_end = line.span("mnemonic")
        plus, guard = line.group("plus", "guard")
        operands = []  # (text, start, end) of each
        for name, text in zip(_OPERAND_GROUPS, line.group(*_OPERAND_GROUPS)):
            if text is None:
                break
            operands.append((text, *line.span(name)))
        last = operands[-1][2] if operands else word_end
        span = _span(source, word_start, last)
        if meaning.declaration is not None:
            if len(operands) != 1 or plus or guard:
                return None
            dst = self._dst(*operands[0])
            if dst is None:
                return None
            suffix = meaning.declaration
            return Declaration(dst, suffix.usage, suffix.usage_index, suffix.sampler_type,
                               suffix.partial, suffix.centroid, span)
        has_dst = meaning.has_dst
        if len(operands) != has_dst + meaning.sources:
            return None
        dst = None
        if has_dst:
            dst = self._dst(*operands[0])
            if dst is None:
                return None
        srcs = []
        sm1, sm3 = self.sm1, self.sm3
        for text, op_start, op_end in operands[has_dst:]:
            read = _source(text, sm1, sm3)
            if read is None:
                return None
            register, swizzle, negate, relative, modifier = read
            srcs.append(_src(register, swizzle, negate, relative,
                             _span(source, op_start, op_end), modifier))
        coissue, predicate = False, None
        if plus:
            if not self.ps1:
                return None
            coissue, span = True, _span(source, line.start("plus"), last)
        elif guard:
            guarded = _predicate(guard, sm3)
            if guarded is None:
                return None
            predicate = Predicate(guarded[0], guarded[1], guarded[2],
                                  Span(source, *line.span("guard")))
            span = Span(source, line.start("open"), last)
        return _instruction(meaning, dst, tuple(srcs), span,
                            _span(source, word_start, word_end), coissue, predicate)

    def _dst(self, text: str, start: int, end: int) -> Dst | None:
        read = _destination(text, self.sm3)
        if read is None:
            return None
        return _dst(read[0], read[1], _span(self.source, start, end), read[2])

    def _definition(self, start: int, end: int) -> Definition | None:
        """A def/defi/defb line (None for any other line _LINE did not take)."""
        code = self.code
        head = _HEAD.match(code, start, end)
        if head is None or head.group("plus") or head.group("guard"):
            return None  # 'def' after '+' or '(p0)' is a NAME to the grammar, not DEF
        kind = _DEF_KINDS.get(head.group("mnemonic").lower())
        if kind is None:
            return None
        word_start, at = head.start("mnemonic"), head.end()
        target = _OPERAND.match(code, at, end)
        if target is None or code[target.end() - 1] != ",":
            return None
        dst = _destination(target.group("op"), self.sm3)
        if dst is None or not dst[1].is_full:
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
        return Definition(kind, dst[0], tuple(values), Span(self.source, word_start, last))


# -- words and operands (builder's _dst, _src, _register, as their happy paths): each a
# pure function of its text and the model's flags, kept; None where the builder would
# refuse or the text is not certain -------------------------------------------------------
@lru_cache(maxsize=_KEPT)
def _meaning(word: str, profile: Profile) -> Mnemonic | None:
    try:
        meaning = mnemonic_meaning(word, profile)
    except WordProblem:
        return None
    return None if meaning.foreign else meaning


@lru_cache(maxsize=_KEPT)
def _register_name(word: str, sm3: bool) -> RegisterName | None:
    try:
        return register_name(word, sm3)
    except WordProblem:
        return None


@lru_cache(maxsize=_KEPT)
def _destination(text: str, sm3: bool) -> _Destination | None:
    match = _BODY.fullmatch(text)
    assert match is not None  # the text is an 'op' group of _OPERAND
    sign, word, address, letters = match.group("sign", "word", "address", "swizzle")
    if sign is not None or address is not None and not sm3:
        return None
    name = _register_name(word, sm3)
    if name is None or name.absolute:
        return None
    register = _register(name, address, sm3)
    mask = FULL_MASK if letters is None else _mask(letters[1:])
    if register is None or mask is None:
        return None
    return register[0], mask, register[1]


@lru_cache(maxsize=_KEPT)
def _source(text: str, sm1: bool, sm3: bool) -> _Source | None:
    match = _BODY.fullmatch(text)
    assert match is not None  # the text is an 'op' group of _OPERAND
    sign, word, address, letters = match.group("sign", "word", "address", "swizzle")
    modifier = None
    if sm1 and "_" in word:  # r0_bx2 (builder._source_suffix)
        head, _, tail = word.partition("_")
        modifier = SOURCE_SUFFIXES.get(tail.lower())
        if modifier is not None:
            word = head
    name = _register_name(word, sm3)
    if name is None:
        return None
    read = _register(name, address, sm3)
    if read is None:
        return None
    register, relative = read
    if modifier is None:
        modifier = SourceModifier.ABS if sm3 and name.absolute else SourceModifier.NONE
    if sign is not None and (sign == "!") != (register.file in _BOOLEAN_FILES):
        return None  # '!' negates b# and p0 only, '-' everything else
    swizzle = IDENTITY if letters is None else _swizzle(letters[1:])
    if swizzle is None:
        return None
    return register, swizzle, sign is not None, relative, modifier


@lru_cache(maxsize=256)
def _predicate(text: str, sm3: bool) -> tuple[Register, Swizzle, bool] | None:
    """A guard ``p0``, ``!p0.x`` (2_x and SM3)."""
    match = _BODY.fullmatch(text)
    assert match is not None  # the text is the 'guard' group of _HEAD
    sign, word, address, letters = match.group("sign", "word", "address", "swizzle")
    if not sm3 or sign == "-" or address is not None:
        return None
    name = _register_name(word, sm3)
    if name is None or name.index is None or name.file is not RegisterFile.PREDICATE:
        return None
    swizzle = IDENTITY if letters is None else _swizzle(letters[1:])
    if swizzle is None:
        return None
    return Register(name.file, name.index), swizzle, sign is not None


def _register(name: RegisterName, address: str | None,
              sm3: bool) -> tuple[Register, RelativeAddress | None] | None:
    """The register and its relative address (``address``: the text inside [...])."""
    if address is None:
        return None if name.index is None else (Register(name.file, name.index), None)
    indexed = _SM3_INDEXED if sm3 else (RegisterFile.CONST,)
    if name.index is None and name.file not in indexed:
        return None
    index, relative, at = name.index or 0, None, 0
    while True:
        term = _TERM.match(address, at)
        if term is None:
            return None
        number = term.group("number")
        if number is not None:
            value = integer_value(number)
            if value is None:
                return None
            index += value
        elif relative is not None:
            return None  # one address register
        else:
            relative = _address(term.group("word"), term.group("swizzle"), sm3)
            if relative is None:
                return None
        at = term.end()
        if term.group("plus") is None:
            break
    if at != len(address) or index >= ANY_INDEX_LIMIT:
        return None
    return Register(name.file, index), relative


def _address(word: str, letters: str | None, sm3: bool) -> RelativeAddress | None:
    name = _register_name(word, sm3)
    if name is None:
        return None
    if name.file is RegisterFile.LOOP:
        return RelativeAddress(Register(RegisterFile.LOOP)) if letters is None else None
    if name.file is not RegisterFile.ADDR or name.index is None:
        return None
    swizzle = IDENTITY if letters is None else _swizzle(letters[1:])
    return None if swizzle is None else RelativeAddress(Register(RegisterFile.ADDR, name.index),
                                                        swizzle)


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


# -- building the nodes ---------------------------------------------------------------------
# A statement line makes a dozen frozen-dataclass nodes, and their generated __init__ sets
# each field through object.__setattr__: most of a line's reading time.  The four nodes of
# every instruction are built here field by field into the instance dict instead (what that
# __init__ leaves behind), as long as their fields are the ones named below and none has a
# __post_init__ or __slots__ (checked once, here; else the constructors are called).
_FIELDS = {Span: ("source", "start", "end"),
           Src: ("register", "swizzle", "negate", "relative", "span", "modifier"),
           Dst: ("register", "mask", "span", "relative"),
           Instruction: ("opcode", "dst", "srcs", "saturate", "partial", "centroid", "span",
                         "opcode_span", "shift", "coissue", "predicate", "comparison")}
_DIRECT = all(tuple(f.name for f in dataclasses.fields(cls)) == names
              and not hasattr(cls, "__post_init__") and "__slots__" not in vars(cls)
              for cls, names in _FIELDS.items())
_new = object.__new__


def _span(source: SourceFile, start: int, end: int) -> Span:
    if not _DIRECT:
        return Span(source, start, end)
    node = _new(Span)
    fields = node.__dict__
    fields["source"] = source
    fields["start"] = start
    fields["end"] = end
    return node


def _src(register: Register, swizzle: Swizzle, negate: bool, relative: RelativeAddress | None,
         span: Span, modifier: SourceModifier) -> Src:
    if not _DIRECT:
        return Src(register, swizzle, negate, relative, span, modifier)
    node = _new(Src)
    fields = node.__dict__
    fields["register"] = register
    fields["swizzle"] = swizzle
    fields["negate"] = negate
    fields["relative"] = relative
    fields["span"] = span
    fields["modifier"] = modifier
    return node


def _dst(register: Register, mask: WriteMask, span: Span,
         relative: RelativeAddress | None) -> Dst:
    if not _DIRECT:
        return Dst(register, mask, span, relative)
    node = _new(Dst)
    fields = node.__dict__
    fields["register"] = register
    fields["mask"] = mask
    fields["span"] = span
    fields["relative"] = relative
    return node


def _instruction(meaning: Mnemonic, dst: Dst | None, srcs: tuple[Src, ...], span: Span,
                 opcode_span: Span, coissue: bool, predicate: Predicate | None) -> Instruction:
    assert meaning.opcode is not None  # every word but dcl names an opcode
    if not _DIRECT:
        return Instruction(meaning.opcode, dst, srcs, meaning.saturate, meaning.partial,
                           meaning.centroid, span, opcode_span, meaning.shift, coissue,
                           predicate, meaning.comparison)
    node = _new(Instruction)
    fields = node.__dict__
    fields["opcode"] = meaning.opcode
    fields["dst"] = dst
    fields["srcs"] = srcs
    fields["saturate"] = meaning.saturate
    fields["partial"] = meaning.partial
    fields["centroid"] = meaning.centroid
    fields["span"] = span
    fields["opcode_span"] = opcode_span
    fields["shift"] = meaning.shift
    fields["coissue"] = coissue
    fields["predicate"] = predicate
    fields["comparison"] = meaning.comparison
    return node
