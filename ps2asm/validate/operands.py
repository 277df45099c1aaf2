"""Per-instruction checks that need no data flow: availability, operand slots, register
types and ranges, modifiers, swizzles, masks, relative addressing, read ports and the
operand rules of individual instructions (§2-§6 of sm2-reference.md).

Decisions on points the reference marks unconfirmed:
* ps_2_0 swizzles are checked on all four letters, also where the destination mask drops a
  component (``.xy`` = ``.xyyy`` is not a legal ps_2_0 swizzle): compilers only ever emit the
  whitelisted patterns, so nothing real is lost.
* ``mov`` to ``a0`` in vs_2_0 is an error (rule ``address-write``, relaxed by lenient).
* Multi-component masks on vs scalar ops are errors (``scalar-mask``, relaxed by lenient).
* ``texkill`` takes its operand without swizzle or negate (it is a destination token).
* The one-distinct-``c#`` read port applies to both profiles (``constant-read-port``).
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from ..diagnostics import Span, plural
from ..ir import (
    TEXTURE_LOOKUPS,
    Declaration,
    Dst,
    Instruction,
    Opcode,
    Profile,
    Register,
    RegisterFile,
    RegisterFiles,
    Result,
    Role,
    Roles,
    SamplerType,
    Src,
    WriteMask,
    swizzled_reads,
)
from ..ir.registry import registrar
from . import registers as regs
from .rules import Reporter

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
_NO_SWIZZLE = frozenset({Roles.COORD, Roles.SAMPLER, Roles.MATRIX, Roles.SINCOS_CONST,
                         Roles.SCRATCH, Roles.BOOL, Roles.INT, Roles.LABEL, Roles.LOOP,
                         Roles.KILL})
_MOVA = Opcode.MOVA  # asked of every destination (a module constant: no enum lookup hook)
_NEGATABLE = frozenset({Roles.VALUE, Roles.SCALAR, Roles.BOOL})
_VALUE_READS = frozenset({Roles.VALUE, Roles.SCALAR, Roles.COORD, Roles.MATRIX, Roles.KILL})


@dataclass
class Context:
    profile: Profile
    reporter: Reporter
    declared: dict[Register, Declaration] = field(default_factory=dict)

    def coord_count(self, ins: Instruction) -> int:
        """Coordinates the sampler of a texture lookup needs (2 when it is unknown)."""
        if len(ins.srcs) > 1:
            dcl = self.declared.get(ins.srcs[1].register)
            if dcl is not None and dcl.sampler_type is not None:
                return dcl.sampler_type.coordinate_count
        return SamplerType.TWO_D.coordinate_count


def op_span(ins: Instruction) -> Span | None:
    return ins.opcode_span or ins.span


def operand_span(operand: Src | Dst, ins: Instruction | Declaration) -> Span | None:
    return operand.span or ins.span


def source_components(ins: Instruction, index: int, coord_count: int = 2) -> tuple[int, ...]:
    """Register components source ``index`` reads (after its swizzle), sorted."""
    mask = ins.dst.mask.bits if ins.dst is not None else 0b1111
    return swizzled_reads(ins.opcode, index, mask, ins.srcs[index].swizzle.components,
                          coord_count)


def is_scalar_op(ins: Instruction) -> bool:
    info = ins.info
    return info.result is Result.REPLICATE and bool(info.roles) and \
        all(r is Roles.SCALAR for r in info.roles)


def comps_text(comps: Iterable[int]) -> str:
    return "".join("xyzw"[c] for c in comps)


# the letters of each 4-bit write mask ("xyzw" for the full one), asked for every destination
_MASK_LETTERS = tuple(comps_text(WriteMask(bits).components) for bits in range(16))


def check_instruction(ins: Instruction, position: int, ctx: Context) -> bool:
    """Report every static violation of ``ins``; False when its shape is too broken for the
    data-flow checks (unknown in the profile, wrong operand count)."""
    rep, profile, info = ctx.reporter, ctx.profile, ins.info
    if not info.available(profile):
        other = "vs_2_0" if profile.is_pixel else "ps_2_0"
        where = f" (it is a {other} instruction)" if info.slots(other) is not None else ""
        rep.report("instruction-profile", f"'{ins.opcode}' is not a {profile} instruction{where}",
                   op_span(ins), ins, position)
        return False
    if (ins.dst is not None) != info.has_dst or len(ins.srcs) != len(info.roles):
        want = len(info.roles) + info.has_dst
        rep.report("operand-count", f"'{ins.opcode}' takes {plural(want, 'operand')}, not "
                   f"{len(ins.srcs) + (ins.dst is not None)}", op_span(ins), ins, position)
        return False
    _check_modifiers(ins, position, ctx)
    if ins.dst is not None:
        _check_destination(ins, position, ctx)
    for i, (_src, role) in enumerate(zip(ins.srcs, info.roles)):
        _check_source(ins, i, role, position, ctx)
    _check_read_ports(ins, position, ctx)
    _check_special(ins, position, ctx)
    return True


def _check_modifiers(ins: Instruction, pos: int, ctx: Context) -> None:
    rep, profile, info = ctx.reporter, ctx.profile, ins.info
    span = op_span(ins)
    if ins.partial and profile.is_vertex:
        rep.report("partial-precision", "_pp is a ps_2_0 modifier, not allowed in vs_2_0",
                   span, ins, pos)
    if ins.centroid and (profile.is_vertex or ins.opcode not in TEXTURE_LOOKUPS):
        rep.report("centroid", f"_centroid is allowed only on dcl t# and texture lookups, "
                   f"not on '{ins.opcode}'", span, ins, pos)
    if ins.saturate:
        dst_reg = ins.dst.register if ins.dst is not None else None
        dst = dst_reg.file if dst_reg is not None else None
        if not info.saturate_ok or dst is None:
            rep.report("saturate", f"'{ins.opcode}' does not take _sat", span, ins, pos)
        elif profile.is_pixel and dst in (R.RENDER_TARGET, R.DEPTH_OUT):
            rep.report("output-saturate", f"_sat is not allowed on a write to "
                       f"{dst_reg}", span, ins, pos)
        elif profile.is_vertex:
            rep.report("vs-saturate", "_sat is not a vs_2_0 modifier (vs_3_0 and later)",
                       span, ins, pos)


def _check_register(reg: Register, span, ins, pos, ctx: Context, rows: int = 1) -> None:
    rep, profile = ctx.reporter, ctx.profile
    n = regs.count(profile, reg.file)
    if reg.file is not R.LABEL and 0 <= reg.index and reg.index + rows <= n:
        return  # in range: what nearly every operand is
    if reg.file is R.LABEL:
        limit = regs.NATIVE_LABEL_COUNT
        if not 0 <= reg.index < limit:
            rep.report("register-index", f"{reg} is out of range (l0-l{limit - 1})", span, ins, pos)
        elif reg.index >= n:
            rep.report("label-range", f"{reg}: vs_2_0 labels are l0-l{n - 1}", span, ins, pos)
        return
    last = reg.index + rows - 1
    if reg.index < 0 or last >= n:
        what = f"{reg}" if rows == 1 else f"{reg}..{reg.file.value}{last} ({rows} rows)"
        rep.report("register-index", f"{what} is out of range: {regs.describe(profile, reg.file)}",
                   span, ins, pos)


def _check_destination(ins: Instruction, pos: int, ctx: Context) -> None:
    rep, profile, info, dst = ctx.reporter, ctx.profile, ins.info, ins.dst
    assert dst is not None  # called only for an instruction with a destination
    span, reg = operand_span(dst, ins), dst.register
    if reg.file not in regs.DESTINATIONS[profile]:
        kind = "read-only" if not reg.file.is_output and regs.count(profile, reg.file) else \
            f"not a {profile} destination"
        rep.report("register-type", f"{reg} is {kind}", span, ins, pos)
        return
    _check_register(reg, span, ins, pos, ctx)
    if ins.opcode is _MOVA and reg.file is not R.ADDR:
        rep.report("register-type", f"mova writes a0, not {reg}", span, ins, pos)
    elif reg.file is R.ADDR and ins.opcode is not _MOVA:
        rep.report("address-write", f"a0 is written by mova in vs_2_0, not by '{ins.opcode}'",
                   span, ins, pos)
    if info.dst_temp_only and reg.file is not R.TEMP:
        rep.report("destination-temp", f"'{ins.opcode}' must write an r# register, not {reg}",
                   span, ins, pos)
    mask = dst.mask
    if mask.bits == 0 or mask.bits > 0b1111:
        rep.report("write-mask", "the write mask must name at least one of x, y, z, w",
                   span, ins, pos)
        return
    letters = _MASK_LETTERS[mask.bits]
    if info.dst_masks is not None and letters not in info.dst_masks:
        allowed = ", ".join("." + m for m in info.dst_masks)
        rep.report("write-mask", f"'{ins.opcode}' takes the mask {allowed}, not .{letters}",
                   span, ins, pos)
    if profile.is_vertex and is_scalar_op(ins) and len(mask) > 1:
        rep.report("scalar-mask", f"'{ins.opcode}' writes one component in vs_2_0; "
                   f"use a single-component mask, not .{letters}", span, ins, pos)
    if reg.file is R.RENDER_TARGET:
        _check_output_move(ins, pos, ctx, "render-target-write", replicate=False)
    elif reg.file is R.DEPTH_OUT:
        _check_output_move(ins, pos, ctx, "depth-write", replicate=True)
    elif reg.file in (R.FOG_OUT, R.POINT_SIZE_OUT) and letters not in ("xyzw", "x"):
        rep.report("scalar-output-mask", f"{reg} is scalar: write it with no mask or .x, "
                   f"not .{letters}", span, ins, pos)


def _check_output_move(ins: Instruction, pos: int, ctx: Context, rule: str,
                       replicate: bool) -> None:
    """oC#/oDepth: mov only, no mask, no source modifier (§2.4)."""
    assert ins.dst is not None  # called from _check_destination
    rep, reg = ctx.reporter, ins.dst.register
    if ins.opcode is not Opcode.MOV:
        rep.report(rule, f"{reg} can only be written by mov, not '{ins.opcode}'",
                   op_span(ins), ins, pos)
        return
    if not ins.dst.mask.is_full:
        rep.report(rule, f"{reg} is written without a write mask", operand_span(ins.dst, ins),
                   ins, pos)
    src = ins.srcs[0]
    if src.negate:
        rep.report(rule, f"the source of a {reg} write takes no modifier",
                   operand_span(src, ins), ins, pos)
    if replicate and not src.swizzle.is_replicate:
        rep.report(rule, f"the source of {reg} needs a replicate swizzle (.x, .y, .z or .w)",
                   operand_span(src, ins), ins, pos)
    elif not replicate and not src.swizzle.is_identity:
        rep.report(rule, f"the source of a {reg} write takes no swizzle",
                   operand_span(src, ins), ins, pos)


