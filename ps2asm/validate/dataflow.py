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

from typing import Any

from ..ir import (
    TEXTURE_LOOKUPS,
    Instruction,
    Opcode,
    Register,
    RegisterFiles,
    Roles,
    undefined_after,
)
from .flow import Block, Routine, Step, Structure
from .operands import Context, comps_text, operand_span, source_components

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
_READ_ROLES = frozenset({Roles.VALUE, Roles.SCALAR, Roles.COORD, Roles.MATRIX, Roles.KILL})
State = frozenset  # of (Register, component)
_CALLS = frozenset({Opcode.CALL, Opcode.CALLNZ})


class Summary:
    """What a piece of code does to the state, whatever it is: ``after = (before - kill) |
    gen``.  Every transfer here (writes, sincos/sgn un-writes, if/else meets, loops) acts on
    each (register, component) pair alone and is monotone, so this form is exact."""

    __slots__ = ("gen", "kill")

    def __init__(self, gen: frozenset = frozenset(), kill: frozenset = frozenset()):
        self.gen, self.kill = gen, kill

    def then(self, after: Summary) -> Summary:
        """This code followed by ``after``."""
        gen = (self.gen - after.kill) | after.gen
        return Summary(gen, (self.kill | after.kill) - gen)

    def meet(self, other: Summary) -> Summary:
        """Either this code or ``other`` (if/else): written only if written on both."""
        return Summary(self.gen & other.gen, self.kill | other.kill)

    def loop(self) -> Summary:
        """A rep/loop with this body, run zero or more times (see ``DataFlow``): it writes
        nothing for sure and un-writes what the body may un-write."""
        return Summary(frozenset(), self.kill)

    def apply(self, state: State) -> State:
        return (state - self.kill) | self.gen


def _step_summary(ins: Instruction) -> Summary:
    """The summary of one straight-line instruction, read off ``apply_writes``."""
    touched = set()
    if ins.dst is not None:
        touched |= {(ins.dst.register, c) for c in range(4)}
    for src in ins.srcs:
        touched |= {(src.register, c) for c in range(4)}
    universe = frozenset(touched)
    after = apply_writes(ins, universe)
    gen = apply_writes(ins, frozenset())
    return Summary(gen, universe - after)


class _Frame:
    """One list of nodes being walked, with the state reached so far; ``pending`` holds the
    block of ``nodes[index]`` while its body (or else branch) is walked in a frame above."""

    __slots__ = ("nodes", "index", "value", "in_loop", "pending")

    def __init__(self, nodes: list, value, in_loop: bool):
        self.nodes, self.index, self.value, self.in_loop = nodes, 0, value, in_loop
        # (phase, then-result): phase 0 then/body, 1 else
        self.pending: tuple[int, Any] | None = None


