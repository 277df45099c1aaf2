"""Shader model 1 on the compiled engine: ps_1_1-1_4 and vs_1_1 segments for numba.

The arithmetic is the numpy engine's own (trace.py traces the kernel the engine runs: the
vs_1_1 forms of expp/logp, sm1_arith.shifted's result shift, ``Arith.r``'s rounding of each
step, fixed point included through rounding.py).  What this module adds is the SM1 side of
an instruction, as sm1_arith.py and engine.Plan do it:

* source modifiers (``_bias``, ``_bx2``, ``1-x``, ``_x2``) traced on the loaded value in
  the registers' dtype, then the negation, then one rounding to the register format
  (sm1_arith.modified_reader: a modified value is clamped to the register range);
* co-issue: a ``+`` pair is one loop that reads every source of both halves, computes both,
  then writes the second half and after it the first (sm1_arith.CoIssue's commit order);
* which steps compile (``step_reasons``): every traced arithmetic instruction with its
  shifts and modifiers; on numpy stay the texture instructions, bem and phase
  (sm1_texture.py), ``mov a0.x`` and ``c[a0.x + n]`` (the address register is not compiled:
  both run as numpy closures on the same state), and a co-issued half whose partner cannot
  be compiled (both halves then run on numpy, which keeps the pair's scratch register).

The runner (jit/__init__.py) keeps the rest of the contract: temps zeroed per tile (SM1
reads of unwritten temps give 0), t# rows refreshed after a numpy texture step writes
them (``input_written``), and r0 copied to the colour output at the end of a ps_1_x tile
(``colour_row``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ...ir import (
    INSTRUCTIONS,
    Instruction,
    Opcode,
    Register,
    RegisterFile,
    Role,
    SourceModifier,
    Src,
    components_read,
    format_instruction,
)
from ..engine import CompiledOp
from ..kernels import saturate
from ..sm1_arith import COLOR_OUT, _modify, needs_modifying
from .codegen import LaneCode, Rules, Segment
from .trace import Semantics, Sym, SymArith, Traced, TraceError, Tracer, round_to, trace_kernel

if TYPE_CHECKING:
    from ..engine import Plan

__all__ = ["SM1_WRITER", "Sm1Writer", "applies", "step_reasons", "input_written",
           "colour_row", "trace_sm1"]

M = SourceModifier
_READABLE = (RegisterFile.TEMP, RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.TEXCOORD)
_VALUE_MODIFIERS = (M.BIAS, M.SIGNED_SCALE, M.COMPLEMENT, M.X2)


def applies(plan: Plan) -> bool:
    """Whether the run is shader model 1 (this module writes its segments)."""
    return bool(plan.sm1_pixel or plan.vs_1_1)


# -- one instruction -------------------------------------------------------------------------

@lru_cache(maxsize=4096)
def trace_sm1(ins: Instruction, sem: Semantics, pixel: bool, prefix: str = "t") -> Traced:
    """trace.trace_instruction with SM1's sources: the loads ``{prefix}s{k}_{p}`` (and
    matrix rows ``{prefix}m{k}_{r}_{p}``) are the registers' values as stored, unnegated;
    the trace applies the modifier, the negation and (ps_1_x) the rounding of a modified
    value, as the numpy engine's readers do, then the kernel, ``_sat`` and the write's
    rounding.  ``TraceError`` if the kernel cannot be traced."""
    info = INSTRUCTIONS[ins.opcode]
    mask = ins.dst.mask.components if ins.dst is not None else ()
    storage = np.dtype(sem.storage)
    compute = sem.compute()
    tracer = Tracer(prefix)

    def source(name: str, src: Src | None) -> Any:
        v: Any = Sym(tracer, name, storage)
        if src is not None and pixel and needs_modifying(src):
            # sm1_arith.modified_reader: in the registers' dtype, then rounded
            w = _modify(src.modifier, v)
            v = round_to(tracer, -w if src.negate else w, sem.fmt, storage)
        elif src is not None and src.negate:
            v = -v
        v = v.astype(compute) if isinstance(v, Sym) else v
        return round_to(tracer, v, sem.fmt, compute) if sem.narrow else v

    srcs: list[Any] = []
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        comps = components_read(info, k, mask)
        if role is Role.MATRIX:   # operands.matrix_reader: no swizzle, no negate
            srcs.append([[source(f"{prefix}m{k}_{r}_{p}", None) if p in comps else None
                          for p in range(4)] for r in range(info.matrix_rows)])
        elif role in (Role.VALUE, Role.SCALAR):
            srcs.append([source(f"{prefix}s{k}_{p}", src) if p in comps else None
                         for p in range(4)])
        else:
            srcs.append([None] * 4)
    arith = SymArith(sem.fmt, sem.profile, compute, tracer)
    arith.comparison = ins.comparison
    vals = trace_kernel(sem.kernel, arith, srcs, mask)
    results = []
    for c in mask:
        v = vals[c]
        if v is None:
            continue
        if ins.saturate:
            v = saturate(v)
        v = round_to(tracer, v, sem.fmt, storage)
        if isinstance(v, Sym) and v.dtype.kind != "f":
            raise TraceError(f"a {v.dtype} result")
        results.append((c, tracer.cast(v, storage)))
    return Traced(tuple(tracer.lines), tuple(results), tuple(tracer.helpers.items()),
                  compute.name)


# -- segments ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Sm1Writer:
    """codegen.ModelWriter for SM1 runs: each segment's body, co-issued pairs fused."""

    pixel: bool

    def body(self, seg: Segment, lane: LaneCode, count: int) -> dict[str, str]:
        """The segment's lane code into ``lane``; returns the helpers it calls.  ``count``:
        the module's running instruction number (trace prefixes stay unique)."""
        helpers: dict[str, str] = {}
        # SM1 segments hold instructions only (its lookups are sm1_texture's numpy steps)
        pairs = [(ins, sem) for ins, sem in zip(seg.instructions, seg.semantics)
                 if isinstance(ins, Instruction)]
        assert len(pairs) == len(seg.instructions)
        k = 0
        while k < len(pairs):
            group = pairs[k:k + 2] if k + 1 < len(pairs) and pairs[k + 1][0].coissue \
                else pairs[k:k + 1]
            traced = []
            for ins, sem in group:
                t = trace_sm1(ins, sem, self.pixel, f"t{count}_")
                count += 1
                helpers.update(t.helpers)
                traced.append((ins, t, f"t{count - 1}_"))
            _group(traced, lane)
            k += len(group)
        return helpers


