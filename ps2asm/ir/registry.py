"""One way to fill a table of semantics keyed by opcode.

Interpreter kernels, GLSL rules, range transfer, exact replay, program builders and the
validator's per-opcode checks are each a ``dict[Opcode, function]`` filled once at import by a
decorator (``@kernel(Opcode.ADD, Opcode.SUB)``); ``tests/ir/test_registries.py`` checks that each
covers what the instruction table says it must.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from .opcodes import Opcode

F = TypeVar("F", bound=Callable[..., object])


def registrar(table: dict[Opcode, F], what: str) -> Callable[..., Callable[[F], F]]:
    """A decorator factory that enters the decorated function into ``table`` for each opcode
    it names; a second entry for one opcode is a bug, raised at import."""
    def for_opcodes(*opcodes: Opcode) -> Callable[[F], F]:
        def register(fn: F) -> F:
            for op in opcodes:
                if op in table:
                    raise RuntimeError(f"two {what} for {op}")
                table[op] = fn
            return fn
        return register
    return for_opcodes
