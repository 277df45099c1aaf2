"""vs_2_x, ps_2_x, vs_3_0 and ps_3_0 on the compiled engine: the flow walker's straight
runs as compiled segments, and what those models add to an instruction in compiled code.

The numpy engine's walker (interp/divergent.py) stays the one implementation of flow
control: masks, splits and their blends, loops and aL, break, call/ret, the executed
instruction cap and the call-depth refusal.  Each straight run of its tree is cut here like
an SM2 schedule (codegen.py): every maximal run of compilable steps one generated function,
the other steps the numpy engine's closures between them.  The walker runs a compiled run
(``CompiledRun``) for all lanes or for a split's mask; a uniform branch (``if b#``,
``rep i#``) needs no mask at all.

The program's one kernel (codegen.py) takes, after sampling's arrays, ``EXTRAS``: ``A``
(4, n) int32 (a0), ``P`` (4, n) bytes (p0), ``M`` (n,) bytes (the split's lanes) and ``W``
(masked: 0 for every lane, aL).  ``FLOW_WRITER`` writes each segment into codegen's lane
code: an instruction using one of these by ``instruction`` below, any other by codegen's
own writer.  Every temp a segment writes is stored (no liveness pass: a lane may skip
the write that would have ended a value's life).  What they do, exactly as the numpy
engine (operands.py, engine.py, divergent.py):

* ``(p0.c) op`` / ``(!p0.c) op``: component c is written where p0's chosen component
  holds (read before the instruction writes anything), and in a split only on its lanes;
* ``setp_comp p0, a, b``: IEEE comparisons (false on NaN except ``ne``);
* ``mova a0, x``: round to nearest, ties away from zero, NaN to 0, saturating at the int32
  range (kernels.mova_round);
* ``c[a0.c + n]``: 0 where the index is outside the constant file (-0 when negated);
  ``c[aL + n]``: 0 outside the file (+0, negated or not);
* ``v[aL + n]`` / ``v[a0.c + n]``: the input the index names among those loaded, +0 where
  it names none;
* ``o[aL + n]`` / ``o[a0.c + n]``: the output the index names; an index naming no output
  writes nothing.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...ir import (
    INSTRUCTIONS,
    TEXTURE_LOOKUPS,
    Comparison,
    Instruction,
    Opcode,
    Register,
    RegisterFile,
    Role,
    SourceModifier,
    Src,
    format_instruction,
)
from ..divergent import FlowProgram, Mask, Run, Unit
from ..engine import CompiledOp
from . import codegen
from .codegen import Rules, Segment
from .trace import Semantics, Traced, TraceError, trace_instruction

if TYPE_CHECKING:
    from ...numerics.formats import Format
    from ..engine import Plan
    from ..operands import TileState
    from ..step import Step

__all__ = ["FLOW_OPCODES", "FLOW_WRITER", "EXTRAS", "FlowLayout", "CompiledRun", "step_reason",
           "instruction", "uses_flow_registers"]

# the opcodes only the flow models' instructions need, written here
FLOW_OPCODES = frozenset({Opcode.SETP, Opcode.MOVA})

_COMPARE = {Comparison.GT: ">", Comparison.LT: "<", Comparison.GE: ">=",
            Comparison.LE: "<=", Comparison.EQ: "==", Comparison.NE: "!="}
_SOURCE_FILES = (RegisterFile.TEMP, RegisterFile.CONST, RegisterFile.INPUT,
                 RegisterFile.TEXCOORD, RegisterFile.POSITION_IN, RegisterFile.FACE_IN)
_RELATIVE_FILES = (RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.TEXCOORD)
INT32_MAX, INT32_MIN = 2**31 - 1, -2**31


def uses_flow_registers(ins: Instruction) -> bool:
    """Whether the instruction needs what only this module writes: a predicate, a0, p0,
    aL or a relative operand."""
    if ins.predicate is not None or ins.opcode in FLOW_OPCODES:
        return True
    if any(s.relative is not None for s in ins.srcs):
        return True
    dst = ins.dst
    return dst is not None and (dst.relative is not None or dst.register.file in
                                (RegisterFile.ADDR, RegisterFile.PREDICATE))


def step_reason(ins: Instruction, fmt: Format, outputs: Sequence[object],
                inputs: Sequence[object], rules: Rules, sem: Semantics | None
                ) -> str | None:
    """Why this instruction of a flow program cannot be compiled (None: it can)."""
    if ins.opcode in TEXTURE_LOOKUPS:
        return f"{ins.opcode.value}: lookups in flow programs run on the numpy engine"
    if not uses_flow_registers(ins):
        return codegen.step_reason(ins, fmt, outputs, inputs, rules, sem)
    op = ins.opcode
    if sem is None:
        return f"{op.value}: no kernel to trace"
    if ins.shift or ins.coissue:
        return "shift or co-issue"
    if op in (Opcode.MIN, Opcode.MAX) and rules.minmax != "d3d9":
        return f"minmax rule {rules.minmax!r}"
    dst = ins.dst
    if dst is None:
        return "no destination"
    reg = dst.register
    if op is Opcode.MOVA:
        if reg.file is not RegisterFile.ADDR or dst.relative is not None or ins.saturate:
            return f"mova into {reg}"
    elif op is Opcode.SETP:
        if reg.file is not RegisterFile.PREDICATE or ins.saturate or sem.narrow:
            return f"setp{'_pp' if sem.narrow else ''} into {reg}"
    elif dst.relative is not None:
        if not any(isinstance(o, Register) and o.file is reg.file for o in outputs):
            return f"relative destination {reg}: no output of its file is written"
    elif reg.file is not RegisterFile.TEMP and reg not in outputs:
        return f"destination {reg}"
    info = INSTRUCTIONS[op]
    for src, role in zip(ins.srcs, info.roles):
        if src.modifier is not SourceModifier.NONE:
            return "a modified source"
        file = src.register.file
        if src.relative is not None:
            if file not in _RELATIVE_FILES or role is Role.MATRIX:
                return f"relative source {src.register}"
            continue
        rows = info.matrix_rows if role is Role.MATRIX else 1
        for k in range(rows):
            r = Register(file, src.register.index + k)
            if file not in _SOURCE_FILES:
                return f"source {r}"
            if file not in (RegisterFile.TEMP, RegisterFile.CONST) and r not in inputs:
                return f"source {r} not loaded"
    if op is not Opcode.SETP:   # (a comparison into p0: bools, written here)
        try:
            trace_instruction(ins, sem)
        except TraceError as exc:
            return f"{op.value} is not traced: {exc}"
    return None


# -- code -----------------------------------------------------------------------------------

# the arrays a flow program's kernel takes after sampling's (codegen's ``extras``): name,
# dtype, dimensions.  A: a0 (4, n); P: p0 (4, n), bytes of the state's bool rows; M: the
# split's lanes (n,), bytes; W: [masked (0: every lane), aL]
EXTRAS = (("A", "int32", 2), ("P", "uint8", 2), ("M", "uint8", 1), ("W", "int64", 1))


def _slot(file: RegisterFile, index: str, regs: Sequence[object]) -> str:
    """An expression: the position among ``regs`` of the register of ``file`` whose index
    is the value of ``index``, or -1."""
    expr = "-1"
    for k, reg in reversed(list(enumerate(regs))):
        if isinstance(reg, Register) and reg.file is file:
            expr = f"({k} if {index} == {reg.index} else {expr})"
    return expr


def _old(lane: codegen.LaneCode, reg: Register, comp: int) -> str:
    """The lane's current value of (reg, comp), outputs included (a predicated or relative
    write keeps it where it writes nothing)."""
    key = (reg, comp)
    if reg.file is RegisterFile.TEMP or key in lane.value or key in lane.slot:
        return lane.read(reg, comp)
    return f"O[{lane.outputs.index(reg)}, {comp}, _i]"


def _load(src: Src, comp: int, name: str, lane: codegen.LaneCode) -> str:
    """The expression of one source component, negate included (index lines written to
    the lane code first, named after ``name``)."""
    neg = "-" if src.negate else ""
    reg = src.register
    rel = src.relative
    if rel is None:
        return f"{neg}{lane.read(reg, comp)}"
    base = reg.index
    by_loop = rel.register.file is RegisterFile.LOOP
    index = f"W[1] + {base}" if by_loop else f"np.int64(A[{rel.component}, _i]) + {base}"
    lane.line(f"j{name} = {index}")
    if reg.file is RegisterFile.CONST:
        size = lane.const_size
        if by_loop:   # +0 outside the file, negated or not
            return f"({neg}C[j{name}, {comp}] if 0 <= j{name} < {size} else ZERO)"
        return f"{neg}(C[j{name}, {comp}] if 0 <= j{name} < {size} else ZERO)"
    # v[aL + n] / v[a0.c + n]: the loaded input the index names, +0 where there is none
    lane.line(f"k{name} = {_slot(reg.file, f'j{name}', lane.inputs)}")
    return f"({neg}I[k{name}, {comp}, _i] if k{name} >= 0 else ZERO)"


@dataclass(frozen=True)
class FlowWriter:
    """codegen.ModelWriter for flow programs: codegen's own lines for an instruction that
    uses none of the flow registers, this module's for the others."""

    extras: tuple[tuple[str, str, int], ...] = EXTRAS

    def body(self, seg: Segment, lane: codegen.LaneCode, count: int) -> dict[str, str]:
        """The segment's lane code into ``lane``; returns the helpers it calls."""
        helpers: dict[str, str] = {}
        for ins, sem in zip(seg.instructions, seg.semantics):
            assert isinstance(ins, Instruction)   # flow segments hold no lookups
            prefix = f"t{count}_"
            count += 1
            traced = None if ins.opcode is Opcode.SETP else trace_instruction(ins, sem, prefix)
            if traced is not None:
                helpers.update(traced.helpers)
            alone = traced is not None and codegen._alone(traced)
            if alone:
                lane.stage()
            if not uses_flow_registers(ins):
                assert traced is not None   # (setp uses p0)
                codegen._instruction(ins, traced, lane)
            else:
                instruction(ins, traced, lane)
            if alone:
                lane.stage()
        return helpers


