"""The SM2 validator: ``validate(program, lenient=False) -> ProgramInfo``.

It checks the checklist of sm2-reference.md §10 for vs_2_0 and ps_2_0, reading instruction
facts from ``ps2asm.ir.opcodes`` only, and raises one ``ShaderError`` carrying every
violation it finds (each ``Diagnostic.rule`` is a name below, its span the operand at fault).

Rule names (``RULES`` holds a one-line description of each):

* statements: ``statement-order``, ``declaration``, ``duplicate-declaration``,
  ``sampler-dimension``, ``definition-register``, ``definition-values``,
  ``definition-profile``, ``definition-range``, ``ps-defb``
* operands: ``instruction-profile``, ``operand-count``, ``register-type``, ``register-index``,
  ``label-range``, ``undeclared-register``, ``input-component``, ``texture-coordinate-count``,
  ``destination-temp``, ``destination-aliases-source``, ``write-mask``, ``scalar-mask``,
  ``ps-swizzle``, ``replicate-swizzle``, ``no-swizzle``, ``source-modifier``
* modifiers: ``saturate``, ``vs-saturate``, ``output-saturate``, ``partial-precision``,
  ``centroid``
* per-instruction limits and operand pairs: ``read-port``, ``constant-read-port``,
  ``relative-addressing``, ``address-swizzle``, ``address-write``, ``sincos-constants``,
  ``sgn-scratch``
* data flow: ``uninitialized-temp``, ``uninitialized-address``, ``loop-counter-scope``
* outputs: ``missing-output``, ``render-target-write``, ``render-target-order``,
  ``depth-write``, ``texcoord-output-mask``, ``texcoord-output-order``, ``scalar-output-mask``
* counts: ``slot-limit``, ``dependent-read``
* flow control: ``flow-balance``, ``flow-straddle``, ``loop-nesting``, ``call-nesting``,
  ``flow-count``, ``label-duplicate``, ``label-placement``, ``label-undefined``,
  ``call-forward``, ``unreachable-code``

``lenient=True`` turns the violations of ``LENIENT_RULES`` (what Wine's assembler and drivers
accept beyond the documentation) into warnings, returned in ``ProgramInfo.warnings``.
Decisions on points the reference leaves unconfirmed are commented where each rule lives
(``operands``, ``setup``, ``dataflow``, ``limits``).
"""
from __future__ import annotations

from dataclasses import replace

from ..diagnostics import ShaderError, UsageError
from ..ir import (
    Declaration,
    Definition,
    Instruction,
    Profile,
    Program,
    Register,
    RegisterFiles,
    Roles,
)
from ..ir.profiles import SM3_2X, Caps2x, require
from .dataflow import DataFlow
from .flow import build_routines
from .info import ProgramInfo
from .limits import count_slots, dependent_read_depth
from .operands import Context, check_instruction
from .outputs import check_outputs, collect_outputs
from .rules import LENIENT_RULES, RULES, Reporter
from .setup import check_declaration, check_definition, check_order
from .sm1 import SM1_PROFILES, validate_sm1
from .sm3 import check_sm3, resolve_caps

__all__ = ["LENIENT_RULES", "RULES", "ProgramInfo", "validate"]

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook


