"""The Lark tree → IR transformer: one method per grammar rule.

Operand-level rules (``operand``, ``register``, ``address``...) only gather what was written
(``Raw*`` records with their spans); the statement-level rules turn those into IR nodes,
because whether an operand is a destination or a source depends on the instruction table.
A statement with a problem records one diagnostic and becomes ``None``, so one parse reports
every bad statement.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import cache, lru_cache
from typing import Any, TypeVar

from lark import Token, Tree
from lark.tree import Meta

from ..diagnostics import Diagnostic, SourceFile, Span, plural
from ..ir import (
    IDENTITY,
    INSTRUCTIONS,
    Comparison,
    Declaration,
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Opcode,
    Predicate,
    Profile,
    Program,
    Register,
    RegisterFile,
    RelativeAddress,
    SourceModifier,
    Src,
    Swizzle,
    WriteMask,
)
from ..ir.nodes import MODIFIER_ALIASES, SHIFT_SUFFIXES
from ..ir.profiles import ENGINE_SUPPORT, SM2, SM3_2X
from .names import (
    DeclarationSuffix,
    RegisterName,
    WordPart,
    WordProblem,
    comparison_of,
    declaration_suffix,
    instruction_modifiers,
    is_version_word,
    opcode_of,
    register_name,
    split_mnemonic,
)
from .numbers import (
    float32_of_bits,
    float32_value,
    hex_bits,
    int32_of_bits,
    integer_value,
    is_hex_literal,
    is_integer_literal,
)

_SHIFTS = {suffix: value for value, suffix in SHIFT_SUFFIXES.items()}
# SM1 source-register suffixes (``r0_bx2``, ``t1_dz``; ``_db``/``_da`` are ps_1_4 aliases);
# which profile allows which is the validator's rule (validate/sm1.py)
SOURCE_SUFFIXES = {**{m.value: m for m in SourceModifier
                       if m not in (SourceModifier.NONE, SourceModifier.COMPLEMENT)},
                    **MODIFIER_ALIASES}
ANY_INDEX_LIMIT = 1 << 20  # folded c#[...] offsets beyond this are typos, not registers

Statement = Instruction | Declaration | Definition
_T = TypeVar("_T")


@cache  # a few hundred (opcode, profile) pairs; the table is fixed
def _available(opcode: Opcode, profile: Profile) -> bool:
    """Whether ``profile`` has the instruction (the table's answer, kept)."""
    return INSTRUCTIONS[opcode].available(profile)


def token_bounds(token: Token) -> tuple[int, int]:
    """``(start_pos, end_pos)`` of a token the lexer made (Lark types both Optional, for
    tokens built by hand; the lexer always sets them)."""
    assert token.start_pos is not None and token.end_pos is not None, token
    return token.start_pos, token.end_pos


class _Located(Exception):
    def __init__(self, diagnostic: Diagnostic):
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic


@dataclass(frozen=True)
class RawTerm:
    """One ``+``-separated term inside ``[...]``: an integer or an address register."""

    number: Token | None = None
    word: Token | None = None
    swizzle: Token | None = None


@dataclass(frozen=True)
class RawRegister:
    word: Token
    terms: tuple[RawTerm, ...] | None  # None: no brackets
    span: Span


@dataclass(frozen=True)
class RawOperand:
    register: RawRegister
    sign: Token | None  # '-' or '!'
    swizzle: Token | None
    span: Span
    complement: Token | None = None  # the '1' of ps_1_x '1 - r0'


@dataclass(frozen=True)
class RawValue:
    sign: Token | None
    token: Token  # NUMBER or NAME
    span: Span


class ProgramBuilder:
    """The callbacks take Lark's ``Meta`` and the rule's children, already transformed;
    a rule whose children mix tokens and built records takes ``list[Any]``.

    ``transform`` walks the tree itself rather than through Lark's ``Transformer``, which
    wraps every callback anew at each node (most of the build time of a short program)."""

    def __init__(self, source: SourceFile) -> None:
        self.source = source
        self._rules: dict[str, Callable[[Meta, list[Any]], Any]] = {
            name: getattr(self, name) for name in _RULES}
        self.diagnostics: list[Diagnostic] = []
        self.base = 0  # offset of the parsed line in the source (parse.py parses line by line)
        self.profile: Profile | None = None  # set by parse.py once the version line is read

    @property
    def _sm1(self) -> bool:
        """Whether the program is vs_1_1 or ps_1_x (the SM1 statement forms apply)."""
        return self.profile is not None and self.profile.major == 1

    @property
    def _ps1(self) -> bool:
        return self._sm1 and self.profile is not None and self.profile.is_pixel

    @property
    def _sm3(self) -> bool:
        """Whether the program is a vs_2_x/ps_2_x/vs_3_0/ps_3_0 one (the SM3 syntax)."""
        return self.profile in SM3_2X

    def transform(self, tree: Tree[Token]) -> Any:
        """The record or IR node built from ``tree``, children first (a builder problem
        propagates as itself)."""
        children = [self.transform(c) if isinstance(c, Tree) else c for c in tree.children]
        return self._rules[tree.data](tree.meta, children)

    # -- helpers -----------------------------------------------------------------------
    def _span(self, meta: Meta) -> Span:
        return Span(self.source, self.base + meta.start_pos, self.base + meta.end_pos)

    def _tok(self, token: Token) -> Span:
        start, end = token_bounds(token)
        return Span(self.source, self.base + start, self.base + end)

    def _error(self, message: str, span: Span, rule: str) -> _Located:
        return _Located(Diagnostic(message, span, rule))

    def _word_error(self, token: Token, problem: WordProblem) -> _Located:
        if self._sm3:  # names.py words its messages for the SM2 profiles
            problem.message = problem.message.replace("vs_2_0 or ps_2_0", str(self.profile))
        token_start, token_end = token_bounds(token)
        start = self.base + token_start
        end = self.base + (token_end if problem.end is None else token_start + problem.end)
        return self._error(problem.message, Span(self.source, start + problem.start, end),
                           problem.rule)

    def _statement(self, build: Callable[[], _T]) -> _T | None:
        """Run a statement builder; a problem becomes a diagnostic and the statement None."""
        try:
            return build()
        except _Located as exc:
            self.diagnostics.append(exc.diagnostic)
            return None

    # -- program -----------------------------------------------------------------------
    def start(self, meta: Meta, children: list[Any]) -> Program:
        # children: the version's Profile, then each statement_line's statement or None
        profile = next(c for c in children if isinstance(c, Profile))
        statements = tuple(c for c in children
                           if isinstance(c, (Instruction, Declaration, Definition)))
        return Program(profile, statements, self._span(meta))

    def statement_line(self, meta: Meta, children: list[Statement | None]) -> Statement | None:
        """One statement (or None: a problem, already recorded, or a preprocessor line)."""
        return children[0] if children else None

    def version(self, meta: Meta, children: list[Token]) -> Profile:
        # parse.py has already refused every other profile with a located diagnostic.
        return Profile(str(children[0]).lower().replace(".", "_"))

    def preprocessor(self, meta: Meta, children: list[Token]) -> None:
        self.diagnostics.append(Diagnostic(
            "preprocessor directives are not supported (run a C preprocessor first)",
            self._span(meta), "preprocessor"))

    def coissued(self, meta: Meta, children: list[Any]) -> Statement | None:
        # children: the '+' token, then the built statement (or None)
        if self._ps1:
            # ps_1_x: '+' pairs this instruction with the one before (the validator checks
            # the pairing); a bad instruction has already recorded its diagnostic
            ins = children[1]
            if isinstance(ins, Declaration):
                self.diagnostics.append(Diagnostic(
                    "only an instruction can be co-issued ('+'), not a declaration",
                    self._span(meta), "coissue"))
                return None
            return None if ins is None else replace(ins, coissue=True, span=self._span(meta))
        what = self.profile.value if self.profile is not None else "vs_2_0 and ps_2_0"
        self.diagnostics.append(Diagnostic(
            f"co-issue ('+') exists only in ps_1_x; {what} runs one instruction at a time",
            self._tok(children[0]), "coissue"))
        return None

    def predicated(self, meta: Meta, children: list[Any]) -> Instruction | None:
        # children: the guard (a RawOperand, or what the grammar took for one), the statement
        if self._sm3:
            return self._statement(lambda: self._predicated(meta, children[0], children[1]))
        start = self.base + meta.start_pos
        end = children[0].span.end + 1 if isinstance(children[0], RawOperand) else start + 1
        self.diagnostics.append(Diagnostic(
            "predication ('(p0)') exists only in vs_2_x, ps_2_x and shader model 3",
            Span(self.source, start, end), "predication"))
        return None

    def _predicated(self, meta: Meta, guard: object,
                    ins: Instruction | Declaration | None) -> Instruction | None:
        """``(p0) add ...`` / ``(!p0.x) ...`` (2_x and SM3): the instruction with its guard."""
        if not isinstance(guard, RawOperand) or guard.complement is not None:
            raise self._error("a predicate is p0, !p0 or p0 with a swizzle",
                              Span(self.source, self.base + meta.start_pos,
                                   self.base + meta.start_pos + 1), "predication")
        if guard.sign is not None and str(guard.sign) != "!":
            raise self._error("a predicate is negated with '!', not '-'",
                              self._tok(guard.sign), "predication")
        if guard.register.terms is not None:
            raise self._error("a predicate cannot be indexed", guard.register.span,
                              "predication")
        register, _ = self._register(guard.register)
        if register.file is not RegisterFile.PREDICATE:
            raise self._error(f"an instruction is predicated on p0, not '{register}'",
                              guard.register.span, "predication")
        if ins is None:  # the instruction's own problem is already recorded
            return None
        if not isinstance(ins, Instruction):  # dcl: the builder made a Declaration
            raise self._error("only an instruction can be predicated, not a declaration",
                              self._span(meta), "predication")
        swizzle = self._letters(guard.swizzle, Swizzle.parse, "swizzle")
        predicate = Predicate(register, swizzle if swizzle is not None else IDENTITY,
                              guard.sign is not None, guard.span)
        return replace(ins, predicate=predicate, span=self._span(meta))

    # -- statements --------------------------------------------------------------------
    def instruction(self, meta: Meta, children: list[Any]) -> Instruction | Declaration | None:
        # children: the instruction word (a Token), then its RawOperands
        return self._statement(lambda: self._instruction(meta, children[0], children[1:]))

    def _instruction(self, meta: Meta, word: Token,
                     operands: list[RawOperand]) -> Instruction | Declaration:
        try:
            meaning = mnemonic_meaning(str(word), self.profile)
        except WordProblem as problem:
            raise self._word_error(word, problem) from None
        suffix = meaning.declaration
        if suffix is not None:
            self._check_count("dcl", operands, 1, meta, "(the register declared)")
            return Declaration(self._dst(operands[0]), suffix.usage, suffix.usage_index,
                               suffix.sampler_type, suffix.partial, suffix.centroid,
                               self._span(meta))
        opcode = meaning.opcode
        assert opcode is not None  # every word but dcl names an opcode
        if meaning.foreign:
            raise self._error(f"'{opcode.value}' is not an instruction of {self.profile} (it "
                              "belongs to another shader model)", self._tok(word),
                              "foreign-instruction")
        sources = meaning.sources
        what = (f"(a destination and {plural(sources, 'source')})"
                if meaning.has_dst and sources else "")
        self._check_count(opcode.value, operands, int(meaning.has_dst) + sources, meta, what)
        dst = self._dst(operands[0]) if meaning.has_dst else None
        srcs = tuple(self._src(op) for op in operands[int(meaning.has_dst):])
        return Instruction(opcode, dst, srcs, saturate=meaning.saturate,
                           partial=meaning.partial, centroid=meaning.centroid,
                           span=self._span(meta), opcode_span=self._tok(word),
                           shift=meaning.shift, comparison=meaning.comparison)

    def _check_count(self, name: str, operands: list[RawOperand], expected: int, meta: Meta,
                     roles: str) -> None:
        if len(operands) == expected:
            return
        span = self._span(meta)
        if len(operands) > expected:
            span = operands[expected].span.cover(operands[-1].span)
        roles = f" {roles}" if roles else ""
        raise self._error(f"'{name}' takes {plural(expected, 'operand')}{roles}, found "
                          f"{len(operands)}", span, "operand-count")

    def definition(self, meta: Meta, children: list[Any]) -> Definition | None:
        # children: the def/defi/defb keyword (a Token), the target RawOperand, RawValues
        return self._statement(lambda: self._definition(meta, children[0], children[1],
                                                        children[2:]))

    def _definition(self, meta: Meta, keyword: Token, target: RawOperand,
                    values: list[RawValue]) -> Definition:
        kind = DefinitionKind(str(keyword).lower())
        expected = 1 if kind is DefinitionKind.BOOL else 4
        if len(values) != expected:
            span = self._span(meta)
            if len(values) > expected:
                span = values[expected].span.cover(values[-1].span)
            raise self._error(f"'{kind.value}' takes a register and "
                              f"{plural(expected, 'value')}, found {len(values)}", span,
                              "operand-count")
        dst = self._dst(target)
        if not dst.mask.is_full:
            assert target.swizzle is not None  # a partial mask was written after a '.'
            raise self._error(f"'{kind.value}' defines a whole register: no write mask",
                              self._tok(target.swizzle), "write-mask")
        convert = {DefinitionKind.FLOAT: self._float_value, DefinitionKind.INT: self._int_value,
                   DefinitionKind.BOOL: self._bool_value}[kind]
        return Definition(kind, dst.register, tuple(convert(v) for v in values),
                          self._span(meta))

    def _float_value(self, value: RawValue) -> float:
        return self._value(float_value, value)

    def _int_value(self, value: RawValue) -> int:
        return self._value(int_value, value)

    def _bool_value(self, value: RawValue) -> bool:
        return self._value(bool_value, value)

    def _value(self, convert: Callable[[str, bool, bool], _T], value: RawValue) -> _T:
        try:
            return convert(str(value.token), value.token.type == "NUMBER",
                           value.sign is not None)
        except ValueProblem as problem:
            raise self._error(str(problem), value.span, "number") from None

    # -- operands ----------------------------------------------------------------------
    def _dst(self, op: RawOperand) -> Dst:
        if op.complement is not None or op.sign is not None:
            raise self._error("a destination takes no source modifier", op.span, "destination")
        if op.register.terms is not None and not self._sm3:
            raise self._error("a destination cannot be indexed or relatively addressed",
                              op.register.span, "destination")
        register, relative = self._register(op.register)
        if self._name(op.register.word).absolute:
            raise self._error("a destination takes no source modifier", op.span, "destination")
        mask = self._letters(op.swizzle, WriteMask.parse, "write-mask")
        return Dst(register, mask if mask is not None else WriteMask(), op.span, relative)

    def _src(self, op: RawOperand) -> Src:
        modifier = SourceModifier.NONE
        if op.complement is not None:
            if not self._ps1:
                raise self._error("the complement modifier '1 - r' exists only in ps_1_x",
                                  op.span, "foreign-modifier")
            if str(op.complement) != "1":
                raise self._error(f"the complement modifier is written '1 - r', not "
                                  f"'{op.complement} - r'", self._tok(op.complement),
                                  "source-modifier")
            modifier = SourceModifier.COMPLEMENT
        raw, suffix = self._source_suffix(op.register)
        if suffix is not None:
            if modifier is SourceModifier.COMPLEMENT:
                raise self._error("a source takes one modifier: '1 - r' and a suffix do not "
                                  "combine", op.span, "source-modifier")
            modifier = suffix
        register, relative = self._register(raw)
        negate = op.sign is not None
        if self._sm3 and self._name(raw.word).absolute:  # r0_abs (names.register_name)
            modifier = SourceModifier.ABS
        if op.sign is not None:
            # '!' negates a boolean: b#, and p0 (if p0 / callnz on a predicate)
            is_bool = register.file in (RegisterFile.CONST_BOOL, RegisterFile.PREDICATE)
            if str(op.sign) == "!" and not is_bool:
                raise self._error("'!' negates a boolean register (b#); use '-' here",
                                  self._tok(op.sign), "negate")
            if str(op.sign) == "-" and is_bool:
                raise self._error("a boolean register is negated with '!', not '-'",
                                  self._tok(op.sign), "negate")
        swizzle = self._letters(op.swizzle, Swizzle.parse, "swizzle")
        return Src(register, swizzle if swizzle is not None else IDENTITY, negate, relative,
                   op.span, modifier)

    def _source_suffix(self, raw: RawRegister) -> tuple[RawRegister, SourceModifier | None]:
        """SM1: split ``r0_bx2`` into the register and its modifier (a known suffix only;
        anything else is left for ``register_name`` to report)."""
        word = str(raw.word)
        if not self._sm1 or "_" not in word:
            return raw, None
        head, _, tail = word.partition("_")
        modifier = SOURCE_SUFFIXES.get(tail.lower())
        if modifier is None:
            return raw, None
        token = Token.new_borrow_pos("NAME", head, raw.word)
        token.end_pos = token_bounds(raw.word)[0] + len(head)
        return RawRegister(token, raw.terms, raw.span), modifier

    def _letters(self, token: Token | None, parse: Callable[[str], _T], rule: str) -> _T | None:
        if token is None:
            return None
        letters = str(token)[1:]
        if not letters:
            what = "swizzle" if rule == "swizzle" else "write mask"
            raise self._error(f"empty {what} after '.'", self._tok(token), rule)
        try:
            return parse(letters)
        except ValueError as exc:
            raise self._error(str(exc), self._tok(token), rule) from None

    def _name(self, token: Token) -> RegisterName:
        try:
            return register_name(str(token), self._sm3)
        except WordProblem as problem:
            raise self._word_error(token, problem) from None

    def _register(self, raw: RawRegister) -> tuple[Register, RelativeAddress | None]:
        name = self._name(raw.word)
        if raw.terms is None:
            if name.index is None:
                raise self._error(f"'{raw.word}' needs a register number",
                                  self._tok(raw.word), "register-index")
            return Register(name.file, name.index), None
        # SM3 indexes the input and output files too: v[aL + 2] (ps_3_0), o[a0.x] (vs_3_0)
        unnumbered = (RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.OUTPUT) \
            if self._sm3 else (RegisterFile.CONST,)
        if name.index is None and name.file not in unnumbered:
            only = ("the constant, input and output files may be written c[...], v[...], "
                    "o[...]") if self._sm3 else "the constant file may be written c[...]"
            raise self._error(f"'{raw.word}[...]' needs a register number; only {only}",
                              raw.span, "relative-address")
        index, address = name.index or 0, None
        for term in raw.terms:
            if term.number is not None:
                text = str(term.number)
                value = integer_value(text) if is_integer_literal(text) else None
                if value is None:
                    raise self._error(f"a relative-address offset is an integer, found '{text}'",
                                      self._tok(term.number), "relative-address")
                index += value
                continue
            word = term.word
            assert word is not None  # address_term makes a number term or a word term
            if address is not None:
                raise self._error("a relative address uses one address register",
                                  self._tok(word), "relative-address")
            address = self._address_register(word, term.swizzle)
        if index >= ANY_INDEX_LIMIT:
            raise self._error(f"register index {index} is too large", raw.span, "register-index")
        return Register(name.file, index), address

    def _address_register(self, word: Token, swizzle_token: Token | None) -> RelativeAddress:
        name = self._name(word)
        if name.file is RegisterFile.LOOP:
            if swizzle_token is not None:
                raise self._error("aL is a scalar register: it takes no swizzle",
                                  self._tok(swizzle_token), "relative-address")
            return RelativeAddress(Register(RegisterFile.LOOP))
        if name.file is not RegisterFile.ADDR or name.index is None:
            raise self._error(f"relative addressing uses a0 (a0.x to a0.w) or aL, not "
                              f"'{word}'", self._tok(word), "relative-address")
        swizzle = self._letters(swizzle_token, Swizzle.parse, "swizzle")
        return RelativeAddress(Register(RegisterFile.ADDR, name.index),
                               swizzle if swizzle is not None else IDENTITY)

    # -- operand-level rules: record what was written ----------------------------------
    def operand(self, meta: Meta, children: list[Any]) -> RawOperand:
        # children: an optional sign Token, the RawRegister, an optional swizzle Token
        sign = children[0] if isinstance(children[0], Token) else None
        register = children[1] if sign is not None else children[0]
        rest = children[2:] if sign is not None else children[1:]
        return RawOperand(register, sign, rest[0] if rest else None, self._span(meta))

    def complement(self, meta: Meta, children: list[Any]) -> RawOperand:
        # children: the '1' and '-' Tokens, the RawRegister, an optional swizzle Token
        number, _minus, register = children[:3]
        swizzle = children[3] if len(children) > 3 else None
        return RawOperand(register, None, swizzle, self._span(meta), complement=number)

    def register(self, meta: Meta, children: list[Any]) -> RawRegister:
        # children: the register word (a Token), then the address's terms if bracketed
        terms = tuple(children[1]) if len(children) > 1 else None
        return RawRegister(children[0], terms, self._span(meta))

    def address(self, meta: Meta, children: list[RawTerm]) -> tuple[RawTerm, ...]:
        return tuple(children)

    def address_term(self, meta: Meta, children: list[Token]) -> RawTerm:
        if children[0].type == "NUMBER":
            return RawTerm(number=children[0])
        return RawTerm(word=children[0], swizzle=children[1] if len(children) > 1 else None)

    def def_value(self, meta: Meta, children: list[Token]) -> RawValue:
        sign = children[0] if len(children) > 1 else None
        return RawValue(sign, children[-1], self._span(meta))


@dataclass(frozen=True)
class Mnemonic:
    """What an instruction word means in a profile (``mnemonic_meaning``)."""

    opcode: Opcode | None  # None for dcl
    declaration: DeclarationSuffix | None  # dcl's usage, sampler type and flags
    comparison: Comparison | None = None
    shift: int = 0
    saturate: bool = False
    partial: bool = False
    centroid: bool = False
    foreign: bool = False  # another shader model's instruction (refused at the whole word)
    has_dst: bool = False
    sources: int = 0  # the source operands it takes in the profile


@lru_cache(maxsize=4096)
def mnemonic_meaning(word: str, profile: Profile | None) -> Mnemonic:
    """The reading of an instruction word (``add_pp_sat``, ``dcl_texcoord1``, ``if_gt``) in
    ``profile``, for the builder and the fast line reader alike (kept: a pure function of
    its arguments; a ``WordProblem`` raises, and is not kept)."""
    base, written = split_mnemonic(word)
    parts: Sequence[WordPart] = written
    if is_version_word(word):
        raise WordProblem("the version line must be the first statement, and come "
                          "only once", "misplaced-version")
    if base.text == "dcl":
        return Mnemonic(None, declaration_suffix(parts))
    if base.text in ("def", "defi", "defb"):
        raise WordProblem(f"'{base.text}' takes no modifiers", "unknown-modifier",
                          base.end, len(word))
    opcode = opcode_of(base)
    comparison = comparison_of(base)
    if profile in SM2 and (comparison is not None or not any(
            _available(opcode, p) for p in SM2)):
        raise WordProblem(f"'{base.text}' is not an instruction of {profile} "
                          "(it belongs to another shader model)",
                          "foreign-instruction", base.start, base.end)
    ps1 = profile is not None and profile.major == 1 and profile.is_pixel
    shift, parts = _result_shift(parts) if ps1 else (0, parts)
    modifiers = instruction_modifiers(opcode.value, parts)
    info = INSTRUCTIONS[opcode]
    roles = info.roles if profile is None else info.roles_in(profile)
    return Mnemonic(opcode, None, comparison, shift, "sat" in modifiers, "pp" in modifiers,
                    "centroid" in modifiers, _foreign(opcode, profile), info.has_dst,
                    len(roles))


def _foreign(opcode: Opcode, profile: Profile | None) -> bool:
    """An instruction of another shader model (texm3x3vspec in ps_2_0, mova in vs_1_1) is
    refused by name; one of the same model but another version (cmp in ps_1_1) is the
    validator's ``instruction-profile``."""
    if profile is None or _available(opcode, profile):
        return False
    # the profiles this parser reads of the same major version (so SM2 keeps its reading)
    kin = [p for p in ENGINE_SUPPORT["parser"] if p.major == profile.major]
    return not any(_available(opcode, p) for p in kin)


def _result_shift(parts: Sequence[WordPart]) -> tuple[int, Sequence[WordPart]]:
    """ps_1_x: the result shift (``_x2`` ... ``_d8``, at most one) and the other parts."""
    shift, rest = 0, []
    for part in parts:
        value = _SHIFTS.get(part.text)
        if value is None:
            rest.append(part)
            continue
        if shift:
            raise WordProblem(f"one result shift per instruction: '_{part.text}' follows "
                              f"'_{SHIFT_SUFFIXES[shift]}'", "duplicate-modifier",
                              part.start - 1, part.end)
        shift = value
    return shift, rest


class ValueProblem(Exception):
    """A def/defi/defb value that is not one (the message; the caller locates it)."""


def float_value(text: str, number: bool, negative: bool) -> float:
    """A ``def`` value: ``text`` is a NUMBER token (``number``) or a NAME (inf, nan)."""
    if number and is_hex_literal(text):
        bits = hex_bits(text)
        if bits is None:
            raise ValueProblem(f"'{text}' has more than 32 bits")
        value = float32_of_bits(bits)  # float32 bits (preprocess.md)
    elif number:
        value = float32_value(text)
    elif text.lower() == "inf":
        value = math.inf
    elif text.lower() == "nan":
        return math.nan  # one canonical quiet NaN; a sign on it is dropped
    else:
        raise ValueProblem(f"'def' takes numbers, found '{text}'")
    return -value if negative else value


def int_value(text: str, number: bool, negative: bool) -> int:
    """A ``defi`` value: a decimal integer, or 32 bits in hex."""
    if number and is_hex_literal(text):
        bits = hex_bits(text)
        if bits is None:
            raise ValueProblem(f"'{text}' has more than 32 bits")
        value = int32_of_bits(bits)
        return -value if negative and value != -(2 ** 31) else value
    if not number or not is_integer_literal(text):
        raise ValueProblem(f"'defi' takes integers, found '{text}'")
    parsed = integer_value(text, negative=negative)
    if parsed is None:
        raise ValueProblem(f"'{text}' does not fit a 32-bit integer")
    return parsed


def bool_value(text: str, number: bool, negative: bool) -> bool:
    """A ``defb`` value: true or false, unsigned."""
    if negative or text.lower() not in ("true", "false"):
        raise ValueProblem(f"'defb' takes true or false, found '{text}'")
    return text.lower() == "true"


# the grammar's rules that reach the builder (tests/parser/test_parser_grammar_coverage.py)
_RULES = ("start", "statement_line", "version", "preprocessor", "coissued", "predicated",
          "instruction", "definition", "operand", "complement", "register", "address",
          "address_term", "def_value")