FLOW_WRITER = FlowWriter()


def instruction(ins: Instruction, traced: Traced | None, lane: codegen.LaneCode) -> None:
    """The lane code of an instruction using a predicate, a0, p0, aL or a relative operand
    (``traced``: its trace, None for setp)."""
    op = ins.opcode
    assert ins.dst is not None   # step_reason admits only writing instructions
    mask = ins.dst.mask.components
    lane.line(f"# {format_instruction(ins)}")

    def widen(text: str) -> str:   # setp compares the registers' own values
        return text if traced is None else f"np.{traced.compute}({text})"
    codegen.load_operands(ins, lane, widen,
                          lambda src, comp, name: _load(src, comp, name, lane))
    guarded = _guards(ins, lane)
    if traced is None:
        assert ins.comparison is not None   # setp_comp carries one
        cmp = _COMPARE[ins.comparison]
        for c in mask:
            lane.line(f"b_{c} = s0_{c} {cmp} s1_{c}")
        results = [(c, f"b_{c}") for c in mask]
    else:
        for line in traced.lines:
            lane.line(line)
        results = list(traced.results)
        if op is Opcode.MOVA:
            results = [(c, _mova(expr, c, lane)) for c, expr in results]
        else:
            for c, expr in results:   # every component computed before any is written
                lane.line(f"d_{c} = {expr}")
            results = [(c, f"d_{c}") for c, _ in results]
    _store(ins, results, guarded, lane)


