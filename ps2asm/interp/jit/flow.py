"""vs_2_x, ps_2_x, vs_3_0 and ps_3_0 on the compiled engine: the flow walker's straight
runs as compiled segments, and what those models add to an instruction in compiled code.

The numpy engine's walker (interp/divergent.py) stays the one implementation of flow
control: masks, splits and their blends, loops and aL, break, call/ret, the executed
instruction cap and the call-depth refusal.  Each straight run of its tree is cut here like
an SM2 schedule (codegen.py): every maximal run of compilable steps one generated function,
the other steps the numpy engine's closures between them.  The walker runs a compiled run
(``CompiledRun``) for all lanes or for a split's mask; a uniform branch (``if b#``,
``rep i#``) needs no mask at all.

The functions of a flow program take, besides the SM2 arguments, ``A`` (4, n) int32 (a0),
``P`` (4, n) bool (p0), ``M`` (n,) bool with ``masked`` (the split's lanes, 0: all) and
``aL``.  An instruction using one of these is written by ``instruction`` below; any other
by codegen's own writer.  What they do, exactly as the numpy engine (operands.py,
engine.py, divergent.py):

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

from collections.abc import Callable, Iterable, Sequence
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
    components_read,
    format_instruction,
)
from ..divergent import FlowProgram, Mask, Run, Unit
from ..engine import CompiledOp
from . import codegen
from .codegen import Rules, Segment
from .trace import Semantics, TraceError, trace_instruction

if TYPE_CHECKING:
    from ...numerics.formats import Format
    from ..engine import Plan
    from ..operands import TileState
    from ..step import Step

__all__ = ["FLOW_OPCODES", "FLOW_VARIANT", "FlowLayout", "CompiledRun", "step_reason",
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

def _row(rows: dict[str, str], view: str, w: codegen._Writer) -> str:
    return codegen._row(rows, view, w)


def _slot(file: RegisterFile, index: str, regs: Sequence[object]) -> str:
    """An expression: the position among ``regs`` of the register of ``file`` whose index
    is the value of ``index``, or -1."""
    expr = "-1"
    for k, reg in reversed(list(enumerate(regs))):
        if isinstance(reg, Register) and reg.file is file:
            expr = f"({k} if {index} == {reg.index} else {expr})"
    return expr


def _load(src: Src, comp: int, inputs: Sequence[object], const_size: int,
          rows: dict[str, str], w: codegen._Writer) -> tuple[list[str], str]:
    """(lane-loop lines, then the expression) of one source component, negate included."""
    neg = "-" if src.negate else ""
    reg = src.register
    rel = src.relative
    if rel is None:
        return [], f"{neg}{codegen._operand(reg, comp, inputs, const_size, rows, w)}"
    base = reg.index
    by_loop = rel.register.file is RegisterFile.LOOP
    if reg.file is RegisterFile.CONST:
        if by_loop:   # one row for the block: +0 outside the file, negated or not
            j = f"aL + {base}"
            return [], _row(rows, f"({neg}C[{j}, {comp}] if 0 <= {j} < {const_size} "
                                  "else ZERO)", w)
        a = _row(rows, f"A[{rel.component}, lo:hi]", w)
        return [f"j = np.int64({a}[i]) + {base}"], \
            f"{neg}(C[j, {comp}] if 0 <= j < {const_size} else ZERO)"
    # v[aL + n] / v[a0.c + n]: the loaded input the index names, +0 where there is none
    if by_loop:
        k = _row(rows, _slot(reg.file, f"aL + {base}", inputs), w)
        return [], f"({neg}I[{k}, {comp}, lo + i] if {k} >= 0 else ZERO)"
    a = _row(rows, f"A[{rel.component}, lo:hi]", w)
    return [f"j = np.int64({a}[i]) + {base}", f"k = {_slot(reg.file, 'j', inputs)}"], \
        f"({neg}I[k, {comp}, lo + i] if k >= 0 else ZERO)"


def instruction(ins: Instruction, sem: Semantics, prefix: str, inputs: Sequence[object],
                outputs: Sequence[object], const_size: int, w: codegen._Writer
                ) -> Iterable[tuple[str, str]]:
    """The lines of one instruction in a flow program's function; the helpers they call."""
    op = ins.opcode
    traced = None if op is Opcode.SETP else trace_instruction(ins, sem, prefix)
    if not uses_flow_registers(ins):
        assert traced is not None   # (setp uses p0)
        codegen._instruction(ins, traced, inputs, outputs, const_size, w)
        return traced.helpers
    info = INSTRUCTIONS[op]
    assert ins.dst is not None   # step_reason admits only writing instructions
    mask = ins.dst.mask.components
    w(2, f"# {format_instruction(ins)}")
    rows: dict[str, str] = {}
    loads: list[str] = []

    def widen(text: str) -> str:   # setp compares the registers' own values
        return text if traced is None else f"np.{traced.compute}({text})"
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        comps = components_read(info, k, mask)
        if role is Role.MATRIX:   # rows index, index + 1, ...: no swizzle, no negate
            for r in range(info.matrix_rows):
                reg = Register(src.register.file, src.register.index + r)
                for p in comps:
                    text = codegen._operand(reg, p, inputs, const_size, rows, w)
                    loads.append(f"m{k}_{r}_{p} = {widen(text)}")
            continue
        if role not in (Role.VALUE, Role.SCALAR):
            continue
        swz = src.swizzle.components
        for p in comps:
            lines, expr = _load(src, swz[p], inputs, const_size, rows, w)
            loads += lines + [f"s{k}_{p} = {widen(expr)}"]
    guards = _guards(ins, rows, w)
    place = _places(ins, outputs, rows, w)
    w(2, "for i in range(hi - lo):")
    for line in loads + guards:
        w(3, line)
    if traced is None:
        assert ins.comparison is not None   # setp_comp carries one
        cmp = _COMPARE[ins.comparison]
        done = [(c, f"(s0_{c} {cmp} s1_{c})") for c in mask]
    else:
        for line in traced.lines:
            w(3, line)
        done = list(traced.results)
        if op is Opcode.MOVA:
            done = [(c, _mova(expr, c, w)) for c, expr in done]
    for c, expr in done:   # every component computed before any is written
        w(3, f"d_{c} = {expr}")
    for c, _ in done:
        depth = 3
        if guards:
            w(3, f"if g_{c}:")
            depth = 4
        place(c, depth)
    return () if traced is None else traced.helpers


