"""Per-lane flow control for vs_2_x, ps_2_x, vs_3_0 and ps_3_0: execution masks.

SM2 programs keep the static schedule of flow.py.  The later models branch per lane
(``if_comp``, ``if p0.x``, ``break_comp``, ``breakp``, ``callnz l#, p0.x``) and predicate
writes component by component, so the program is compiled once per run into a tree of nodes
(straight runs of steps, if, rep/loop, break, call) and each tile walks that tree with the
set of lanes still running (the *mask*):

* ``True``: every lane of the tile.  Steps run as straight code: no masked stores, no
  gathers.  A branch every lane takes the same way stays ``True`` on its taken side and the
  other side is skipped, so a uniform branch costs one comparison over the lanes.
* ``False``: no lane; the node is skipped (no texture work, no writes, nothing counted).
* a bool array with both values: the lanes really diverge.  A step then runs over the tile
  and its destination rows are put back where the mask is off (``np.copyto(where=)``); a
  texture lookup samples only the masked lanes; ``texkill`` and ``a0``/``p0`` writes are
  masked the same way.  So lanes whose mask is off write nothing and do no texture work.

Semantics (D3D9 "Flow Control" pages of the asm reference, docs/shader-models.md):
``if``/``else`` splits the mask; ``break`` takes the lanes that run it out of the innermost
loop until its ``endloop``/``endrep``; a loop runs i#.x passes (``loop`` counts aL from i#.y by
i#.z; aL is uniform, saved and restored around nested loops) and stops early once every lane
has left it; ``call``/``callnz`` runs the routine with the lanes whose condition holds;
``ret`` ends the routine (the validator allows it only outside blocks).  Comparisons are
IEEE: each is false on NaN except ``ne``.  ``p0`` starts all false; temps and outputs start
at 0 in every tile, so a lane that skipped the only write of a register reads 0.

The executed-instruction cap (``MAX_EXECUTED``) counts per lane the instructions that lane
ran (flow instructions and every loop pass included): a lane that left a loop stops
counting.  Call nesting deeper than the profile's limit (a recursive routine) is an error
located at the call.
"""
from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from ..diagnostics import Diagnostic, ShaderError
from ..ir import Instruction, Opcode, RegisterFile, Src
from .flow import MAX_EXECUTED
from .kernels import COMPARE, select
from .operands import ConstantFile, Reader, TileState, make_reader
from .step import Step
from .texturing import KillOp, TextureOp

if TYPE_CHECKING:
    from ..ir import Register
    from .trace import Tracer

# True: all lanes; False: none; a (n,) bool array holding both values: those lanes
Mask = bool | np.ndarray
# a branch condition: a Python bool (b#, or a value every lane shares) or (n,) bool lanes
Condition = Callable[[TileState], Mask]


def narrow(mask: Mask, cond: Mask) -> Mask:
    """``mask & cond``, normalised to True/False when it holds for every lane or none."""
    if cond is False or mask is False:
        return False
    if cond is True:
        return mask
    both = cond if mask is True else (mask & cond)
    if not both.any():
        return False
    if mask is True and both.all():
        return True
    return both


def negate(cond: Mask) -> Mask:
    if isinstance(cond, bool):
        return not cond
    return ~cond


def union(a: Mask, b: Mask) -> Mask:
    if a is True or b is True:
        return True
    if a is False:
        return b
    if b is False:
        return a
    both = a | b
    return True if both.all() else both


def _lanes(value: Any, n: int) -> Mask:
    """A comparison's result as a Mask: shared values become a Python bool."""
    v = np.asarray(value)
    if v.size == 1:
        return bool(v.reshape(-1)[0])
    return np.broadcast_to(v, (n,))


# -- the compiled tree -----------------------------------------------------------------------

class Run:
    """Consecutive steps that another engine runs as one unit (the compiled engine's
    kernels, jit/flow.py).  ``run(st, mask)`` runs them for the lanes of ``mask`` (True:
    every lane) as the walker runs steps: a step without a predicate writes every lane
    (in a split the walker blends the lanes off the mask back afterwards), a predicated
    one only the lanes of the mask whose predicate holds."""

    def __init__(self, steps: list[Step]) -> None:
        self.steps = steps

    def run(self, st: TileState, mask: Mask) -> None:
        raise NotImplementedError  # each engine's units run their own way


Unit = Step | Run


