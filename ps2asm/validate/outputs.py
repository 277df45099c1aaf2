"""Output-register rules over the whole program (§2.4 ps, §3.3 vs) and the union of the
masks written to each output.  The per-instruction forms (mov only, masks, swizzles) are in
``operands``; this module checks what needs the whole program: written / written once /
written in order / combined masks."""
from __future__ import annotations

from collections.abc import Iterable

from ..diagnostics import Span
from ..ir import FULL_MASK, Instruction, Profile, Register, RegisterFiles, WriteMask
from .operands import operand_span
from .rules import Reporter

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
_TEXCOORD_MASKS = (0b0001, 0b0011, 0b0111, 0b1111)

# output register -> the (position, instruction) writing it, in program order
Writes = dict[Register, list[tuple[int, Instruction]]]


def collect_outputs(steps: Iterable[tuple[int, Instruction]]
                    ) -> tuple[dict[Register, WriteMask], Writes]:
    """Union mask per output register, and the (position, instruction) writing each."""
    masks: dict[Register, WriteMask] = {}
    writes: Writes = {}
    for pos, ins in steps:
        if ins.dst is None or not ins.dst.register.file.is_output:
            continue
        reg = ins.dst.register
        masks[reg] = masks.get(reg, WriteMask(0)) | ins.dst.mask
        writes.setdefault(reg, []).append((pos, ins))
    return masks, writes


def check_outputs(profile: Profile, masks: dict[Register, WriteMask], writes: Writes,
                  program_span: Span | None, end: int, rep: Reporter) -> None:
    if profile.is_pixel:
        _check_ps(masks, writes, program_span, end, rep)
    else:
        _check_vs(masks, writes, program_span, end, rep)


def _first(writes, reg):
    pos, ins = writes[reg][0]
    return operand_span(ins.dst, ins), ins, pos


def _check_ps(masks, writes, program_span, end, rep: Reporter) -> None:
    targets = sorted(r.index for r in masks if r.file is R.RENDER_TARGET)
    if 0 not in targets:
        rep.report("missing-output", "a ps_2_0 shader must write oC0", program_span, None, end)
    for n in targets:
        missing = [k for k in range(n) if k not in targets]
        if missing:
            span, ins, pos = _first(writes, Register(R.RENDER_TARGET, n))
            rep.report("render-target-order", f"oC{n} is written but oC{missing[0]} is not "
                       f"(oC0..oC{n - 1} must be written too)", span, ins, pos)
    for reg, items in writes.items():
        if reg.file in (R.RENDER_TARGET, R.DEPTH_OUT) and len(items) > 1:
            pos, ins = items[1]
            rule = "depth-write" if reg.file is R.DEPTH_OUT else "render-target-write"
            rep.report(rule, f"{reg} is written more than once", operand_span(ins.dst, ins),
                       ins, pos)


def _check_vs(masks, writes, program_span, end, rep: Reporter) -> None:
    pos_reg = Register(R.POSITION_OUT)
    got = masks.get(pos_reg, WriteMask(0))
    if got != FULL_MASK:
        missing = "".join("xyzw"[c] for c in range(4) if c not in got)
        if got.bits == 0:
            rep.report("missing-output", "a vs_2_0 shader must write oPos", program_span,
                       None, end)
        else:
            span, ins, pos = _first(writes, pos_reg)
            rep.report("missing-output", f"oPos.{missing} is never written (all four "
                       f"components of oPos must be written)", span, ins, pos)
    coords = sorted(r.index for r in masks if r.file is R.TEXCOORD_OUT)
    for n in coords:
        reg = Register(R.TEXCOORD_OUT, n)
        span, ins, pos = _first(writes, reg)
        if masks[reg].bits not in _TEXCOORD_MASKS:
            rep.report("texcoord-output-mask", f"the combined mask of {reg} is {reg}"
                       f"{masks[reg]}; it must be .x, .xy, .xyz or .xyzw", span, ins, pos)
        unwritten = [k for k in range(n) if k not in coords]
        if unwritten:
            rep.report("texcoord-output-order", f"{reg} is written but oT{unwritten[0]} is not "
                       f"(oT0..oT{n - 1} must be written too)", span, ins, pos)