def _mova(value: str, c: int, w: codegen._Writer) -> str:
    """kernels.mova_round in scalar code: the int32 for a0.c."""
    w(3, f"x = np.float64({value})")
    w(3, "if x != x:")
    w(4, f"m_{c} = 0")
    w(3, "else:")
    w(4, "r = math.floor(abs(x) + 0.5)")
    w(4, "if x < 0.0:")
    w(5, "r = -r")
    w(4, f"if r >= {float(INT32_MAX)!r}:")
    w(5, f"m_{c} = {INT32_MAX}")
    w(4, f"elif r <= {float(INT32_MIN)!r}:")
    w(5, f"m_{c} = {INT32_MIN}")
    w(4, "else:")
    w(5, f"m_{c} = int(r)")
    return f"np.int32(m_{c})"


def _guards(ins: Instruction, rows: dict[str, str], w: codegen._Writer) -> list[str]:
    """Lane-loop lines setting g_c, whether component c is written: p0's component (read
    before anything is written) and the split's lanes; none without a predicate."""
    pred = ins.predicate
    if pred is None:
        return []
    assert ins.dst is not None   # predicated instructions write
    m = _row(rows, "M[lo:hi]", w)
    lines = [f"gm = masked == 0 or {m}[i]"]
    comps = pred.swizzle.components
    for c in ins.dst.mask.components:
        p = _row(rows, f"P[{comps[c]}, lo:hi]", w)
        test = f"not {p}[i]" if pred.negate else f"{p}[i]"
        lines.append(f"g_{c} = gm and {test}")
    return lines