class Straight:
    """Consecutive non-flow steps; ``units`` run them (the steps themselves, or runs of
    them another engine compiled)."""

    def __init__(self, steps: list[Step], units: Sequence[Unit] | None = None) -> None:
        self.steps = steps
        self.units: Sequence[Unit] = steps if units is None else units
        self.predicated = any(s.ins.predicate is not None for s in steps)


class If:
    def __init__(self, ins: Instruction, cond: Condition, then: list[Node],
                 other: list[Node]) -> None:
        self.ins, self.cond, self.then, self.other = ins, cond, then, other


class Loop:
    """rep i# (``counter`` False) or loop aL, i#."""

    def __init__(self, ins: Instruction, ints: tuple[int, ...], body: list[Node]) -> None:
        self.ins = ins
        self.counter = ins.opcode is Opcode.LOOP
        self.passes = max(0, int(ints[0]))
        self.start, self.step = int(ints[1]), int(ints[2])
        self.body = body


class Break:
    def __init__(self, ins: Instruction, cond: Condition | None) -> None:
        self.ins, self.cond = ins, cond


class Call:
    def __init__(self, ins: Instruction, label: int, cond: Condition | None) -> None:
        self.ins, self.label, self.cond = ins, label, cond


Node = Straight | If | Loop | Break | Call


class FlowProgram:
    """The program as a tree of nodes: ``main`` and one routine per label."""

    def __init__(self, instructions: Sequence[Instruction], steps: dict[int, Step],
                 ints: dict[int, tuple[int, ...]], bools: dict[int, bool],
                 consts: ConstantFile, input_reads: dict[Register, set[int]],
                 call_depth: int) -> None:
        self.instructions = instructions
        self.steps = steps
        self.ints, self.bools = ints, bools
        self.consts, self.input_reads = consts, input_reads
        self.call_depth = call_depth
        self.routines: dict[int, list[Node]] = {}
        self.main, _ = self._block(0)
        for pc, ins in enumerate(instructions):
            if ins.opcode is Opcode.LABEL:
                self.routines[ins.srcs[0].register.index], _ = self._block(pc + 1)

    # -- compile ---------------------------------------------------------------------------
    def _block(self, pc: int) -> tuple[list[Node], int]:
        """Nodes from ``pc`` up to the instruction that closes the block (else, endif,
        endrep, endloop, ret, label or the end), and that instruction's index."""
        nodes: list[Node] = []
        run: list[Step] = []
        code = self.instructions

        def flush() -> None:
            if run:
                nodes.append(Straight(list(run)))
                run.clear()

        while pc < len(code):
            ins = code[pc]
            op = ins.opcode
            if op in (Opcode.ELSE, Opcode.ENDIF, Opcode.ENDREP, Opcode.ENDLOOP, Opcode.RET,
                      Opcode.LABEL):
                break
            if op in (Opcode.IF, Opcode.IFC):
                flush()
                then, end = self._block(pc + 1)
                other: list[Node] = []
                if code[end].opcode is Opcode.ELSE:
                    other, end = self._block(end + 1)
                nodes.append(If(ins, self._condition(ins), then, other))
                pc = end + 1
            elif op in (Opcode.REP, Opcode.LOOP):
                flush()
                body, end = self._block(pc + 1)
                reg = ins.srcs[0 if op is Opcode.REP else 1].register.index
                nodes.append(Loop(ins, tuple(self.ints.get(reg, (0, 0, 0, 0))), body))
                pc = end + 1
            elif op in (Opcode.BREAK, Opcode.BREAKC, Opcode.BREAKP):
                flush()
                nodes.append(Break(ins, None if op is Opcode.BREAK else self._condition(ins)))
                pc += 1
            elif op in (Opcode.CALL, Opcode.CALLNZ):
                flush()
                cond = self._bool_operand(ins.srcs[1]) if op is Opcode.CALLNZ else None
                nodes.append(Call(ins, ins.srcs[0].register.index, cond))
                pc += 1
            else:
                if pc in self.steps:
                    run.append(self.steps[pc])
                pc += 1
        flush()
        return nodes, pc

    def _condition(self, ins: Instruction) -> Condition:
        op = ins.opcode
        if op in (Opcode.IFC, Opcode.BREAKC):
            assert ins.comparison is not None  # if_comp and break_comp carry one
            compare = COMPARE[ins.comparison]
            left, right = (self._scalar(s) for s in ins.srcs[:2])
            return lambda st: _lanes(compare(left(st)[0], right(st)[0]), st.n)
        return self._bool_operand(ins.srcs[0])

    def _scalar(self, src: Src) -> Reader:
        # a replicate swizzle: result position 0 holds the one component read
        return make_reader(src, (0,), self.consts, None, self.input_reads)

    def _bool_operand(self, src: Src) -> Condition:
        """b# (static: one Python bool) or p0.c / !p0.c (per lane)."""
        if src.register.file is RegisterFile.PREDICATE:
            comp, neg = src.swizzle.components[0], src.negate

            def predicate(st: TileState) -> Mask:
                if st.p0 is None:
                    return neg  # p0 starts all false
                row = st.p0[comp]
                # a copy: the branch may run a setp that rewrites p0 before the else side
                return ~row if neg else row.copy()
            return predicate
        value = bool(self.bools.get(src.register.index, False)) != src.negate
        return lambda st: value

    def with_units(self, units_of: Callable[[list[Step]], Sequence[Unit]]) -> FlowProgram:
        """The same tree, each straight run's steps run by ``units_of(steps)``."""
        twin = copy.copy(self)
        twin.main = _with_units(self.main, units_of)
        twin.routines = {k: _with_units(v, units_of) for k, v in self.routines.items()}
        return twin

    def straights(self) -> list[Straight]:
        """Every straight run of the tree, main's first."""
        out: list[Straight] = []
        for nodes in [self.main, *self.routines.values()]:
            _collect(nodes, out)
        return out

    # -- run -------------------------------------------------------------------------------
    def run(self, st: TileState, tracer: Tracer | None = None) -> None:
        _Walk(self, st, tracer).block(self.main, True)