class DataFlow:
    """Each instruction is checked once per walk of the code it is in (once, or once per call
    for a subroutine), with explicit stacks: the cost is linear in the program and no Python
    recursion grows with the nesting depth.

    A rep/loop body may run zero or more times: the state on entry to it is what holds before
    the loop and after every pass, i.e. the state before minus what the body un-writes on
    some path (``Summary.kill``); the summaries of loop bodies are found first, bottom-up."""

    def __init__(self, structure: Structure, ctx: Context):
        self.structure, self.ctx = structure, ctx
        self.analysed: set[int] = set()
        self.loop_summaries: dict[int, Summary] = {}  # id(Block) -> summary of its body
        self.routine_summaries: dict[int, Summary] = {}  # label -> summary of the routine

    def run(self) -> None:
        for number, routine in self.structure.subroutines.items():
            self._summarize_loops(routine.body, None)
            self.routine_summaries[number] = self._summarize(routine.body, None)
        self._summarize_loops(self.structure.main.body, self.structure.main)
        self._walk(self.structure.main.body, frozenset(), in_loop=False, routine=None)
        for number, routine in self.structure.subroutines.items():
            if number not in self.analysed:
                self._walk(routine.body, frozenset(), in_loop=False, routine=routine)

    # -- summaries ---------------------------------------------------------------------
    def _summarize_loops(self, nodes: list, main) -> None:
        """Summaries of every rep/loop body in ``nodes``, innermost first."""
        order: list[Block] = []
        todo = [nodes]
        while todo:
            for node in todo.pop():
                if isinstance(node, Block):
                    if node.ins.opcode is not Opcode.IF:
                        order.append(node)
                    todo.append(node.then)
                    if node.orelse is not None:
                        todo.append(node.orelse)
        # a body is visited after every block that contains it, so reversed order puts
        # inner loops before the loops around them
        for block in reversed(order):
            self.loop_summaries[id(block)] = self._summarize(block.then, main)

    def _summarize(self, nodes: list, main) -> Summary:
        def step(summary: Summary, node: Step, in_loop: bool) -> Summary:
            return summary.then(self._call_summary(node) if main is not None
                                else _step_summary(node.ins))

        def enter_loop(summary: Summary, block: Block, in_loop: bool):
            return summary.then(self.loop_summaries[id(block)].loop()), False

        return self._run(nodes, Summary(), False, step, Summary.meet, enter_loop,
                         Summary.meet)

    def _call_summary(self, node: Step) -> Summary:
        """A step of main: a forward ``call`` does what its routine does."""
        ins = node.ins
        if ins.opcode in _CALLS and ins.srcs:
            target = self.structure.subroutines.get(ins.srcs[0].register.index)
            if target is not None and target.position > node.position:
                assert target.label is not None  # only main has no label
                return self.routine_summaries[target.label] if ins.opcode is Opcode.CALL \
                    else Summary()
        return _step_summary(ins)

    # -- the checking walk -------------------------------------------------------------
    def _walk(self, nodes: list, state: State, in_loop: bool, routine: Routine | None) -> State:
        def step(state: State, node: Step, in_loop: bool) -> State:
            return self._step(node, state, in_loop, routine)

        def enter_loop(state: State, block: Block, in_loop: bool):
            return self._loop_entry(block, state), True

        return self._run(nodes, state, in_loop, step, frozenset.__and__, enter_loop,
                         frozenset.__and__)

    def _loop_entry(self, block: Block, before: State) -> State:
        return before - self.loop_summaries[id(block)].kill

    @staticmethod
    def _run(nodes, value, in_loop, step, meet, enter_loop, leave_loop):
        """Walk ``nodes`` with an explicit stack.  ``step(value, step, in_loop)`` is one
        instruction; an if's branches start from the same value and ``meet`` at endif;
        ``enter_loop(value, block, in_loop)`` gives (entry, walk the body?) and, when the body
        is walked, ``leave_loop(before, after the body)`` is the value after the block (when
        it is not, the entry is already the value after the block)."""
        stack = [_Frame(nodes, value, in_loop)]
        while True:
            frame = stack[-1]
            if frame.index == len(frame.nodes):
                stack.pop()
                if not stack:
                    return frame.value
                parent = stack[-1]
                block = parent.nodes[parent.index]
                assert parent.pending is not None  # set when the frame above was pushed
                phase, first = parent.pending
                if block.ins.opcode is Opcode.IF:
                    if phase == 0 and block.orelse is not None:
                        parent.pending = (1, frame.value)
                        stack.append(_Frame(block.orelse, parent.value, parent.in_loop))
                        continue
                    other = first if phase == 1 else parent.value
                    parent.value = meet(frame.value, other)
                else:
                    parent.value = leave_loop(parent.value, frame.value)
                parent.pending = None
                parent.index += 1
                continue
            node = frame.nodes[frame.index]
            if isinstance(node, Step):
                frame.value = step(frame.value, node, frame.in_loop)
                frame.index += 1
            elif node.ins.opcode is Opcode.IF:
                frame.pending = (0, None)
                stack.append(_Frame(node.then, frame.value, frame.in_loop))
            else:
                entry, walk_body = enter_loop(frame.value, node, frame.in_loop)
                if not walk_body:
                    frame.value = entry
                    frame.index += 1
                    continue
                frame.pending = (0, None)
                inner = frame.in_loop or node.ins.opcode is Opcode.LOOP
                stack.append(_Frame(node.then, entry, inner))

    def _step(self, step: Step, state: State, in_loop: bool, routine) -> State:
        ins, pos = step.ins, step.position
        self._check_reads(ins, pos, state, in_loop, routine)
        if ins.opcode in _CALLS and routine is None and ins.srcs:
            target = self.structure.subroutines.get(ins.srcs[0].register.index)
            if target is not None and target.position > pos:
                assert target.label is not None  # only main has no label
                self.analysed.add(target.label)
                after = self._walk(target.body, state, in_loop, target)
                if ins.opcode is Opcode.CALL:
                    state = after
            return state
        return apply_writes(ins, state)

    def _check_reads(self, ins: Instruction, pos: int, state: State, in_loop: bool,
                     routine) -> None:
        rep = self.ctx.reporter
        info = ins.info
        coord = self.ctx.coord_count(ins) if ins.opcode in TEXTURE_LOOKUPS else 2
        for i, (src, role) in enumerate(zip(ins.srcs, info.roles)):
            rel = src.relative
            if rel is not None and rel.register.file is R.ADDR:
                comp = rel.component
                if (Register(R.ADDR, 0), comp) not in state:
                    rep.report("uninitialized-address", f"a0.{'xyzw'[comp]} is used as an index "
                               f"before mova writes it", operand_span(src, ins), ins, pos)
            elif rel is not None and rel.register.file is R.LOOP and not in_loop:
                rep.report("loop-counter-scope", _scope_message(routine),
                           operand_span(src, ins), ins, pos)
            if role not in _READ_ROLES or src.register.file is not R.TEMP:
                continue
            comps = source_components(ins, i, coord)
            rows = info.matrix_rows if role is Roles.MATRIX else 1
            for k in range(rows):
                reg = src.register if k == 0 else Register(R.TEMP, src.register.index + k)
                missing = [c for c in comps if (reg, c) not in state]
                if missing:
                    rep.report("uninitialized-temp", f"{reg}.{comps_text(missing)} is read "
                               f"before it is written", operand_span(src, ins), ins, pos)


def _scope_message(routine) -> str:
    if routine is not None and routine.label is not None:
        return f"aL is read outside loop...endloop (subroutine l{routine.label} is called " \
               f"from outside a loop)"
    return "aL is read outside loop...endloop"


def apply_writes(ins: Instruction, state: State) -> State:
    """The state after ``ins`` (temps and a0 only)."""
    undefined = undefined_after(ins)  # the table's undefined components
    dst = ins.dst
    writes = dst is not None and dst.register.file in (R.TEMP, R.ADDR)
    if not undefined and not writes:
        return state  # most instructions of a pixel shader's tail: nothing to copy
    written = frozenset(state).difference(undefined) if undefined else frozenset(state)
    if writes:
        assert dst is not None  # writes implies a destination
        register = dst.register
        written = written.union([(register, c) for c in dst.mask.components])
    return written
