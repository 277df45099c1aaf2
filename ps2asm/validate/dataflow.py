"""Reads of unwritten temp and a0 components, and the scope of aL, through flow control.

The state is the set of (register, component) pairs written on every path so far:
* after if/else a component counts as written only if both branches (or, without else, the
  code before the if) wrote it;
* a rep/loop body may run zero or more times, so after the block only what was written
  before it (and not made undefined inside it) counts; inside the body, the body's own
  earlier writes count;
* a subroutine is analysed at each call with the caller's state; after ``call`` its writes
  count, after ``callnz`` (conditional) they do not.  Uncalled subroutines are analysed with
  nothing written.
* ``sincos`` leaves the components of x, y, z outside its mask undefined, and ``sgn`` its two
  scratch registers: those components count as unwritten afterwards.
"""
from __future__ import annotations

from ..ir import TEXTURE_LOOKUPS, Instruction, Opcode, Register, RegisterFile, Role, undefined_after
from .flow import Block, Routine, Step, Structure
from .operands import Context, comps_text, operand_span, source_components

R = RegisterFile
_READ_ROLES = frozenset({Role.VALUE, Role.SCALAR, Role.COORD, Role.MATRIX, Role.KILL})
State = frozenset  # of (Register, component)


class DataFlow:
    def __init__(self, structure: Structure, ctx: Context):
        self.structure, self.ctx = structure, ctx
        self.analysed: set[int] = set()
        self.muted = False  # no reports while a loop's entry state is being found

    def run(self) -> None:
        self._walk(self.structure.main.body, frozenset(), in_loop=False, routine=None)
        for number, routine in self.structure.subroutines.items():
            if number not in self.analysed:
                self._walk(routine.body, frozenset(), in_loop=False, routine=routine)

    def _walk(self, nodes: list, state: State, in_loop: bool, routine: Routine | None) -> State:
        for node in nodes:
            if isinstance(node, Step):
                state = self._step(node, state, in_loop, routine)
            elif node.ins.opcode is Opcode.IF:
                then = self._walk(node.then, state, in_loop, routine)
                orelse = self._walk(node.orelse, state, in_loop, routine) \
                    if node.orelse is not None else state
                state = then & orelse
            else:
                state = self._loop(node, state, in_loop, routine)
        return state

    def _loop(self, node: Block, before: State, in_loop: bool, routine) -> State:
        """A rep/loop body runs zero or more times: its entry state is what holds before
        the loop and after every pass (found silently, then checked once)."""
        inner = in_loop or node.ins.opcode is Opcode.LOOP
        entry, muted = before, self.muted
        self.muted = True
        for _ in range(8):  # the state only shrinks (sincos/sgn), so this settles quickly
            after = before & self._walk(node.then, entry, inner, routine)
            if after == entry:
                break
            entry = after
        self.muted = muted
        return before & self._walk(node.then, entry, inner, routine)

    def _step(self, step: Step, state: State, in_loop: bool, routine) -> State:
        ins, pos = step.ins, step.position
        self._check_reads(ins, pos, state, in_loop, routine)
        if ins.opcode in (Opcode.CALL, Opcode.CALLNZ) and routine is None and ins.srcs:
            target = self.structure.subroutines.get(ins.srcs[0].register.index)
            if target is not None and target.position > pos:
                self.analysed.add(target.label)
                after = self._walk(target.body, state, in_loop, target)
                if ins.opcode is Opcode.CALL:
                    state = after
            return state
        return apply_writes(ins, state)

    def _check_reads(self, ins: Instruction, pos: int, state: State, in_loop: bool,
                     routine) -> None:
        if self.muted:
            return
        rep = self.ctx.reporter
        info = ins.info
        coord = self.ctx.coord_count(ins) if ins.opcode in TEXTURE_LOOKUPS else 2
        for i, (src, role) in enumerate(zip(ins.srcs, info.roles)):
            span = operand_span(src, ins)
            rel = src.relative
            if rel is not None and rel.register.file is R.ADDR:
                comp = rel.component
                if (Register(R.ADDR, 0), comp) not in state:
                    rep.report("uninitialized-address", f"a0.{'xyzw'[comp]} is used as an index "
                               f"before mova writes it", span, ins, pos)
            elif rel is not None and rel.register.file is R.LOOP and not in_loop:
                rep.report("loop-counter-scope", _scope_message(routine), span, ins, pos)
            if role not in _READ_ROLES or src.register.file is not R.TEMP:
                continue
            comps = source_components(ins, i, coord)
            rows = info.matrix_rows if role is Role.MATRIX else 1
            for k in range(rows):
                reg = Register(R.TEMP, src.register.index + k)
                missing = [c for c in comps if (reg, c) not in state]
                if missing:
                    rep.report("uninitialized-temp", f"{reg}.{comps_text(missing)} is read "
                               f"before it is written", span, ins, pos)


def _scope_message(routine) -> str:
    if routine is not None and routine.label is not None:
        return f"aL is read outside loop...endloop (subroutine l{routine.label} is called " \
               f"from outside a loop)"
    return "aL is read outside loop...endloop"


def apply_writes(ins: Instruction, state: State) -> State:
    """The state after ``ins`` (temps and a0 only)."""
    written = set(state) - set(undefined_after(ins))  # the table's undefined components
    dst = ins.dst
    if dst is not None and dst.register.file in (R.TEMP, R.ADDR):
        written |= {(dst.register, c) for c in dst.mask.components}
    return frozenset(written)