def _with_units(nodes: list[Node], units_of: Callable[[list[Step]], Sequence[Unit]]
                ) -> list[Node]:
    out: list[Node] = []
    for node in nodes:
        if isinstance(node, Straight):
            out.append(Straight(node.steps, units_of(node.steps)))
        elif isinstance(node, If):
            out.append(If(node.ins, node.cond, _with_units(node.then, units_of),
                          _with_units(node.other, units_of)))
        elif isinstance(node, Loop):
            twin = copy.copy(node)
            twin.body = _with_units(node.body, units_of)
            out.append(twin)
        else:
            out.append(node)
    return out


def _collect(nodes: list[Node], out: list[Straight]) -> None:
    for node in nodes:
        if isinstance(node, Straight):
            out.append(node)
        elif isinstance(node, If):
            _collect(node.then, out)
            _collect(node.other, out)
        elif isinstance(node, Loop):
            _collect(node.body, out)


class _Walk:
    """One tile's walk over the tree: the loop frames, the counts, the call depth."""

    def __init__(self, prog: FlowProgram, st: TileState, tracer: Tracer | None) -> None:
        self.prog = prog
        self.st = st
        self.tracer = tracer
        self.step_no = 0
        self.executed = 0                         # instructions every lane ran
        self.lane_executed: np.ndarray | None = None  # and those only some lanes ran
        self.broken: list[Mask] = []              # per open loop: the lanes that left it
        self.loops: list[Instruction] = []
        self.depth = 0

    def count(self, mask: Mask, k: int) -> None:
        if mask is True:
            self.executed += k
        elif mask is not False:
            if self.lane_executed is None:
                self.lane_executed = np.zeros(self.st.n, np.int64)
            self.lane_executed += mask * k

    def check(self, at: Instruction) -> None:
        most = self.executed + (int(self.lane_executed.max())
                                if self.lane_executed is not None else 0)
        if most > MAX_EXECUTED:
            _over_cap(self.loops[0] if self.loops else at)

    def block(self, nodes: list[Node], mask: Mask) -> Mask:
        """Run ``nodes`` for the lanes of ``mask``; the lanes that reach the end."""
        for node in nodes:
            if mask is False:
                return False
            if isinstance(node, Straight):
                self.straight(node, mask)
            elif isinstance(node, If):
                self.count(mask, 1)
                cond = node.cond(self.st)
                taken = narrow(mask, cond)
                left = narrow(mask, negate(cond)) if taken is not mask else False
                done = self.block(node.then, taken)
                mask = union(done, self.block(node.other, left))
            elif isinstance(node, Loop):
                mask = self.loop(node, mask)
            elif isinstance(node, Break):
                self.count(mask, 1)
                leaving = mask if node.cond is None else narrow(mask, node.cond(self.st))
                self.broken[-1] = union(self.broken[-1], leaving)
                mask = False if leaving is mask else narrow(mask, negate(leaving))
            else:
                mask = self.call(node, mask)
        return mask

    def loop(self, node: Loop, mask: Mask) -> Mask:
        st = self.st
        self.count(mask, 1)
        saved = st.aL
        counter = node.start
        self.broken.append(False)
        self.loops.append(node.ins)
        for _ in range(node.passes):
            if node.counter:
                st.aL = counter
            mask = self.block(node.body, mask)
            self.count(mask, 1)          # the endloop/endrep of this pass
            self.check(node.ins)
            if mask is False:
                break
            counter += node.step
        self.loops.pop()
        st.aL = saved
        return union(mask, self.broken.pop())

    def call(self, node: Call, mask: Mask) -> Mask:
        self.count(mask, 1)
        running = mask if node.cond is None else narrow(mask, node.cond(self.st))
        if running is False:
            return mask
        if self.depth >= self.prog.call_depth:
            raise ShaderError(Diagnostic(
                f"calls nest deeper than the {self.prog.call_depth} levels the profile allows "
                "(a routine that calls itself?), here", node.ins.span, "call-depth"))
        self.depth += 1
        broken, self.broken = self.broken, []   # a routine has no loop of its caller's to leave
        done = self.block(self.prog.routines[node.label], running)
        self.broken = broken
        self.depth -= 1
        self.count(done, 1)                      # its ret
        self.check(node.ins)
        # lanes that skipped the call continue with those that returned from it
        return union(done, narrow(mask, negate(running)) if running is not mask else False)

    def straight(self, node: Straight, mask: Mask) -> None:
        st = self.st
        if mask is True and not node.predicated and self.tracer is None:
            for unit in node.units:
                if isinstance(unit, Run):
                    unit.run(st, True)
                else:
                    unit(st)
            self.executed += len(node.steps)
            return
        if mask is True or self.tracer is not None:
            for step in node.units:
                if isinstance(step, Run):
                    step.run(st, mask)
                    continue
                lanes = _write_masks(step, st, mask)
                if lanes is not None:
                    self.execute(step, lanes)
        elif mask is not False:
            self.diverged(node, mask)
        self.count(mask, len(node.steps))

    def diverged(self, node: Straight, mask: np.ndarray) -> None:
        """A straight run for some lanes: what the run writes is saved once, the steps run
        over the tile (lookups and kills only for the masked lanes), and the saved values
        are blended back where the mask is off once at the end.  Lanes off the mask may
        compute garbage in between; it never leaves the run."""
        st = self.st
        saved: dict[tuple[Any, int, int], tuple[np.ndarray, int, np.ndarray]] = {}
        for step in node.steps:
            for key, rows, c in _places(step, st):
                if key not in saved:
                    saved[key] = (rows, c, rows[c].copy())
        everywhere: list[Mask] = [mask] * 4
        for unit in node.units:
            if isinstance(unit, Run):
                unit.run(st, mask)
                continue
            step = unit
            if step.ins.predicate is None:
                masked_apply(step, st, everywhere, None, restore=False)
            else:
                lanes = _write_masks(step, st, mask)
                if lanes is not None:
                    masked_apply(step, st, lanes, None)
        for rows, c, old in saved.values():
            # a bit blend: np.copyto(where=) branches per lane and mispredicts on masks
            rows[c][...] = select(mask, rows[c], old)

    def execute(self, step: Step, lanes: list[Mask]) -> None:
        st = self.st
        tracer = self.tracer
        if tracer is not None:
            # the traced lanes this step runs for (a lane off the mask shows no step)
            running = _any_lane(lanes)
            everyone = tracer.local
            tracer.local = [(g, i) for g, i in everyone
                            if running is True or (running is not False and running[i])]
            try:
                srcs = step.read(st)
                captured = tracer.capture(step, st, srcs)
                masked_apply(step, st, lanes, srcs)
                if tracer.local:
                    tracer.record(self.step_no, step, st, captured, st.aL)
                    self.step_no += 1
            finally:
                tracer.local = everyone
            return
        masked_apply(step, st, lanes, None)


