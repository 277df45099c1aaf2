"""``EmitterView``: the emitter as the modules it drives see it.

``operands``, ``rules`` and ``declarations`` work on the one ``Emitter`` of a run, but
``emitter`` imports them, so they name it by its shape (a Protocol) instead of importing it.
"""
from __future__ import annotations

from typing import NoReturn, Protocol

from ..diagnostics import Span
from ..ir import Declaration, Definition, Instruction, Program, Register, SamplerType, Src
from ..numerics import Format, HardwareProfile
from ..shader import Shader
from ..validate.info import ProgramInfo
from .resources import Resources
from .targets import Target


class EmitterView(Protocol):
    target: Target
    numerics: HardwareProfile
    full_format: Format | None  # None: float32, no rounding
    filename: str
    shader: Shader
    program: Program
    info: ProgramInfo
    res: Resources
    definitions: dict[Register, Definition]
    emulate: str | None
    fixup: bool
    is_vertex: bool
    pixel_sm1: bool  # ps_1_1-1_4
    _helpers: dict[str, str]  # helper name -> its GLSL source, in the order requested
    read_aliases: dict[Register, str]  # registers read from a snapshot (co-issued pairs)

    @property
    def numerics_name(self) -> str: ...

    def fail_target(self, message: str, span: Span | None = None) -> NoReturn: ...

    def instruction_format(self, ins: Instruction) -> Format | None: ...

    def rounding(self, fmt: Format) -> str: ...

    def exact_steps_for(self, fmt: Format | None) -> bool: ...

    def exact_steps(self, fmt: Format) -> str: ...

    def full_read(self, expr: str) -> str: ...

    def input_read(self, reg: Register) -> str: ...

    def write_rounding(self, ins: Instruction, value: str) -> str: ...

    def helper(self, name: str) -> str: ...

    def constant_array(self, file: str) -> str: ...

    def baked_constant(self, reg: Register) -> tuple[float, ...] | None: ...

    def baked_literal(self, reg: Register) -> str | None: ...

    def relative_fetch(self) -> str: ...

    def input_variable(self, reg: Register) -> str: ...

    def register_variable(self, reg: Register) -> str: ...

    def sampler(self, index: int) -> str: ...

    def sampler_type(self, index: int) -> SamplerType: ...

    def flow_statement(self, ins: Instruction) -> list[str]: ...

    def relative_input(self, index: str) -> str: ...

    def relative_outputs(self) -> list[Register]: ...

    def input_declarations(self) -> dict[Register, Declaration]: ...

    def output_declarations(self) -> dict[Register, Declaration]: ...

    def predicate_condition(self, src: Src) -> str: ...

    def comparison(self, ins: Instruction, a: str, b: str) -> str: ...