def _mova(value: str, c: int, lane: codegen.LaneCode) -> str:
    """kernels.mova_round in scalar code: the int32 for a0.c (a local's name)."""
    lane.line(f"_mx{c} = np.float64({value})")
    lane.line(f"if _mx{c} != _mx{c}:")
    lane.line(f"_ma{c} = np.int32(0)", 1)
    lane.line("else:")
    lane.line(f"_mr{c} = math.floor(abs(_mx{c}) + 0.5)", 1)
    lane.line(f"if _mx{c} < 0.0:", 1)
    lane.line(f"_mr{c} = -_mr{c}", 2)
    lane.line(f"if _mr{c} >= {float(INT32_MAX)!r}:", 1)
    lane.line(f"_ma{c} = np.int32({INT32_MAX})", 2)
    lane.line(f"elif _mr{c} <= {float(INT32_MIN)!r}:", 1)
    lane.line(f"_ma{c} = np.int32({INT32_MIN})", 2)
    lane.line("else:", 1)
    lane.line(f"_ma{c} = np.int32(_mr{c})", 2)
    return f"_ma{c}"


def _guards(ins: Instruction, lane: codegen.LaneCode) -> bool:
    """Lines setting g_c, whether component c is written: p0's component (read before
    anything is written) and the split's lanes; False: no predicate, every lane writes."""
    pred = ins.predicate
    if pred is None:
        return False
    assert ins.dst is not None   # predicated instructions write
    lane.line("gm = W[0] == 0 or M[_i] != 0")
    comps = pred.swizzle.components
    for c in ins.dst.mask.components:
        test = "==" if pred.negate else "!="
        lane.line(f"g_{c} = gm and P[{comps[c]}, _i] {test} 0")
    return True


