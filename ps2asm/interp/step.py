"""The compiled form of one instruction, shared by arithmetic, texture and kill steps."""
from __future__ import annotations

from ..ir import format_instruction


class Step:
    """One executed instruction: ``readers`` give its sources; each kind of step defines
    ``apply(state, sources)``, which computes and writes.

    ``text``/``line`` label the step in traces; ``dst_rows(state)`` gives the destination
    register's rows (None when there is none to show).
    """

    dst_rows = None

    def __init__(self, index, ins, fmt, arith):
        self.index = index
        self.ins = ins
        self.text = format_instruction(ins)
        self.line = ins.span.line if ins.span is not None else None
        self.fmt = fmt
        self.arith = arith

    def read(self, st):
        return [r(st) for r in self.readers]

    def __call__(self, st):
        self.apply(st, self.read(st))
