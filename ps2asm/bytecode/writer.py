"""IR program → Direct3D 9 bytecode DWORDs, as Microsoft's and Wine's assemblers write them.

The instruction token carries the D3DSIO number from the instruction table (``info.token``,
``token_controls`` for texldp/texldb, the comparison for if_comp/break_comp/setp_comp), and
from shader model 2 on the count of DWORDs that follow.  A predicated instruction writes its
predicate right after the destination; texkill's operand is a destination parameter; SM2+
relative addressing adds an address token after the source (vs_1_1's a0.x is implied).
"""
from __future__ import annotations

from collections.abc import Sequence

from ..ir import (
    Declaration,
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Predicate,
    Profile,
    Program,
    RegisterFile,
    RelativeAddress,
    Role,
    Src,
    Usage,
    float32_bits,
)
from ..ir.nodes import SRCMOD_NOT
from ..ir.opcodes import STATEMENT_TOKENS
from . import tokens as T

# comment blocks to write before the statement at each index (len(statements): before end)
CommentBlocks = Sequence[tuple[int, Sequence[int]]]


def encode_program(program: Program, comments: CommentBlocks = ()) -> list[int]:
    """The DWORDs of ``program``: version token, statements, end token.  ``comments`` are
    (statement index, comment DWORDs without their comment token) pairs.  ValueError for a
    program the token format cannot hold (a register number over 2047)."""
    profile = program.profile
    out = [profile.version_token]
    by_index: dict[int, list[Sequence[int]]] = {}
    for index, block in comments:
        by_index.setdefault(index, []).append(block)
    for i, stmt in enumerate(program.statements):
        for block in by_index.pop(i, ()):
            out += comment_dwords(block)
        out += encode_statement(stmt, profile)
    for index in sorted(by_index):
        for block in by_index[index]:
            out += comment_dwords(block)
    out.append(T.END_TOKEN)
    return out


def comment_dwords(block: Sequence[int]) -> list[int]:
    if len(block) > T.COMMENT_SIZE_MASK:
        raise ValueError(f"a comment block holds at most {T.COMMENT_SIZE_MASK} DWORDs")
    return [T.COMMENT_OPCODE | len(block) << T.COMMENT_SIZE_SHIFT, *block]


def to_bytes(dwords: Sequence[int]) -> bytes:
    return b"".join((d & 0xFFFFFFFF).to_bytes(4, "little") for d in dwords)


def encode_statement(stmt: Declaration | Definition | Instruction, profile: Profile) -> list[int]:
    if isinstance(stmt, Instruction):
        return _instruction(stmt, profile)
    if isinstance(stmt, Declaration):
        return _with_token(STATEMENT_TOKENS["dcl"], 0, [_usage(stmt), _dcl_dst(stmt)], profile)
    return _with_token(STATEMENT_TOKENS[stmt.kind.value], 0, _definition(stmt), profile)


def _with_token(opcode: int, controls: int, params: list[int], profile: Profile,
                flags: int = 0) -> list[int]:
    token = opcode | controls << T.CONTROLS_SHIFT | flags
    if profile.major >= 2:
        if len(params) > T.LENGTH_MASK:
            raise ValueError(f"an instruction holds at most {T.LENGTH_MASK} parameter DWORDs")
        token |= len(params) << T.LENGTH_SHIFT
    return [token, *params]


