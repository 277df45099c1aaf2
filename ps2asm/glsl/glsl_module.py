"""``GlslModule``: what the emitter returns (the GLSL text, its interface, the line map)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..diagnostics import Span
from .interface import Interface


@dataclass(frozen=True)
class GlslModule:
    source: str
    interface: Interface
    stage: str  # 'vertex' | 'fragment'
    target: str
    line_map: dict[int, int]  # GLSL line -> asm source line
    spans: dict[int, Span] = field(default_factory=dict, repr=False, compare=False)
    filename: str = "<program>"

    def asm_line(self, glsl_line: int) -> int | None:
        return self.line_map.get(glsl_line)

    def span_of(self, glsl_line: int) -> Span | None:
        """Source span of the asm statement a GLSL line comes from (None if it has none)."""
        return self.spans.get(glsl_line)
