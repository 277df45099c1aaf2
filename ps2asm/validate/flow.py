"""vs_2_0 flow-control structure (§6.4): blocks, routines, labels and calls.

``build_routines`` reports every structural violation and returns a tree that the data-flow
pass walks even when the structure is broken (unmatched closers are dropped, unclosed blocks
end with their routine), so one run reports all faults.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..ir import FLOW_OPENERS, Instruction, Opcode
from .operands import op_span, operand_span
from .rules import Reporter

STATIC_FLOW = frozenset({Opcode.IF, Opcode.ELSE, Opcode.LOOP, Opcode.REP, Opcode.CALL,
                         Opcode.CALLNZ})
STATIC_FLOW_LIMIT = 16
_CLOSERS = {closer: opener for opener, closer in FLOW_OPENERS.items()}
_LOOPS = (Opcode.REP, Opcode.LOOP)


@dataclass
class Step:
    """One straight-line instruction (flow instructions without bodies included)."""

    position: int
    ins: Instruction


@dataclass
class Block:
    """if/else/endif (``orelse`` None without else) or rep/loop (``then`` is the body)."""

    position: int
    ins: Instruction
    then: list = field(default_factory=list)
    orelse: list | None = None


@dataclass
class Routine:
    label: int | None  # None: main
    position: int  # statement index of the label (or of the first instruction)
    body: list = field(default_factory=list)


@dataclass
class Structure:
    main: Routine
    subroutines: dict[int, Routine]  # label number -> routine (first definition)
    calls: list[Step]


def build_routines(steps: list[tuple[int, Instruction]], rep: Reporter) -> Structure:
    main = Routine(None, steps[0][0] if steps else 0)
    subs: dict[int, Routine] = {}
    calls: list[Step] = []
    current = main
    stack: list[tuple[Block, list]] = []  # stack of (Block, list being filled)
    target = main.body
    closed = False  # the current routine has seen its ret
    prev: Instruction | None = None
    flow_count = 0
    strays: dict[Opcode, int] = {}  # closers of blocks a straddling closer already ended
    # how many blocks of each opener are open, so no instruction searches the whole stack
    # (the walk stays linear however deep the nesting)
    open_blocks: dict[Opcode, int] = dict.fromkeys(FLOW_OPENERS, 0)
    for pos, ins in steps:
        op = ins.opcode
        if op in STATIC_FLOW:
            flow_count += 1
            if flow_count == STATIC_FLOW_LIMIT + 1:
                rep.report("flow-count", f"more than {STATIC_FLOW_LIMIT} static flow-control "
                           f"instructions (if, else, rep, loop, call, callnz)", op_span(ins),
                           ins, pos)
        if op is Opcode.LABEL:
            _close_all(stack, rep, "before the label")
            stack = []
            open_blocks = dict.fromkeys(FLOW_OPENERS, 0)
            if prev is None or prev.opcode is not Opcode.RET:
                rep.report("label-placement", "a label must directly follow a ret",
                           op_span(ins), ins, pos)
            number = ins.srcs[0].register.index if ins.srcs else -1
            current = Routine(number, pos)
            if number in subs:
                rep.report("label-duplicate", f"label l{number} is defined twice",
                           operand_span(ins.srcs[0], ins), ins, pos)
            else:
                subs[number] = current
            target, closed, prev = current.body, False, ins
            continue
        if closed:
            rep.report("unreachable-code", "only a label may follow the ret that ends a routine",
                       op_span(ins), ins, pos)
            closed = False  # one report per run of dead code
        if op is Opcode.RET:
            if stack:
                rep.report("flow-balance", "ret inside an open block (vs_2_0 has no early "
                           "return)", op_span(ins), ins, pos)
                target.append(Step(pos, ins))
            else:
                closed = True
            prev = ins
            continue
        if op in FLOW_OPENERS:
            if op in _LOOPS and any(open_blocks[loop] for loop in _LOOPS):
                rep.report("loop-nesting", "rep/loop blocks do not nest in vs_2_0",
                           op_span(ins), ins, pos)
            block = Block(pos, ins)
            target.append(block)
            stack.append((block, target))
            open_blocks[op] += 1
            target = block.then
        elif op is Opcode.ELSE:
            if stack and stack[-1][0].ins.opcode is Opcode.IF and stack[-1][0].orelse is None:
                stack[-1][0].orelse = []
                target = stack[-1][0].orelse
            else:
                rep.report("flow-balance", "else without a matching if", op_span(ins), ins, pos)
        elif op in _CLOSERS:
            opener = _CLOSERS[op]
            depth = None if not open_blocks[opener] else next(
                k for k in range(len(stack) - 1, -1, -1) if stack[k][0].ins.opcode is opener)
            if depth is None and strays.get(op):
                strays[op] -= 1  # already reported as flow-straddle
            elif depth is None:
                rep.report("flow-balance", f"{op} without a matching {opener}", op_span(ins),
                           ins, pos)
            else:
                if depth != len(stack) - 1:
                    inner = stack[-1][0].ins.opcode
                    rep.report("flow-straddle", f"{op} closes {opener} while a {inner} block "
                               f"inside it is still open", op_span(ins), ins, pos)
                    for block, _ in stack[depth + 1:]:
                        closer = FLOW_OPENERS[block.ins.opcode]
                        strays[closer] = strays.get(closer, 0) + 1
                target = stack[depth][1]
                for block, _ in stack[depth:]:
                    open_blocks[block.ins.opcode] -= 1
                del stack[depth:]
        else:
            if op in (Opcode.CALL, Opcode.CALLNZ):
                calls.append(Step(pos, ins))
                if current is not main:
                    rep.report("call-nesting", "a subroutine cannot call another one in vs_2_0",
                               op_span(ins), ins, pos)
            target.append(Step(pos, ins))
        prev = ins
    _close_all(stack, rep, "at the end of the program")
    for call in calls:
        _check_call(call, subs, rep)
    return Structure(main, subs, calls)


def _close_all(stack, rep: Reporter, where: str) -> None:
    for block, _ in stack:
        closer = FLOW_OPENERS[block.ins.opcode]
        rep.report("flow-balance", f"{block.ins.opcode} is not closed by {closer} {where}",
                   op_span(block.ins), block.ins, block.position)


def _check_call(call: Step, subs: dict[int, Routine], rep: Reporter) -> None:
    ins = call.ins
    if not ins.srcs:
        return
    number = ins.srcs[0].register.index
    routine = subs.get(number)
    span = operand_span(ins.srcs[0], ins)
    if routine is None:
        rep.report("label-undefined", f"label l{number} is not defined", span, ins, call.position)
    elif routine.position < call.position:
        rep.report("call-forward", f"calls go forward: label l{number} comes before the call",
                   span, ins, call.position)
