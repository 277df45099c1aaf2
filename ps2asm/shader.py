"""The ``Shader`` object: a parsed program, its profile and (once validated) its info.

``parse``/``load`` are the front door; the engines hang off the same object
(``Shader.run`` for the interpreter) and are imported lazily so that a user who only checks
shaders never pays for numpy kernels or moderngl.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .bytecode import containers, decode, dwords_from_bytes, encode_program, to_bytes
from .bytecode.ctab import ConstantTable, ctab_block, find_constant_table
from .diagnostics import Diagnostic, ShaderError, SourceFile
from .ir import Profile, Program, print_program
from .ir.profiles import Caps2x, require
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
    # from bytecode: its comment blocks (statement index, DWORDs) and its CTAB, if any
    comment_blocks: tuple[tuple[int, tuple[int, ...]], ...] = field(
        default=(), repr=False, compare=False)
    constant_table: ConstantTable | None = field(default=None, repr=False, compare=False)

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
        return Shader(self.program, validate_program(self.program, lenient=lenient, caps=caps),
                      self.source, self.comment_blocks, self.constant_table)

    def to_bytecode(self, *, ctab: ConstantTable | None = None) -> bytes:
        """Little-endian DWORDs as the D3D9 assemblers write them (version token,
        statements, end token).  The comment blocks read from bytecode are written where
        they were; ``ctab`` writes a CTAB comment block first (replacing one read in)."""
        require("bytecode", self.program)
        blocks = list(self.comment_blocks)
        if ctab is not None:
            blocks = [b for b in blocks if find_constant_table((b,)) is None]
            blocks.insert(0, (0, ctab_block(ctab, self.program.profile)))
        try:
            return to_bytes(encode_program(self.program, blocks))
        except ValueError as exc:
            raise ShaderError(Diagnostic(f"cannot write bytecode: {exc}", self.program.span,
                                         "bytecode", filename=self.filename)) from None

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
          lenient: bool = False,
          include_dirs: Sequence[str | os.PathLike[str]] = (),
          caps: str | Caps2x | None = None) -> Shader:
    """Parse (and by default validate) assembly text.  Raises ``ShaderError``.
    ``#include "x"`` looks beside ``filename``, then in ``include_dirs``.  ``caps`` names the
    2_x caps a vs_2_x/ps_2_x shader is checked against (``ps_2_a``, ``ps_2_b``, ``vs_2_a``,
    ``ps_2_x`` for the minimum; default the widest)."""
    source = SourceFile(filename, text)
    program = parse_program(source, include_dirs)
    shader = Shader(program, None, source)
    return shader.validated(lenient=lenient, caps=caps) if validate else shader


def from_program(program: Program, *, validate: bool = True, lenient: bool = False,
                 caps: str | Caps2x | None = None) -> Shader:
    """Wrap an IR program (e.g. one built by a pass) as a Shader; ``caps`` as for parse."""
    shader = Shader(program)
    return shader.validated(lenient=lenient, caps=caps) if validate else shader


def from_bytecode(data: bytes | bytearray | Sequence[int], filename: str = "<bytecode>", *,
                  validate: bool = True, lenient: bool = False) -> Shader:
    """A shader from D3D9 bytecode: bytes (little-endian DWORDs) or a sequence of DWORDs.
    Comment blocks are kept, a CTAB is read into ``constant_table``.  Bad bytecode raises
    ShaderError located at the DWORD."""
    if isinstance(data, (bytes, bytearray)):
        words = dwords_from_bytes(bytes(data), filename)
    else:
        words = [int(w) & 0xFFFFFFFF for w in data]
    decoded = decode(words, filename)
    table = find_constant_table(decoded.comments, filename)
    # an empty source: the shader's name is the file's, and no span points into it
    shader = Shader(decoded.program, None, SourceFile(filename, ""), decoded.comments, table)
    return _validated_bytecode(shader, lenient) if validate else shader


def _validated_bytecode(shader: Shader, lenient: bool,
                        caps: str | Caps2x | None = None) -> Shader:
    """Validate a shader read from bytecode: its diagnostics have no span, so they name the
    file instead."""
    try:
        return shader.validated(lenient=lenient, caps=caps)
    except ShaderError as exc:
        named = [replace(d, filename=shader.filename) if d.span is None and d.filename is None
                 else d for d in exc.diagnostics]
        raise ShaderError(named) from None


def load(path: str | os.PathLike[str], *, validate: bool = True,
         lenient: bool = False,
         include_dirs: Sequence[str | os.PathLike[str]] = (),
         caps: str | Caps2x | None = None) -> Shader:
    """Read a shader file; unreadable files are diagnostics, not tracebacks.  The text is
    UTF-8 (a byte-order mark is skipped); other bytes are kept as lone surrogates, which the
    parser reads as Latin-1 inside comments and reports at their line and column elsewhere."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ShaderError(Diagnostic(f"cannot read file: {exc.strerror or exc}",
                                     filename=str(path), rule="io")) from None
    contents = containers.read_contents(data, str(path))
    if contents.dwords is None:
        assert contents.text is not None
        return parse(contents.text, str(path), validate=validate, lenient=lenient,
                     include_dirs=include_dirs, caps=caps)
    shader = from_bytecode(contents.dwords, str(path), validate=False)
    if contents.listing is not None:
        _cross_check(shader, contents.listing, str(path))
    return _validated_bytecode(shader, lenient, caps) if validate else shader


def _cross_check(shader: Shader, listing: str, filename: str) -> None:
    """An /Fh header's listing must be the program its array holds (a listing in a model
    the front end does not read yet is skipped)."""
    try:
        program = parse(listing, f"{filename} (listing)", validate=False).program
    except ShaderError as exc:
        if any(d.rule == "unsupported-profile" for d in exc.diagnostics):
            return
        raise
    if program != shader.program:
        raise ShaderError(Diagnostic(
            "the listing inside '#if 0' is not the program the array holds (an edited "
            "header?)", None, "bytecode-listing", filename=filename, echo=False))
