"""The ``Shader`` object: a parsed program, its profile and (once validated) its info.

``parse``/``load`` are the front door; the engines hang off the same object
(``Shader.run`` for the interpreter) and are imported lazily so that a user who only checks
shaders never pays for numpy kernels or moderngl.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .diagnostics import Diagnostic, ShaderError, SourceFile
from .ir import Profile, Program, print_program
from .ir.profiles import Caps2x
from .parser import parse_program
from .validate import validate as validate_program
from .validate.info import ProgramInfo

if TYPE_CHECKING:
    from .interp import RunInputs, RunResult, RunTextures, RunTrace
    from .numerics.formats import Format
    from .numerics.profiles import HardwareProfile


@dataclass(frozen=True)
class Shader:
    program: Program
    info: ProgramInfo | None = None
    source: SourceFile | None = field(default=None, repr=False, compare=False)

    @property
    def profile(self) -> Profile:
        return self.program.profile

    @property
    def filename(self) -> str:
        return self.source.name if self.source else "<program>"

    def text(self) -> str:
        """Canonical assembly text of the program."""
        return print_program(self.program)

    def validated(self, *, lenient: bool = False, caps: str | Caps2x | None = None) -> Shader:
        """This shader with ``info`` filled in (raises ShaderError if invalid); ``caps``: what
        a vs_2_x/ps_2_x shader is checked against (a preset name: ps_2_a, ps_2_b, vs_2_a ...)."""
        if self.info is not None:
            return self
        return Shader(self.program,
                      validate_program(self.program, lenient=lenient, caps=caps), self.source)

    def run(self, inputs: RunInputs | None = None, constants: RunInputs | None = None,
            textures: RunTextures | None = None, *, precision: str | Format | None = None,
            profile: str | HardwareProfile | None = None, trace: RunTrace | None = None,
            target_format: str | None = None, **options: Any) -> RunResult:
        """Run on the interpreter; see ``ps2asm.interp.run`` for the arguments."""
        from .interp import run  # numpy: only when a shader runs
        return run(self.validated(), inputs=inputs, constants=constants, textures=textures,
                   precision=precision, profile=profile, trace=trace,
                   target_format=target_format, **options)


def parse(text: str, filename: str = "<string>", *, validate: bool = True,
          lenient: bool = False, caps: str | Caps2x | None = None) -> Shader:
    """Parse (and by default validate) assembly text.  ``caps`` names the 2_x caps a
    vs_2_x/ps_2_x shader is checked against (``ps_2_a``, ``ps_2_b``, ``vs_2_a``, ``ps_2_x``
    for the minimum; default the widest).  Raises ``ShaderError``."""
    source = SourceFile(filename, text)
    program = parse_program(source)
    shader = Shader(program, None, source)
    return shader.validated(lenient=lenient, caps=caps) if validate else shader


def from_program(program: Program, *, validate: bool = True, lenient: bool = False,
                 caps: str | Caps2x | None = None) -> Shader:
    """Wrap an IR program (e.g. one built by a pass) as a Shader; ``caps`` as for parse."""
    shader = Shader(program)
    return shader.validated(lenient=lenient, caps=caps) if validate else shader


def load(path: str | os.PathLike[str], *, validate: bool = True,
         lenient: bool = False, caps: str | Caps2x | None = None) -> Shader:
    """Read a shader file; unreadable files are diagnostics, not tracebacks.  The text is
    UTF-8 (a byte-order mark is skipped); other bytes are kept as lone surrogates, which the
    parser reads as Latin-1 inside comments and reports at their line and column elsewhere."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ShaderError(Diagnostic(f"cannot read file: {exc.strerror or exc}",
                                     filename=str(path), rule="io")) from None
    text = data.removeprefix(b"\xef\xbb\xbf").decode("utf-8", errors="surrogateescape")
    return parse(text, str(path), validate=validate, lenient=lenient, caps=caps)