def _any_lane(lanes: list[Mask]) -> Mask:
    out = lanes[0]
    for m in lanes[1:]:
        out = union(out, m)
    return out


def _write_masks(step: Step, st: TileState, mask: Mask) -> list[Mask] | None:
    """Per destination component, the lanes that may write (the lane mask and the
    predicate); None when no lane writes anything."""
    pred = step.ins.predicate
    if pred is None:
        return [mask] * 4
    comps = pred.swizzle.components
    lanes: list[Mask] = []
    for c in range(4):
        if st.p0 is None:
            cond: Mask = pred.negate
        else:
            row = st.p0[comps[c]]
            cond = ~row if pred.negate else row.copy()  # (a predicated setp rewrites p0)
        lanes.append(narrow(mask, cond))
    if all(m is False for m in lanes):
        return None
    return lanes


def _places(step: Step, st: TileState) -> list[tuple[tuple[Any, int, int], np.ndarray, int]]:
    """(key, register rows, component) for each component a step may write; the key
    (file, index, component) names the place."""
    ins = step.ins
    dst = ins.dst
    if dst is None:
        return []
    comps = range(4) if isinstance(step, TextureOp) else dst.mask.components
    reg = dst.register
    file = reg.file
    regs: list[tuple[Any, np.ndarray]]
    if file is RegisterFile.TEMP:
        regs = [(reg, st.temps[reg.index])]
    elif file is RegisterFile.ADDR:
        if st.a0 is None:
            st.a0 = np.zeros((4, st.n), np.int32)
        regs = [(reg, st.a0)]
    elif file is RegisterFile.PREDICATE:
        if st.p0 is None:
            st.p0 = np.zeros((4, st.n), bool)
        regs = [(reg, st.p0)]
    elif dst.relative is not None:
        regs = [(r, rows) for r, rows in st.outputs.items() if r.file is file]
    else:
        regs = [(reg, st.outputs[reg])] if reg in st.outputs else []
    return [((r.file, r.index, c), rows, c) for r, rows in regs for c in comps]