def _places(ins: Instruction, outputs: Sequence[object], rows: dict[str, str],
            w: codegen._Writer) -> Callable[[int, int], None]:
    """``place(c, depth)``: writes the line(s) storing d_c where the destination says."""
    assert ins.dst is not None   # step_reason admits only writing instructions
    dst = ins.dst
    reg = dst.register
    rel = dst.relative
    if rel is not None:   # o[aL + n] / o[a0.c + n]: the output the index names, if any
        named = [(k, o) for k, o in enumerate(outputs)
                 if isinstance(o, Register) and o.file is reg.file]
        a = ""
        if rel.register.file is RegisterFile.LOOP:
            w(2, f"jw = aL + {reg.index}")
        else:
            a = _row(rows, f"A[{rel.component}, lo:hi]", w)
        outs = {(k, c): _row(rows, f"o{k}[{c}, lo:hi]", w)
                for k, _ in named for c in dst.mask.components}

        def relative(c: int, d: int) -> None:
            if rel.register.file is not RegisterFile.LOOP:
                w(d, f"jw = np.int64({a}[i]) + {reg.index}")
            for n, (k, o) in enumerate(named):
                w(d, f"{'if' if n == 0 else 'elif'} jw == {o.index}:")
                w(d + 1, f"{outs[(k, c)]}[i] = d_{c}")
        return relative
    if reg.file is RegisterFile.TEMP:
        def view(c: int) -> str: return f"T[{reg.index}, {c}, lo:hi]"
    elif reg.file is RegisterFile.ADDR:
        def view(c: int) -> str: return f"A[{c}, lo:hi]"
    elif reg.file is RegisterFile.PREDICATE:
        def view(c: int) -> str: return f"P[{c}, lo:hi]"
    else:
        slot = list(outputs).index(reg)

        def view(c: int) -> str: return f"o{slot}[{c}, lo:hi]"
    views = {c: _row(rows, view(c), w) for c in dst.mask.components}

    def plain(c: int, d: int) -> None:
        w(d, f"{views[c]}[i] = d_{c}")
    return plain


FLOW_VARIANT = codegen.Variant(
    "int32[:, ::1], boolean[:, ::1], boolean[::1], int64, int64", "A, P, M, masked, aL",
    instruction)


# -- the walker's units ---------------------------------------------------------------------

class TileArrays:
    """The arrays the compiled functions of one run see, for the tile being walked."""

    def __init__(self, table: np.ndarray,
                 spread: Callable[[Callable[..., None], int, tuple[Any, ...]], None]) -> None:
        self.table = table
        self.spread = spread   # runs fn(start, stop, *args) over a tile's lanes, in parts
        self.temps = self.inputs = np.zeros((0, 4, 0), np.float32)
        self.a0 = np.zeros((4, 0), np.int32)
        self.p0 = np.zeros((4, 0), bool)
        self.everyone = np.zeros(0, bool)
        self.rows: list[np.ndarray] = []

    def bind(self, st: TileState, temps: np.ndarray, inputs: np.ndarray,
             rows: list[np.ndarray]) -> None:
        """This tile's arrays; a0 and p0 start at 0 (what the numpy engine reads from a
        register not yet written) and stay the state's own."""
        n = st.n
        self.temps, self.inputs, self.rows = temps, inputs, rows
        if self.a0.shape[1] != n:
            self.a0 = np.zeros((4, n), np.int32)
            self.p0 = np.zeros((4, n), bool)
            self.everyone = np.zeros(n, bool)
        else:
            self.a0.fill(0)
            self.p0.fill(False)
        st.a0, st.p0 = self.a0, self.p0


class CompiledRun(Run):
    """Steps of a straight run that one generated function runs."""

    def __init__(self, steps: list[Step], fn: Callable[..., None], arrays: TileArrays) -> None:
        super().__init__(steps)
        self.fn = fn
        self.arrays = arrays

    def run(self, st: TileState, mask: Mask) -> None:
        t = self.arrays
        if mask is True:
            lanes, masked = t.everyone, 0
        else:   # (a mask may be a read-only view: the signature takes writable arrays)
            lanes, masked = np.require(mask, bool, ["C", "W"]), 1
        t.spread(self.fn, st.n, (t.temps, t.inputs, t.table, t.a0, t.p0, lanes, masked,
                                 st.aL or 0, *t.rows))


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

    def program(self, module: Any, arrays: TileArrays) -> FlowProgram:
        """The walker's tree with the compiled runs in place."""
        def units_of(steps: list[Step]) -> list[Unit]:
            out: list[Unit] = []
            for kind, item in self.plans[id(steps)]:
                if kind == "jit":
                    index, run = item
                    out.append(CompiledRun(run, getattr(module, self.segments[index].name),
                                           arrays))
                else:
                    out.append(item)
            return out
        return self.flow.with_units(units_of)
