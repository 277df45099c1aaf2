"""Direct3D 9 bytecode DWORDs → IR program, comment blocks kept.

Every model decodes from the tokens alone: the instruction table says, per profile, which
instruction a D3DSIO number is and what operands it has; from shader model 2 on the length
field must agree with them.  Bad bytecode (truncated, a wrong version token, a length that
overruns, an unknown opcode or register type) raises ShaderError located at the DWORD.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from ..diagnostics import Diagnostic, ShaderError
from ..ir import (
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
    Role,
    SamplerType,
    SourceModifier,
    Src,
    Statement,
    Swizzle,
    Usage,
    WriteMask,
    float32_from_bits,
)
from ..ir.nodes import SRCMOD_NOT
from ..ir.opcodes import INSTRUCTIONS, STATEMENT_TOKENS, opcode_for_token
from . import tokens as T
from .writer import encode_statement

R = RegisterFile


def _srcmod_numbers() -> dict[int, tuple[SourceModifier, bool]]:
    """D3DSPSM number → (modifier, negate), from ``SourceModifier.token``."""
    out = {}
    for modifier in SourceModifier:
        for negate in (False, True):
            try:
                out[modifier.token(negate)] = (modifier, negate)
            except ValueError:  # no negated form (comp, dz, dw)
                pass
    return out


_SRCMODS = _srcmod_numbers()
_SAMPLER_TYPES = {n: SamplerType(name) for name, n in T.SAMPLER_TYPES.items()}
_COMPARISONS = {c.token: c for c in Comparison}
_DEFINITIONS = {STATEMENT_TOKENS[k.value]: k for k in DefinitionKind}


@dataclass(frozen=True)
class Decoded:
    """A decoded shader: its program and its comment blocks (statement index, DWORDs)."""

    program: Program
    comments: tuple[tuple[int, tuple[int, ...]], ...] = ()


def dwords_from_bytes(data: bytes, filename: str = "<bytecode>") -> list[int]:
    if len(data) % 4:
        raise ShaderError(_diag(len(data) // 4, f"{len(data)} bytes is not a whole number of "
                                "DWORDs (the last one is cut short)", filename,
                                "bytecode-truncated"))
    return [int.from_bytes(data[i:i + 4], "little") for i in range(0, len(data), 4)]


def decode(dwords: Sequence[int], filename: str = "<bytecode>") -> Decoded:
    return _Reader(list(dwords), filename).read()


def _diag(at: int, message: str, filename: str, rule: str) -> Diagnostic:
    return Diagnostic(f"DWORD {at} (byte {4 * at}): {message}", None, rule, filename=filename,
                      echo=False)


class _Reader:
    def __init__(self, words: list[int], filename: str):
        self.words = words
        self.filename = filename
        self.at = 0

    def fail(self, message: str, rule: str = "bytecode", at: int | None = None) -> ShaderError:
        return ShaderError(_diag(self.at if at is None else at, message, self.filename, rule))

    def take(self, what: str, end: int | None = None) -> int:
        limit = len(self.words) if end is None else end
        if self.at >= limit:
            if end is not None and end < len(self.words):
                raise self.fail(f"the instruction's length ends before its {what}",
                                "bytecode-length")
            raise self.fail(f"the bytecode ends where its {what} should be",
                            "bytecode-truncated")
        word = self.words[self.at]
        self.at += 1
        return word

    def read(self) -> Decoded:
        if not self.words:
            raise self.fail("empty bytecode: no version token", "bytecode-version")
        try:
            profile = Profile.from_token(self.words[0])
        except ValueError as exc:
            raise self.fail(str(exc), "bytecode-version") from None
        self.profile = profile
        self.at = 1
        statements: list[Statement] = []
        comments: list[tuple[int, tuple[int, ...]]] = []
        while True:
            start = self.at
            token = self.take("end token")
            opcode = token & T.OPCODE_MASK
            if token == T.END_TOKEN:
                break
            if opcode == T.COMMENT_OPCODE:
                size = token >> T.COMMENT_SIZE_SHIFT & T.COMMENT_SIZE_MASK
                if self.at + size > len(self.words):
                    raise self.fail(f"a comment of {size} DWORDs overruns the bytecode "
                                    f"({len(self.words) - self.at} left)", "bytecode-length",
                                    start)
                comments.append((len(statements), tuple(self.words[self.at:self.at + size])))
                self.at += size
                continue
            statements.append(self.statement(token, start))
        if self.at != len(self.words):
            raise self.fail(f"{len(self.words) - self.at} DWORDs follow the end token",
                            "bytecode-trailing")
        return Decoded(Program(profile, tuple(statements)), tuple(comments))

    # -- statements ------------------------------------------------------------------------
    def statement(self, token: int, start: int) -> Statement:
        opcode = token & T.OPCODE_MASK
        controls = token >> T.CONTROLS_SHIFT & T.CONTROLS_MASK
        sized = self.profile.major >= 2
        end = start + 1 + (token >> T.LENGTH_SHIFT & T.LENGTH_MASK) if sized else None
        if end is not None and end > len(self.words):
            raise self.fail(f"the instruction's length ({end - start - 1} DWORDs) overruns "
                            f"the bytecode ({len(self.words) - start - 1} left)",
                            "bytecode-length", start)
        if token & ~T.INSTRUCTION_BITS:
            raise self.fail(f"instruction token 0x{token:08X} sets reserved bits", "bytecode",
                            start)
        if not sized and token >> T.LENGTH_SHIFT & T.LENGTH_MASK:
            raise self.fail(f"instruction token 0x{token:08X}: {self.profile} has no length "
                            "field", "bytecode", start)
        if opcode == T.PHASE_TOKEN and self.profile is Profile.PS_1_4:
            stmt: Statement = Instruction(Opcode.PHASE)
        elif opcode == STATEMENT_TOKENS["dcl"]:
            stmt = self.declaration(end)
        elif opcode in _DEFINITIONS:
            stmt = self.definition(_DEFINITIONS[opcode], end)
        else:
            stmt = self.instruction(token, opcode, controls, start, end)
        if not isinstance(stmt, Instruction) and token & (T.PREDICATED_BIT | T.COISSUE_BIT
                                                          | T.CONTROLS_MASK << T.CONTROLS_SHIFT):
            raise self.fail(f"token 0x{token:08X}: a {opcode_name(opcode)} takes no control, "
                            "predicate or co-issue bits", "bytecode", start)
        if end is not None and self.at != end:
            raise self.fail(f"the instruction's length says {end - start - 1} DWORDs, its "
                            f"operands take {self.at - start - 1}", "bytecode-length", start)
        self.check_canonical(stmt, start)
        return stmt

    def check_canonical(self, stmt: Statement, start: int) -> None:
        """The statement's DWORDs must be what it re-encodes to: any other bit (reserved
        fields, a usage on a pixel-shader t#, swizzle bits on a label) is not assembly."""
        got = self.words[start:self.at]
        try:
            expected = encode_statement(stmt, self.profile)
        except ValueError as exc:
            raise self.fail(f"this statement cannot be written back: {exc}", "bytecode",
                            start) from None
        for offset, (word, want) in enumerate(zip(got, expected)):
            if word != want:
                raise self.fail(f"0x{word:08X} sets bits that mean nothing here (the "
                                f"statement it decodes to writes 0x{want:08X})", "bytecode",
                                start + offset)
        if len(got) != len(expected):
            raise self.fail("the statement's DWORDs do not match its operands", "bytecode",
                            start)

    def declaration(self, end: int | None) -> Declaration:
        usage_at = self.at
        usage_token = self.take("declaration", end)
        dst_at = self.at
        dst_token = self.take("declared register", end)
        register = self.register(dst_token, dst_at)
        mask = WriteMask(dst_token >> T.MASK_SHIFT & 0xF)
        modifiers = dst_token >> T.RESULT_SHIFT & 0xF
        if dst_token & T.RELATIVE_BIT or modifiers & ~(T.PARTIAL | T.CENTROID) or (
                dst_token >> T.DST_SHIFT_SHIFT & 0xF):
            raise self.fail("a declared register takes no relative address, saturate or "
                            "shift", "bytecode", dst_at)
        sampler = None
        usage = None
        index = 0
        if register.file is R.SAMPLER:
            kind = usage_token >> T.SAMPLER_TYPE_SHIFT & T.SAMPLER_TYPE_MASK
            if kind not in _SAMPLER_TYPES:
                raise self.fail(f"sampler type {kind} is not 2d (2), cube (3) or volume (4)",
                                "bytecode", usage_at)
            sampler = _SAMPLER_TYPES[kind]
        elif self._has_usage(register):
            number = usage_token & T.USAGE_MASK
            if number >= len(Usage):
                raise self.fail(f"usage {number} is not a D3DDECLUSAGE", "bytecode", usage_at)
            usage = list(Usage)[number]
            index = usage_token >> T.USAGE_INDEX_SHIFT & T.USAGE_INDEX_MASK
        return Declaration(Dst(register, mask), usage, index, sampler,
                           bool(modifiers & T.PARTIAL), bool(modifiers & T.CENTROID))

    def _has_usage(self, register: Register) -> bool:
        """Whether assembly names a usage here: vertex inputs, vs_3_0 outputs, ps_3_0 v#."""
        if self.profile.is_vertex:
            return True
        return self.profile is Profile.PS_3_0 and register.file is R.INPUT

    def definition(self, kind: DefinitionKind, end: int | None) -> Definition:
        dst_at = self.at
        register = self.register(self.take("defined register", end), dst_at)
        count = 1 if kind is DefinitionKind.BOOL else 4
        raw = [self.take("defined value", end) for _ in range(count)]
        values: tuple[float, ...]
        if kind is DefinitionKind.FLOAT:
            values = tuple(float32_from_bits(w) for w in raw)
        elif kind is DefinitionKind.INT:
            values = tuple(w - (1 << 32) if w >> 31 else w for w in raw)
        else:
            if raw[0] not in (0, 1):
                raise self.fail(f"defb value {raw[0]} is not 0 or 1", "bytecode", self.at - 1)
            values = (bool(raw[0]),)
        return Definition(kind, register, values)

    def instruction(self, token: int, opcode: int, controls: int, start: int,
                    end: int | None) -> Instruction:
        op = opcode_for_token(opcode, self.profile, controls)
        if op is None:
            raise self.fail(f"opcode {opcode} (0x{opcode:04X}, controls {controls}) is not an "
                            f"instruction of {self.profile}", "bytecode-opcode", start)
        info = INSTRUCTIONS[op]
        comparison = None
        if info.compares:
            if controls not in _COMPARISONS:
                raise self.fail(f"comparison {controls} is not one of 1-6 (gt, eq, ge, lt, "
                                "ne, le)", "bytecode", start)
            comparison = _COMPARISONS[controls]
        elif controls != info.token_controls:
            raise self.fail(f"{op.value} takes no control bits {controls}", "bytecode", start)
        roles = info.roles_in(self.profile)
        dst = None
        saturate = partial = centroid = False
        shift = 0
        if info.has_dst:
            dst, saturate, partial, centroid, shift = self.dst(end)
        predicate = None
        if token & T.PREDICATED_BIT:
            at = self.at
            word = self.take("predicate", end)
            register = self.register(word, at)
            modifier = word >> T.SRCMOD_SHIFT & 0xF
            if register.file is not R.PREDICATE or modifier not in (0, SRCMOD_NOT) or (
                    word & T.RELATIVE_BIT):
                raise self.fail("the predicate must be p0 or !p0", "bytecode", at)
            predicate = Predicate(register, self.swizzle(word), modifier == SRCMOD_NOT)
        srcs = []
        for role in roles:
            if role is Role.KILL:
                kill, saturate, partial, centroid, shift = self.dst(end)
                if not kill.mask.is_full:
                    raise self.fail("texkill with a write mask other than xyzw cannot be "
                                    "written as assembly", "bytecode", self.at - 1)
                srcs.append(Src(kill.register))
            else:
                srcs.append(self.src(end))
        return Instruction(op, dst, tuple(srcs), saturate, partial, centroid, shift=shift,
                           coissue=bool(token & T.COISSUE_BIT), predicate=predicate,
                           comparison=comparison)

    # -- parameters ------------------------------------------------------------------------
    def register(self, word: int, at: int) -> Register:
        if not word & T.PARAM_BIT:
            raise self.fail(f"0x{word:08X} is not a parameter token (bit 31 is clear)",
                            "bytecode", at)
        kind = T.token_register_type(word)
        register = T.register_of(kind, word & T.NUMBER_MASK, self.profile)
        if register is None:
            raise self.fail(f"register type {kind} (number {word & T.NUMBER_MASK}) is not a "
                            f"register of {self.profile}", "bytecode-register", at)
        return register

    def dst(self, end: int | None) -> tuple[Dst, bool, bool, bool, int]:
        at = self.at
        word = self.take("destination", end)
        register = self.register(word, at)
        modifiers = word >> T.RESULT_SHIFT & 0xF
        if modifiers & 8:
            raise self.fail(f"result modifier bits 0x{modifiers:X} are not saturate, pp or "
                            "centroid", "bytecode", at)
        shift = word >> T.DST_SHIFT_SHIFT & 0xF
        shift = shift - 16 if shift & 8 else shift
        dst = Dst(register, WriteMask(word >> T.MASK_SHIFT & 0xF))
        if word & T.RELATIVE_BIT:
            relative = self.address(end) if self.profile.major >= 2 else RelativeAddress(
                Register(R.ADDR, 0), Swizzle.replicate(0))
            if "relative" not in Dst.__dataclass_fields__:
                raise self.fail("relative addressing of a destination is not in the IR yet",
                                "bytecode-unsupported", at)
            changes: dict[str, Any] = {"relative": relative}  # a field the SM3 front end adds
            dst = replace(dst, **changes)
        return (dst, bool(modifiers & T.SATURATE), bool(modifiers & T.PARTIAL),
                bool(modifiers & T.CENTROID), shift)

    def swizzle(self, word: int) -> Swizzle:
        bits = word >> T.SWIZZLE_SHIFT & 0xFF
        return Swizzle(tuple(bits >> (2 * i) & 3 for i in range(4)))  # type: ignore[arg-type]

    def src(self, end: int | None) -> Src:
        at = self.at
        word = self.take("source", end)
        register = self.register(word, at)
        number = word >> T.SRCMOD_SHIFT & 0xF
        if number == SRCMOD_NOT:
            if register.file not in (R.CONST_BOOL, R.PREDICATE):
                raise self.fail("'!' (D3DSPSM_NOT) applies to b# and p0 only", "bytecode", at)
            modifier, negate = SourceModifier.NONE, True
        elif number in _SRCMODS:
            modifier, negate = _SRCMODS[number]
        else:
            raise self.fail(f"source modifier {number} is not a D3DSPSM value", "bytecode", at)
        relative = None
        if word & T.RELATIVE_BIT:
            relative = self.address(end) if self.profile.major >= 2 else RelativeAddress(
                Register(R.ADDR, 0), Swizzle.replicate(0))
        return Src(register, self.swizzle(word), negate, relative, modifier=modifier)

    def address(self, end: int | None) -> RelativeAddress:
        at = self.at
        word = self.take("relative address", end)
        register = self.register(word, at)
        if register.file not in (R.ADDR, R.LOOP):
            raise self.fail(f"a relative address uses a0 or aL, not {register}", "bytecode", at)
        return RelativeAddress(register, self.swizzle(word))


def opcode_name(opcode: int) -> str:
    for name, number in STATEMENT_TOKENS.items():
        if number == opcode:
            return name
    return f"opcode {opcode}"