def masked_apply(step: Step, st: TileState, lanes: list[Mask], srcs: Any,
                 restore: bool = True) -> None:
    """Run ``step`` so that component c of its destination changes only in ``lanes[c]``
    (``restore`` False: the caller puts the destination back itself; lookups and kills are
    still limited to the lanes)."""
    if all(m is True for m in lanes):
        step.apply(st, step.read(st) if srcs is None else srcs)
        return
    if srcs is None:
        srcs = step.read(st)
    if isinstance(step, KillOp):
        # texkill under a mask: a lane dies if a component it may test is negative
        s = srcs[0]
        kill: Any = False
        for c in range(4):
            if lanes[c] is not False:
                neg = np.broadcast_to(s[c] < 0, (st.n,))
                kill = kill | (neg if lanes[c] is True else (neg & lanes[c]))
        if kill is not False:
            st.killed = kill.copy() if st.killed is None else (st.killed | kill)
        return
    saved = [(rows, c, rows[c].copy()) for _, rows, c in _places(step, st)
             if lanes[c] is not True] if restore else []
    texture = getattr(step, "texture", None) if isinstance(step, TextureOp) else None
    if isinstance(step, TextureOp) and texture is not None:
        step.texture = _LanesOf(texture, _any_lane(lanes))  # type: ignore[assignment]
        try:
            step.apply(st, srcs)
        finally:
            step.texture = texture
    else:
        step.apply(st, srcs)
    for rows, c, old in saved:
        keep = lanes[c]
        if keep is False:
            rows[c][...] = old
        else:
            # a bit blend: np.copyto(where=) branches per lane and mispredicts on masks
            rows[c][...] = select(keep, rows[c], old)


class _LanesOf:
    """A texture that samples only some lanes (the others read 0): what a texture step
    sees while lanes diverge, so masked-off lanes do no texture work."""

    def __init__(self, texture: Any, lanes: Mask) -> None:
        self._texture = texture
        self._idx = None if lanes is True else np.flatnonzero(lanes)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._texture, name)

    def sample(self, coords: Any, lod: Any = None, **kw: Any) -> np.ndarray:
        idx = self._idx
        if idx is None:
            return np.asarray(self._texture.sample(coords, lod=lod, **kw))
        c = np.asarray(coords)
        n = c.shape[0]
        if lod is not None:
            lod = np.asarray(lod)
            if lod.ndim and lod.shape[0] == n:
                lod = lod[idx]
        part = np.asarray(self._texture.sample(c[idx], lod=lod, **kw))
        out = np.zeros((n,) + part.shape[1:], part.dtype, order="F")
        out[idx] = part
        return out


def _over_cap(ins: Instruction) -> NoReturn:
    raise ShaderError(Diagnostic(
        f"with these i#/b# values and inputs some lane executes more than {MAX_EXECUTED} "
        "instructions (every instruction and every loop pass counts; the limit is "
        f"MaxVShaderInstructionsExecuted), here in this {ins.opcode.value}", ins.span,
        "executed-limit"))
