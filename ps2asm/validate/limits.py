"""Instruction-slot limits (§6.1, §7) and the ps_2_0 dependent-read order (§6.3).

Dependent reads: each temp carries a level, 0 for values made by arithmetic on inputs and
constants, n+1 for the result of an n-th-order texture read (kept conservatively per
register: a partial write keeps the higher level).  A lookup whose coordinate is a t# and
whose destination was never written is 0th order; otherwise its order is
max(1, level(coordinate), level(destination)).  Orders above 3 are errors.
"""
from __future__ import annotations

from collections.abc import Iterable

from ..ir import TEXTURE_LOOKUPS, Instruction, Kind, Profile, RegisterFiles, Roles
from .operands import op_span, operand_span
from .rules import Reporter

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
PS_ARITHMETIC_SLOTS = 64
PS_TEXTURE_SLOTS = 32
VS_SLOTS = 256
MAX_DEPENDENT_ORDER = 3


def count_slots(steps: Iterable[tuple[int, Instruction]], profile: Profile,
                rep: Reporter) -> tuple[int, int]:
    """(arithmetic, texture) slots; vs counts everything as arithmetic."""
    arith = tex = 0
    for pos, ins in steps:
        cost = ins.info.slots(profile) or 0
        if profile.is_pixel and ins.info.kind is Kind.TEXTURE:
            before, tex = tex, tex + cost
            if before <= PS_TEXTURE_SLOTS < tex:
                rep.report("slot-limit", f"more than {PS_TEXTURE_SLOTS} texture slots",
                           op_span(ins), ins, pos)
        else:
            before, arith = arith, arith + cost
            limit = PS_ARITHMETIC_SLOTS if profile.is_pixel else VS_SLOTS
            if before <= limit < arith:
                what = "arithmetic slots" if profile.is_pixel else "instruction slots"
                rep.report("slot-limit", f"more than {limit} {what} (this instruction costs "
                           f"{cost})", op_span(ins), ins, pos)
    return arith, tex


def dependent_read_depth(steps: Iterable[tuple[int, Instruction]], rep: Reporter) -> int:
    level: dict[int, int] = {}
    written: set[int] = set()
    deepest = 0
    for pos, ins in steps:
        dst = ins.dst
        if ins.opcode in TEXTURE_LOOKUPS and dst is not None and len(ins.srcs) == 2:
            coord = ins.srcs[0]
            dependent = coord.register.file is R.TEMP or dst.register.index in written
            order = 0
            if dependent:
                order = max(1, level.get(coord.register.index, 0)
                            if coord.register.file is R.TEMP else 0,
                            level.get(dst.register.index, 0))
            if order > MAX_DEPENDENT_ORDER:
                rep.report("dependent-read", f"this texture read is dependent to order "
                           f"{order}; ps_2_0 allows order {MAX_DEPENDENT_ORDER}",
                           operand_span(coord, ins), ins, pos)
            deepest = max(deepest, order)
            _write(level, written, dst, order + 1)
            continue
        if dst is None or dst.register.file is not R.TEMP:
            continue
        value = 0
        for src, role in zip(ins.srcs, ins.info.roles):
            if src.register.file is R.TEMP and role is not Roles.SCRATCH:
                rows = ins.info.matrix_rows if role is Roles.MATRIX else 1
                for k in range(rows):
                    value = max(value, level.get(src.register.index + k, 0))
        _write(level, written, dst, value)
    return deepest


def _write(level, written, dst, value: int) -> None:
    index = dst.register.index
    if dst.mask.is_full or index not in level:
        level[index] = value
    else:
        level[index] = max(level[index], value)
    written.add(index)