SM1_WRITER = {True: Sm1Writer(True), False: Sm1Writer(False)}


def _group(group: Sequence[tuple[Instruction, Traced, str]], lane: LaneCode) -> None:
    """An instruction or a co-issued pair in the lane loop: every source of the group read
    and every result computed before any write (the trace applies SM1's modifiers and
    negation to the raw register values read here)."""
    loads: list[str] = []
    for ins, _, prefix in group:
        lane.line(f"# {'+' if ins.coissue else ''}{format_instruction(ins)}")
        info = INSTRUCTIONS[ins.opcode]
        mask = ins.dst.mask.components if ins.dst is not None else ()
        for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
            comps = components_read(info, k, mask)
            if role is Role.MATRIX:
                for r in range(info.matrix_rows):
                    reg = Register(src.register.file, src.register.index + r)
                    for p in comps:
                        loads.append(f"{prefix}m{k}_{r}_{p} = {lane.read(reg, p)}")
            elif role in (Role.VALUE, Role.SCALAR):
                swz = src.swizzle.components
                for p in comps:
                    loads.append(f"{prefix}s{k}_{p} = {lane.read(src.register, swz[p])}")
    if not any(t.results for _, t, _ in group):
        return   # nop
    for line in loads:
        lane.line(line)
    for _, t, prefix in group:
        for line in t.lines:
            lane.line(line)
        for c, expr in t.results:
            lane.line(f"{prefix}d_{c} = {expr}")
    # the second half writes first, the first half's components after it (CoIssue.commit)
    for ins, t, prefix in reversed(group):
        assert ins.dst is not None   # an instruction with results has a destination
        for c, _ in t.results:
            lane.write(ins.dst.register, c, f"{prefix}d_{c}")