def _instruction(ins: Instruction, profile: Profile) -> list[int]:
    info = ins.info
    if info.token == T.PHASE_TOKEN:
        return [T.PHASE_TOKEN]
    controls = info.token_controls
    if ins.comparison is not None:
        controls = ins.comparison.token
    params: list[int] = []
    if ins.dst is not None:
        params += _dst(ins.dst, ins.saturate, ins.partial, ins.centroid, ins.shift, profile)
    if ins.predicate is not None:
        params.append(_predicate(ins.predicate))
    roles = info.roles_in(profile)
    for i, src in enumerate(ins.srcs):
        if i < len(roles) and roles[i] is Role.KILL:
            # texkill's operand is written as a destination parameter (all four components)
            if not src.swizzle.is_identity or src.negate or src.relative is not None:
                raise ValueError("texkill's operand takes no swizzle or modifier in bytecode")
            # (texkill_pp: the instruction's modifiers are that parameter's)
            params += _dst(Dst(src.register), ins.saturate, ins.partial, ins.centroid,
                           ins.shift, profile)
        else:
            params += _src(src, profile)
    flags = (T.PREDICATED_BIT if ins.predicate is not None else 0) | (
        T.COISSUE_BIT if ins.coissue else 0)
    return _with_token(info.token, controls, params, profile, flags)


def _dst(dst: Dst, saturate: bool, partial: bool, centroid: bool, shift: int,
         profile: Profile) -> list[int]:
    modifiers = (T.SATURATE if saturate else 0) | (T.PARTIAL if partial else 0) | (
        T.CENTROID if centroid else 0)
    token = (T.register_bits(dst.register) | dst.mask.bits << T.MASK_SHIFT
             | modifiers << T.RESULT_SHIFT | (shift & 0xF) << T.DST_SHIFT_SHIFT)
    # o[a0.x + n] (vs_3_0): Dst.relative where the IR has it (the SM3 front end adds it)
    relative = getattr(dst, "relative", None)
    if relative is None:
        return [token]
    return [token | T.RELATIVE_BIT, _address(relative)]


def _swizzle_bits(components: Sequence[int]) -> int:
    return sum(c << (2 * i) for i, c in enumerate(components)) << T.SWIZZLE_SHIFT


def _src(src: Src, profile: Profile) -> list[int]:
    if src.negate and src.register.file in (RegisterFile.CONST_BOOL, RegisterFile.PREDICATE):
        modifier = SRCMOD_NOT
    else:
        modifier = src.modifier.token(src.negate)
    token = (T.register_bits(src.register) | _swizzle_bits(src.swizzle.components)
             | modifier << T.SRCMOD_SHIFT)
    if src.relative is None:
        return [token]
    token |= T.RELATIVE_BIT
    if profile.major < 2:
        return [token]  # vs_1_1: the address register a0.x is implied
    return [token, _address(src.relative)]


def _address(relative: RelativeAddress) -> int:
    return T.register_bits(relative.register) | _swizzle_bits(relative.swizzle.components)


def _predicate(pred: Predicate) -> int:
    return (T.register_bits(pred.register) | _swizzle_bits(pred.swizzle.components)
            | (SRCMOD_NOT if pred.negate else 0) << T.SRCMOD_SHIFT)


def _usage(dcl: Declaration) -> int:
    token = T.PARAM_BIT
    if dcl.sampler_type is not None:
        token |= T.SAMPLER_TYPES[dcl.sampler_type.value] << T.SAMPLER_TYPE_SHIFT
    if dcl.usage is not None:
        token |= list(Usage).index(dcl.usage) | dcl.usage_index << T.USAGE_INDEX_SHIFT
    return token


def _dcl_dst(dcl: Declaration) -> int:
    modifiers = (T.PARTIAL if dcl.partial else 0) | (T.CENTROID if dcl.centroid else 0)
    return (T.register_bits(dcl.register) | dcl.dst.mask.bits << T.MASK_SHIFT
            | modifiers << T.RESULT_SHIFT)


def _definition(d: Definition) -> list[int]:
    dst = T.register_bits(d.register) | 0xF << T.MASK_SHIFT
    if d.kind is DefinitionKind.FLOAT:
        return [dst, *(float32_bits(v) for v in d.values)]
    if d.kind is DefinitionKind.INT:
        return [dst, *(int(v) & 0xFFFFFFFF for v in d.values)]
    return [dst, *(1 if v else 0 for v in d.values)]
