"""Setup statements: statement order, dcl forms (§2.2, §3.2) and def/defi/defb (§4).

Decisions on unconfirmed points: a write mask on a vs input dcl is accepted (Wine's grammar
takes one); ``dcl_centroid`` is accepted on ps ``t#`` only; declaring the same register twice
is an error for every register, not only samplers.
"""
from __future__ import annotations

import numbers
from collections.abc import Sequence

from ..ir import (
    Declaration,
    Definition,
    DefinitionKind,
    Instruction,
    Profile,
    Register,
    RegisterFiles,
    Statement,
)
from . import registers as regs
from .operands import operand_span
from .rules import Reporter

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
_DEF_FILE = {DefinitionKind.FLOAT: R.CONST, DefinitionKind.INT: R.CONST_INT,
             DefinitionKind.BOOL: R.CONST_BOOL}


def check_order(statements: Sequence[Statement], rep: Reporter) -> None:
    seen_instruction = False
    for pos, stmt in enumerate(statements):
        if isinstance(stmt, Instruction):
            seen_instruction = True
        elif seen_instruction:
            what = "dcl" if isinstance(stmt, Declaration) else stmt.kind.value
            rep.report("statement-order", f"{what} must come before the first instruction",
                       stmt.span, stmt, pos)


def check_declaration(dcl: Declaration, pos: int, profile: Profile,
                      declared: dict[Register, Declaration], rep: Reporter) -> bool:
    """Report the faults of one dcl; True when it declares its register."""
    reg, span = dcl.register, operand_span(dcl.dst, dcl)
    head = dcl.span
    if profile.is_pixel:
        ok = _check_ps_declaration(dcl, pos, rep)
    else:
        ok = _check_vs_declaration(dcl, pos, rep)
    if not ok:
        return False
    if not 0 <= reg.index < regs.count(profile, reg.file):
        rep.report("register-index", f"{reg} is out of range: "
                   f"{regs.describe(profile, reg.file)}", span, dcl, pos)
        return False
    if reg in declared:
        rep.report("duplicate-declaration", f"{reg} is already declared", head or span, dcl, pos)
        return False
    return True


def _check_ps_declaration(dcl: Declaration, pos: int, rep: Reporter) -> bool:
    reg, span, head = dcl.register, operand_span(dcl.dst, dcl), dcl.span
    if reg.file not in (R.INPUT, R.TEXCOORD, R.SAMPLER):
        rep.report("declaration", f"ps_2_0 declares v#, t# and s# only, not {reg}", span, dcl, pos)
        return False
    if dcl.usage is not None:
        rep.report("declaration", "usage declarations (dcl_texcoord, ...) are ps_3_0 syntax; "
                   "ps_2_0 uses plain dcl", head, dcl, pos)
    if reg.file is R.SAMPLER:
        if dcl.sampler_type is None:
            rep.report("sampler-dimension", f"{reg} needs a dimension: dcl_2d, dcl_cube or "
                       f"dcl_volume", head, dcl, pos)
        if dcl.partial or dcl.centroid or not dcl.dst.mask.is_full:
            rep.report("declaration", "a sampler declaration takes no modifier or mask",
                       head, dcl, pos)
        return True
    if dcl.sampler_type is not None:
        rep.report("declaration", f"dcl_{dcl.sampler_type} declares samplers, not {reg}",
                   head, dcl, pos)
    if dcl.centroid and reg.file is not R.TEXCOORD:
        rep.report("centroid", "_centroid applies to t# declarations only", head, dcl, pos)
    if dcl.dst.mask.bits == 0:
        rep.report("write-mask", "the declaration mask must name a component", span, dcl, pos)
    return True


def _check_vs_declaration(dcl: Declaration, pos: int, rep: Reporter) -> bool:
    reg, span, head = dcl.register, operand_span(dcl.dst, dcl), dcl.span
    if reg.file is not R.INPUT:
        rep.report("declaration", f"vs_2_0 declares v# inputs only (outputs and samplers are "
                   f"vs_3_0), not {reg}", span, dcl, pos)
        return False
    if dcl.usage is None:
        rep.report("declaration", f"{reg} needs a usage: dcl_position, dcl_texcoord0, ...",
                   head, dcl, pos)
    elif not 0 <= dcl.usage_index <= 15:
        rep.report("declaration", f"usage index {dcl.usage_index} is out of range (0-15)",
                   head, dcl, pos)
    if dcl.sampler_type is not None:
        rep.report("declaration", "vs_2_0 has no samplers", head, dcl, pos)
    if dcl.partial:
        rep.report("partial-precision", "_pp is not allowed on a vs_2_0 declaration",
                   head, dcl, pos)
    if dcl.centroid:
        rep.report("centroid", "_centroid is not allowed on a vs_2_0 declaration",
                   head, dcl, pos)
    if dcl.dst.mask.bits == 0:
        rep.report("write-mask", "the declaration mask must name a component", span, dcl, pos)
    return True


def check_definition(d: Definition, pos: int, profile: Profile, rep: Reporter) -> bool:
    """Report the faults of one def*; True when it defines its register."""
    span = d.span
    want = _DEF_FILE[d.kind]
    if d.register.file is not want:
        rep.report("definition-register", f"{d.kind.value} defines {want.value}# registers, "
                   f"not {d.register}", span, d, pos)
        return False
    if profile.is_pixel and d.kind is DefinitionKind.INT:
        rep.report("definition-profile", "defi is a vs_2_0 statement", span, d, pos)
        return False
    if profile.is_pixel and d.kind is DefinitionKind.BOOL:
        rep.report("ps-defb", "defb is a vs_2_0 statement", span, d, pos)
    n = regs.count(profile, d.register.file) or regs.count(Profile.VS_2_0, d.register.file)
    if not 0 <= d.register.index < n:
        rep.report("register-index", f"{d.register} is out of range: "
                   f"{regs.describe(profile, d.register.file)}", span, d, pos)
        return False
    values = tuple(d.values)
    if d.kind is DefinitionKind.FLOAT:
        ok = len(values) == 4 and all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                                      for v in values)
        want_text = "4 numbers"
    elif d.kind is DefinitionKind.INT:
        ok = len(values) == 4 and all(isinstance(v, numbers.Integral) and
                                      not isinstance(v, bool) for v in values)
        want_text = "4 integers"
    else:
        ok = len(values) == 1 and isinstance(values[0], bool)
        want_text = "one boolean (true or false)"
    if not ok:
        rep.report("definition-values", f"{d.kind.value} takes {want_text}", span, d, pos)
    elif d.kind is DefinitionKind.INT:
        ok = _check_loop_ranges(d, pos, rep)
    return ok


# i# ranges of loop/rep (sm2-reference §6.4, from the D3D9 docs of loop-vs and rep-vs)
_LOOP_RANGES = (("count (x)", 0, 255), ("start (y)", 0, 255), ("step (z)", -128, 127))


def _check_loop_ranges(d: Definition, pos: int, rep: Reporter) -> bool:
    for value, (name, low, high) in zip(d.values, _LOOP_RANGES):
        if not low <= value <= high:
            rep.report("definition-range", f"the {name} of defi {d.register} must be "
                       f"{low}..{high}, got {value}", d.span, d, pos)
            return False
    return True