def validate(program: Program, *, lenient: bool = False,
             caps: str | Caps2x | None = None) -> ProgramInfo:
    """Check ``program``; return what validation learned, or raise ShaderError with every
    violation found.  ``caps`` (a preset name such as ``ps_2_b``, or a ``Caps2x``) is what a
    vs_2_x/ps_2_x program is checked against (default: the widest 2_x caps); other profiles
    ignore it."""
    if not isinstance(program, Program):
        raise UsageError("program", f"expected a ps2asm.ir.Program, got {type(program).__name__}")
    if not isinstance(program.profile, Profile):
        raise UsageError("program", f"unknown profile {program.profile!r}")
    require("validator", program)  # the models whose rules are not written yet say so
    if program.profile in SM1_PROFILES:
        return validate_sm1(program, lenient)
    profile = program.profile
    rep = Reporter(lenient)
    ctx = Context(profile, rep)
    if profile in SM3_2X:
        return _validate_sm3(program, rep, ctx, resolve_caps(profile, caps), lenient)
    statements = program.statements
    check_order(statements, rep)
    definitions: dict[Register, Definition] = {}
    steps: list[tuple[int, Instruction]] = []
    for pos, stmt in enumerate(statements):
        if isinstance(stmt, Declaration):
            if check_declaration(stmt, pos, profile, ctx.declared, rep):
                ctx.declared[stmt.register] = stmt
        elif isinstance(stmt, Definition):
            if check_definition(stmt, pos, profile, rep):
                definitions[stmt.register] = stmt
        elif isinstance(stmt, Instruction):
            if check_instruction(stmt, pos, ctx):
                steps.append((pos, stmt))
        else:
            raise UsageError("program", f"statement {pos} is not a Declaration, Definition or "
                             f"Instruction: {type(stmt).__name__}")
    structure = build_routines(steps, rep)
    DataFlow(structure, ctx).run()
    masks, writes = collect_outputs(steps)
    check_outputs(profile, masks, writes, program.span, len(statements), rep)
    arithmetic, texture = count_slots(steps, profile, rep)
    depth = dependent_read_depth(steps, rep) if profile.is_pixel else 0
    errors = rep.errors
    if errors:
        raise ShaderError(errors)
    return _info(program, ctx, steps, definitions, masks, arithmetic, texture, depth,
                 tuple(rep.warnings), lenient)


def _validate_sm3(program: Program, rep: Reporter, ctx: Context, caps: Caps2x | None,
                  lenient: bool) -> ProgramInfo:
    result = check_sm3(program.statements, program.profile, rep, caps)
    if rep.errors:
        raise ShaderError(rep.errors)
    ctx.declared.update(result.declared)
    masks, _writes = collect_outputs(result.steps)
    info = _info(program, ctx, result.steps, result.definitions, masks, result.arithmetic,
                 result.texture, 0, tuple(rep.warnings), lenient)
    return replace(info, slot_limit=result.slot_limit)


def _info(program, ctx, steps, definitions, masks, arithmetic, texture, depth, warnings,
          lenient) -> ProgramInfo:
    temps: set[int] = set()
    consts: set[int] = set()
    ints: set[int] = set()
    bools: set[int] = set()
    labels: dict[int, int] = {}
    relative = False
    for pos, ins in steps:
        if ins.dst is not None and ins.dst.register.file is R.TEMP:
            temps.add(ins.dst.register.index)
        for src, role in zip(ins.srcs, ins.info.roles):
            reg = src.register
            rows = ins.info.matrix_rows if role is Roles.MATRIX else 1
            indices = range(reg.index, reg.index + rows)
            if reg.file is R.TEMP:
                temps.update(indices)
            elif reg.file is R.CONST:
                if src.relative is not None:
                    relative = True
                else:
                    consts.update(indices)
            elif reg.file is R.CONST_INT:
                ints.add(reg.index)
            elif reg.file is R.CONST_BOOL:
                bools.add(reg.index)
            elif reg.file is R.LABEL and ins.opcode.value == "label":
                labels.setdefault(reg.index, pos)
    inputs = {reg: d for reg, d in ctx.declared.items() if reg.file is not R.SAMPLER}
    samplers = {reg.index: d.sampler_type for reg, d in ctx.declared.items()
                if reg.file is R.SAMPLER}
    return ProgramInfo(
        profile=program.profile, arithmetic_slots=arithmetic, texture_slots=texture,
        instruction_count=len(program.instructions), temps=frozenset(temps), inputs=inputs,
        samplers=samplers, constants_read=frozenset(consts), relative_constants=relative,
        int_constants_read=frozenset(ints), bool_constants_read=frozenset(bools),
        outputs_written=dict(masks), definitions=definitions, dependent_read_depth=depth,
        labels=labels, warnings=warnings, lenient=lenient)