def _check_source(ins: Instruction, i: int, role: Role, pos: int, ctx: Context) -> None:
    rep, profile, info = ctx.reporter, ctx.profile, ins.info
    src = ins.srcs[i]
    span, reg = operand_span(src, ins), src.register
    allowed = regs.source_files(profile, role)
    if reg.file not in allowed:
        rep.report("register-type", _type_message(reg, role, profile, allowed), span, ins, pos)
        return
    _check_register(reg, span, ins, pos, ctx, rows=info.matrix_rows if role is Roles.MATRIX else 1)
    if src.relative is not None:
        _check_relative(ins, i, role, pos, ctx)
    if src.negate and role not in _NEGATABLE:
        what = "'!'" if reg.file is R.CONST_BOOL else "negate"
        rep.report("source-modifier", f"{what} is not allowed on the {_role_name(role, ins)}",
                   span, ins, pos)
    if role in _NO_SWIZZLE or i in info.no_swizzle:
        if not src.swizzle.is_identity:
            rep.report("no-swizzle", f"the {_role_name(role, ins)} takes no swizzle",
                       span, ins, pos)
    elif role is Roles.SCALAR and not src.swizzle.is_replicate:
        rep.report("replicate-swizzle", f"'{ins.opcode}' needs a replicate swizzle (.x, .y, .z "
                   f"or .w) on {reg}", span, ins, pos)
    elif profile.is_pixel and src.swizzle.components not in regs.PS_SWIZZLES:
        rep.report("ps-swizzle", f"swizzle {src.swizzle} is not available in ps_2_0 (identity, "
                   f"replicate, .yzxw, .zxyw, .wzyx)", span, ins, pos)
    if reg.file in regs.DECLARED[profile]:
        dcl = ctx.declared.get(reg)
        if dcl is None:
            rep.report("undeclared-register", f"{reg} is read but not declared", span, ins, pos)
        elif role in _VALUE_READS and reg.file is not R.SAMPLER:
            comps = source_components(ins, i, ctx.coord_count(ins))
            missing = [c for c in comps if c not in dcl.dst.mask]
            if missing:
                rule = "texture-coordinate-count" if role is Roles.COORD else "input-component"
                rep.report(rule, f"{reg}.{comps_text(missing)} is read but {reg} is declared "
                           f"as {reg}{dcl.dst.mask}", span, ins, pos)


