"""The compiled form of one instruction, shared by arithmetic, texture and kill steps."""
from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..ir import Instruction, format_instruction

if TYPE_CHECKING:
    import numpy as np

    from ..numerics.formats import Format
    from .kernels import Arith
    from .operands import Reader, Rows, TileState


class Step:
    """One executed instruction: ``readers`` give its sources; each kind of step defines
    ``apply(state, sources)``, which computes and writes.

    ``text``/``line`` label the step in traces; ``dst_rows(state)`` gives the destination
    register's rows (None when there is none to show).
    """

    dst_rows: Callable[[TileState], np.ndarray | None] | None = None
    readers: list[Reader]

    def __init__(self, index: int, ins: Instruction, fmt: Format, arith: Arith) -> None:
        self.index = index
        self.ins = ins
        self.text = format_instruction(ins)
        self.line = ins.span.line if ins.span is not None else None
        self.fmt = fmt
        self.arith = arith

    def read(self, st: TileState) -> list[Rows]:
        return [r(st) for r in self.readers]

    def apply(self, st: TileState, srcs: list[Rows]) -> None:
        raise NotImplementedError  # each kind of step computes and writes its own way

    def __call__(self, st: TileState) -> None:
        self.apply(st, self.read(st))