# -- which steps compile ---------------------------------------------------------------------

def step_reasons(plan: Plan, rules: Rules, storage: str
                 ) -> dict[int, tuple[str | None, Semantics | None]]:
    """Per scheduled instruction index: (why it runs on numpy or None, its semantics)."""
    inputs = list(plan.input_reads)
    out: dict[int, tuple[str | None, Semantics | None]] = {}
    for index, op in plan.ops.items():
        sem = Semantics(op.kern, op.fmt, plan.prof, op.fmt is not plan.reg_fmt, storage) \
            if type(op) is CompiledOp and op.kern is not None else None
        out[index] = (_reason(plan, op, sem, rules, inputs), sem)
    # a co-issued pair shares a scratch register: both halves compiled, or neither
    for index, op in plan.ops.items():
        if op.ins.coissue and index - 1 in out:
            (first, s0), (second, s1) = out[index - 1], out[index]
            if first is None and second is not None:
                out[index - 1] = (f"co-issued with line {op.line}, which runs on numpy", s0)
            elif second is None and first is not None:
                out[index] = (f"co-issued with line {plan.ops[index - 1].line}, which runs "
                              "on numpy", s1)
    return out


def _reason(plan: Plan, op: Any, sem: Semantics | None, rules: Rules,
            inputs: Sequence[Register]) -> str | None:
    ins = op.ins
    if sem is None:
        return f"{ins.opcode.value} runs on the numpy engine (not compiled yet)"
    if ins.predicate is not None:
        return "a predicate"
    if ins.dst is None:
        return None if ins.opcode is Opcode.NOP else "no destination"
    if ins.dst.relative is not None:
        return "a relative destination"
    reg = ins.dst.register
    if reg.file is RegisterFile.ADDR:
        return "mov a0.x: the address register is not compiled"
    if reg.file is not RegisterFile.TEMP and reg not in plan.outputs:
        return f"destination {reg}"
    if ins.opcode in (Opcode.MIN, Opcode.MAX) and rules.minmax != "d3d9":
        return f"minmax rule {rules.minmax!r}"
    info = INSTRUCTIONS[ins.opcode]
    for src, role in zip(ins.srcs, info.roles):
        if src.relative is not None:
            return "a relative source (the address register is not compiled)"
        if src.modifier is not M.NONE and not (plan.sm1_pixel and role is not Role.MATRIX
                                               and src.modifier in _VALUE_MODIFIERS):
            return f"source modifier {src.modifier.value or 'none'}"
        if role is Role.MATRIX and src.negate:
            return "a negated matrix operand"
        rows = info.matrix_rows if role is Role.MATRIX else 1
        for r in (Register(src.register.file, src.register.index + k) for k in range(rows)):
            if r.file not in _READABLE:
                return f"source {r}"
            if r.file in (RegisterFile.INPUT, RegisterFile.TEXCOORD) and r not in inputs:
                return f"source {r} not loaded"
    try:
        trace_sm1(ins, sem, bool(plan.sm1_pixel))
    except TraceError as exc:
        return f"{ins.opcode.value} is not traced: {exc}"
    return None


# -- the runner's side -------------------------------------------------------------------

def input_written(op: Any, inputs: Sequence[Register]) -> int | None:
    """The index in ``inputs`` of the t# a numpy step writes (ps_1_1-1_3's texture
    instructions replace the t# rows), whose kernel copy the runner then refreshes."""
    ins = getattr(op, "ins", None)
    if ins is None or ins.dst is None:
        return None
    reg = ins.dst.register
    return list(inputs).index(reg) if reg in inputs else None


def colour_row(plan: Plan, outputs: Sequence[Register]) -> int | None:
    """The index in ``outputs`` that r0 is copied to after a ps_1_x tile (Plan.run_tile:
    r0 is the colour), or None."""
    if plan.sm1_pixel and 0 in plan.info.temps and COLOR_OUT in outputs:
        return list(outputs).index(COLOR_OUT)
    return None