def _type_message(reg: Register, role: Role, profile: Profile, allowed) -> str:
    names = ", ".join(sorted(f"{f.value}{'#' if f.numbered else ''}" for f in allowed))
    if reg.file.is_output:
        return f"{reg} is an output and cannot be read"
    if reg.file in (R.CONST_INT, R.CONST_BOOL) and role not in (Roles.INT, Roles.BOOL):
        return f"{reg} can only be used by flow-control instructions"
    if regs.count(profile, reg.file) == 0:
        return f"{profile} has no {reg.file.value}{'#' if reg.file.numbered else ''} registers"
    return f"{reg} cannot be used here; this operand takes {names}"


def _role_name(role: Role, ins: Instruction) -> str:
    return {Roles.COORD: "texture coordinate", Roles.SAMPLER: "sampler",
            Roles.MATRIX: "matrix operand", Roles.SINCOS_CONST: "sincos constant",
            Roles.SCRATCH: "scratch register", Roles.KILL: "texkill operand"}.get(
        role, f"{role.value} operand of '{ins.opcode}'")


def _check_relative(ins: Instruction, i: int, role: Role, pos: int, ctx: Context) -> None:
    rep, src = ctx.reporter, ins.srcs[i]
    span, rel = operand_span(src, ins), src.relative
    assert rel is not None  # called only for a relatively addressed source
    if ctx.profile.is_pixel:
        rep.report("relative-addressing", "ps_2_0 has no relative addressing", span, ins, pos)
    elif src.register.file is not R.CONST:
        rep.report("relative-addressing", f"only c# can be relatively addressed in vs_2_0, "
                   f"not {src.register.file.value}#", span, ins, pos)
    elif role not in (Roles.VALUE, Roles.SCALAR, Roles.MATRIX):
        rep.report("relative-addressing", f"the {_role_name(role, ins)} cannot be relatively "
                   f"addressed", span, ins, pos)
    elif rel.register.file is R.ADDR:
        if rel.register.index != 0:
            rep.report("register-index", f"{rel.register} is out of range: vs_2_0 has a0",
                       span, ins, pos)
        if not rel.swizzle.is_replicate:
            rep.report("address-swizzle", f"the index a0 needs one component "
                       f"(a0.x, a0.y, a0.z or a0.w), not a0{rel.swizzle}", span, ins, pos)
    elif rel.register.file is not R.LOOP:
        rep.report("relative-addressing", f"the index register is a0 or aL, not {rel.register}",
                   span, ins, pos)