def _store(ins: Instruction, results: list[tuple[int, str]], guarded: bool,
           lane: codegen.LaneCode) -> None:
    """The results written where the destination says (a0 and p0 straight to their rows,
    registers through the lane code)."""
    assert ins.dst is not None   # step_reason admits only writing instructions
    dst = ins.dst
    reg = dst.register
    rel = dst.relative
    if reg.file in (RegisterFile.ADDR, RegisterFile.PREDICATE):
        row = "A" if reg.file is RegisterFile.ADDR else "P"
        for c, expr in results:
            value = expr if row == "A" else f"(1 if {expr} else 0)"
            if guarded:
                lane.line(f"if g_{c}:")
                lane.line(f"{row}[{c}, _i] = {value}", 1)
            else:
                lane.line(f"{row}[{c}, _i] = {value}")
        return
    if rel is None:
        targets = [(reg, "")]
    else:   # o[aL + n] / o[a0.c + n]: the output the index names, if any
        index = "W[1]" if rel.register.file is RegisterFile.LOOP \
            else f"np.int64(A[{rel.component}, _i])"
        lane.line(f"jw = {index} + {reg.index}")
        targets = [(o, f"jw == {o.index}") for o in lane.outputs
                   if isinstance(o, Register) and o.file is reg.file]
    for target, named in targets:
        for c, expr in results:
            cond = " and ".join(t for t in (f"g_{c}" if guarded else "", named) if t)
            if cond:
                lane.write(target, c, f"{expr} if {cond} else {_old(lane, target, c)}")
            else:
                lane.write(target, c, expr)


# -- the walker's units ---------------------------------------------------------------------

class TileArrays:
    """The flow arrays the kernel sees for the tile being walked (``EXTRAS``), and
    ``launch(seg)``, which runs segment ``seg`` over the tile's lanes (set by the runner
    for each tile: the kernel with its register arrays and these)."""

    def __init__(self) -> None:
        self.n = -1
        self.a0 = np.zeros((4, 0), np.int32)
        self.p0 = np.zeros((4, 0), bool)
        self.lanes = np.zeros(0, bool)
        self.word = np.zeros(2, np.int64)
        self.launch: Callable[[int], None] = _unbound

    def bind(self, st: TileState) -> tuple[np.ndarray, ...]:
        """This tile's flow arrays, for the kernel calls; a0 and p0 start at 0 (what the
        numpy engine reads from a register not yet written) and stay the state's own."""
        if self.n != st.n:
            self.n = st.n
            self.a0 = np.zeros((4, st.n), np.int32)
            self.p0 = np.zeros((4, st.n), bool)
            self.lanes = np.zeros(st.n, bool)
        else:
            self.a0.fill(0)
            self.p0.fill(False)
        st.a0, st.p0 = self.a0, self.p0
        return (self.a0, self.p0.view(np.uint8), self.lanes.view(np.uint8), self.word)


