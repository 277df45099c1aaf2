"""The constant registers a specialised program may use for folded values.

Folded values become ``def``s.  A request is a few components with safe values; it is placed
in a register whose known value already matches (a ``def`` or a scene constant), or in a
*fresh* register: one that the specialised program never reads for its API value.  Registers
whose value is unknown and that the original program reads stay reserved, and relative
addressing reserves the whole file (any register may be read through it).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from ..ir import (
    REGISTER_COUNTS,
    Definition,
    DefinitionKind,
    Profile,
    Register,
    RegisterFile,
)

CONST_COUNT = {str(p): n[RegisterFile.CONST] for p, n in REGISTER_COUNTS.items()}


def _same(a: float, b: float) -> bool:
    """Identical values, zero signs included (scene values are compared unrounded)."""
    a, b = float(a), float(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


class ConstantPool:
    def __init__(self, profile: Profile, known: dict[int, tuple[float, ...]],
                 reserved: set[int], relative: bool, read: set[int]) -> None:
        self.size = CONST_COUNT[str(profile)]
        self.fixed = {i: v for i, v in known.items() if i in read or relative}
        self.free = [] if relative else [i for i in range(self.size)
                                         if i not in reserved and i not in self.fixed]
        self.fresh: dict[int, list[float | None]] = {}  # index -> 4 values or None (free component)

    def _fits(self, values: Sequence[float | None], request: dict[int, float]) -> bool:
        return all((have := values[c]) is None or _same(have, v) for c, v in request.items())

    def find(self, request: dict[int, float], prefer: Iterable[int] = ()) -> int | None:
        """A register that can hold ``request`` ({component: value}); nothing is committed."""
        for i in prefer:
            if i in self.fixed and self._fits(self.fixed[i], request):
                return i
            if i in self.fresh and self._fits(self.fresh[i], request):
                return i
        for i, vals in self.fresh.items():
            if self._fits(vals, request):
                return i
        for i, known in self.fixed.items():
            if self._fits(known, request):
                return i
        for i in self.free:
            if i not in self.fresh:
                return i
        return None

    def commit(self, index: int, request: dict[int, float]) -> Register:
        if index not in self.fixed:
            vals = self.fresh.setdefault(index, [None] * 4)
            for c, v in request.items():
                vals[c] = v
        return Register(RegisterFile.CONST, index)

    def place(self, request: dict[int, float],
              prefer: Iterable[int] = ()) -> Register | None:
        i = self.find(request, prefer)
        return None if i is None else self.commit(i, request)

    def definitions(self, read: set[int]) -> list[Definition]:
        """``def``s for the fresh registers the final program reads (free components = 0)."""
        return [Definition(DefinitionKind.FLOAT, Register(RegisterFile.CONST, i),
                           tuple(0.0 if v is None else v for v in vals))
                for i, vals in sorted(self.fresh.items()) if i in read]