def _check_read_ports(ins: Instruction, pos: int, ctx: Context) -> None:
    if len(ins.srcs) < 2:
        return  # one register read: every file has a port for it
    seen: dict[RegisterFile, list] = {}
    for src, role in zip(ins.srcs, ins.info.roles):
        if role in regs.NON_READ_ROLES:
            continue
        key = (src.register, src.relative)
        files = seen.setdefault(src.register.file, [])
        if key in files:
            continue
        files.append(key)
        limit = regs.READ_PORTS.get(src.register.file, regs.DEFAULT_READ_PORTS)
        if len(files) == limit + 1:
            file = src.register.file
            rule = "constant-read-port" if file is R.CONST else "read-port"
            rep_name = f"{file.value}#" if file.numbered else file.value
            ctx.reporter.report(rule, f"'{ins.opcode}' reads {limit + 1} different {rep_name} "
                                f"registers; the limit is {limit}", operand_span(src, ins),
                                ins, pos)


# opcode -> check(ins, pos, ctx) for the rules of one instruction that no table column states
# (``tests/ir/test_registries.py`` checks which opcodes need one)
OPCODE_CHECKS: dict = {}


_opcode_check = registrar(OPCODE_CHECKS, "opcode checks")


@_opcode_check(Opcode.SINCOS)
def _sincos_constants(ins: Instruction, pos: int, ctx: Context) -> None:
    if ins.srcs[1].register == ins.srcs[2].register:
        ctx.reporter.report("sincos-constants", "sincos needs two different c# constants "
                            "(D3DSINCOSCONST1, D3DSINCOSCONST2)", operand_span(ins.srcs[2], ins),
                            ins, pos)


@_opcode_check(Opcode.SGN)
def _sgn_scratch(ins: Instruction, pos: int, ctx: Context) -> None:
    if ins.srcs[1].register == ins.srcs[2].register:
        ctx.reporter.report("sgn-scratch", "sgn needs two different scratch temporaries",
                            operand_span(ins.srcs[2], ins), ins, pos)


def _check_special(ins: Instruction, pos: int, ctx: Context) -> None:
    rep, info = ctx.reporter, ins.info
    check = OPCODE_CHECKS.get(ins.opcode)
    if check is not None:
        check(ins, pos, ctx)
    for j in info.dst_not_src:
        src = ins.srcs[j]
        rows = info.matrix_rows if info.roles[j] is Roles.MATRIX else 1
        aliased = {Register(src.register.file, src.register.index + k) for k in range(rows)}
        # the table gives dst_not_src only to instructions with a destination
        assert ins.dst is not None
        if ins.dst.register in aliased:
            rep.report("destination-aliases-source", f"the destination of '{ins.opcode}' must "
                       f"not be its source {src.register}", operand_span(ins.dst, ins), ins, pos)