def _unbound(seg: int) -> None:
    raise RuntimeError("a compiled run outside a tile")


class CompiledRun(Run):
    """Steps of a straight run that one segment of the program's kernel runs."""

    def __init__(self, steps: list[Step], seg: int, arrays: TileArrays) -> None:
        super().__init__(steps)
        self.seg = seg
        self.arrays = arrays

    def run(self, st: TileState, mask: Mask) -> None:
        t = self.arrays
        if mask is True:
            t.word[0] = 0
        else:
            t.word[0] = 1
            t.lanes[...] = mask
        t.word[1] = st.aL or 0
        t.launch(self.seg)


class FlowLayout:
    """A flow program's straight runs cut into compiled segments and numpy steps."""

    def __init__(self, plan: Plan, rules: Rules, inputs: Sequence[object],
                 outputs: Sequence[object]) -> None:
        assert plan.flow is not None   # the runner lays out flow programs only
        self.plan = plan
        self.flow = flow = plan.flow
        self.storage = np.dtype(plan.cdt).name
        self.segments: list[Segment] = []
        self.numpy_steps: list[list[Any]] = []
        self.jit_steps = 0
        # per straight run (by identity): ("jit", segment index) or ("numpy", step) units
        self.plans: dict[int, list[tuple[str, Any]]] = {}
        seen: set[int] = set()   # (a routine's steps appear once, counted once)
        for node in flow.straights():
            self.plans[id(node.steps)] = self._cut(node.steps, rules, inputs, outputs, seen)

    def _cut(self, steps: list[Step], rules: Rules, inputs: Sequence[object],
             outputs: Sequence[object], seen: set[int]) -> list[tuple[str, Any]]:
        units: list[tuple[str, Any]] = []
        run: list[Step] = []
        sems: list[Semantics] = []
        plan = self.plan

        def close() -> None:
            if run:
                self.segments.append(Segment(f"seg{len(self.segments)}",
                                             tuple(s.ins for s in run), tuple(sems)))
                units.append(("jit", (len(self.segments) - 1, list(run))))
                run.clear()
                sems.clear()

        for step in steps:
            # what the numpy engine runs for the step (as the SM2 runner builds it)
            sem = Semantics(step.kern, step.fmt, plan.prof, step.fmt is not plan.reg_fmt,
                            self.storage) \
                if type(step) is CompiledOp and step.kern is not None else None
            why = step_reason(step.ins, step.fmt, outputs, inputs, rules, sem) \
                if sem is not None \
                else f"{step.ins.opcode.value} runs on the numpy engine (not compiled yet)"
            if why is None:
                assert sem is not None   # step_reason admits only traced steps
                run.append(step)
                sems.append(sem)
                self.jit_steps += step.index not in seen
            else:
                close()
                units.append(("numpy", step))
                if step.index not in seen:
                    self.numpy_steps.append([step.line, step.ins.opcode.value, why])
            seen.add(step.index)
        close()
        return units

    def program(self, arrays: TileArrays) -> FlowProgram:
        """The walker's tree with the compiled runs in place."""
        def units_of(steps: list[Step]) -> list[Unit]:
            out: list[Unit] = []
            for kind, item in self.plans[id(steps)]:
                if kind == "jit":
                    index, run = item
                    out.append(CompiledRun(run, index, arrays))
                else:
                    out.append(item)
            return out
        return self.flow.with_units(units_of)
