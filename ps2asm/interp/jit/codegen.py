"""Python source for numba: one structure-of-arrays kernel per run of compiled steps.

The engine's schedule (engine.Plan) is cut into segments: maximal runs of arithmetic steps
this module can write (``step_reason`` says why a step cannot) with the texture lookups and
kills sampling.py writes, and the steps between them, which stay the numpy engine's own
closures (anything outside the subset).  Each segment becomes one function over a tile's
registers, the same arrays the numpy engine uses: temps ``T`` (count, 4, n), the loaded
inputs ``I`` (k, 4, n), the constant table ``C`` (size, 4) and one (4, n) array per output
(and sampling.py's arrays after them).  A call runs lanes
[start, stop) without the GIL (``nogil``), so the caller runs parts of a tile on threads;
inside, lanes go in blocks, and each instruction is one loop over a block's lanes
(structure of arrays: the block's rows stay in cache between instructions).

Each instruction's arithmetic is the numpy engine's own kernel traced on symbolic values
(trace.py): the same operations in the same order with numpy's own dtypes, each step
rounded to the instruction's format by rounding.py's functions.  Bit identity then rests on
scalar float32/float64 arithmetic without contraction (numba's default: no fastmath, so
no fused multiply-add), the float64 transcendentals numpy also uses, and
``error_model="numpy"`` so that x/0 gives inf as numpy does.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ...ir import (
    INSTRUCTIONS,
    Instruction,
    Opcode,
    Register,
    RegisterFile,
    Role,
    SourceModifier,
    components_read,
    format_instruction,
)
from ...numerics.formats import Format
from . import sampling
from .trace import Semantics, Traced, TraceError, literal, trace_instruction, traced_opcodes

if TYPE_CHECKING:
    from ...numerics.profiles import HardwareProfile



def __getattr__(name: str) -> Any:
    # JIT_OPCODES: the opcodes whose kernels trace (trace.traced_opcodes), found on first
    # use rather than at import
    if name == "JIT_OPCODES":
        return traced_opcodes()
    raise AttributeError(name)


BLOCK = 1024  # lanes per parallel work item: a few rows of registers fit in L1/L2

_READABLE = (RegisterFile.TEMP, RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.TEXCOORD,
             RegisterFile.POSITION_IN, RegisterFile.FACE_IN)   # (vPos, vFace: ps_3_0)


def is_fp32(fmt: Format) -> bool:
    """IEEE binary32 registers: rounding a float32 value to them is the identity."""
    return (fmt.mantissa_bits, fmt.exponent_bits) == (23, 8) and fmt.denormals and \
        fmt.overflow == "inf" and fmt.nan and fmt.rounding == "nearest_even"


@dataclass(frozen=True)
class Rules:
    """The profile rules the generated code depends on (kernels.py's docstring)."""

    legacy_mul: bool
    minmax: str
    cmp_nan: str
    rcp_zero: str
    rcp_zero_signed: bool
    rsq_zero: str
    log_zero: str
    nrm_zero: str
    pow_mode: str
    maxf: float   # FLT_MAX of the format

    @classmethod
    def of(cls, profile: HardwareProfile, fmt: Format) -> Rules:
        return cls(profile.mul_zero == "legacy", profile.minmax, profile.cmp_nan,
                   profile.rcp_zero, bool(getattr(profile, "rcp_zero_signed", True)),
                   profile.rsq_zero, profile.log_zero, profile.nrm_zero, profile.pow_mode,
                   float(fmt.max_finite))


def step_reason(ins: Instruction, fmt: Format, outputs: Sequence[object],
                inputs: Sequence[object], rules: Rules, sem: Semantics | None = None
                ) -> str | None:
    """Why this arithmetic instruction cannot be compiled here (None: it can).  ``sem``:
    what the numpy engine runs for it (its kernel is traced)."""
    if sem is None:
        return f"{ins.opcode.value}: no kernel to trace"
    if ins.shift or ins.coissue or ins.predicate is not None:
        return "shift, co-issue or predicate"
    if ins.dst is None or ins.dst.relative is not None:
        return "no destination or a relative one"
    reg = ins.dst.register
    if reg.file is not RegisterFile.TEMP and reg not in outputs:
        return f"destination {reg}"
    if ins.opcode in (Opcode.MIN, Opcode.MAX) and rules.minmax != "d3d9":
        return f"minmax rule {rules.minmax!r}"
    info = INSTRUCTIONS[ins.opcode]
    for src, role in zip(ins.srcs, info.roles):
        if src.relative is not None or src.modifier is not SourceModifier.NONE:
            return "a relative or modified source"
        rows = info.matrix_rows if role is Role.MATRIX else 1
        for reg in (Register(src.register.file, src.register.index + r) for r in range(rows)):
            if reg.file not in _READABLE:
                return f"source {reg}"
            if reg.file in (RegisterFile.INPUT, RegisterFile.TEXCOORD) and reg not in inputs:
                return f"source {reg} not loaded"
    try:
        trace_instruction(ins, sem)
    except TraceError as exc:
        return f"{ins.opcode.value} is not traced: {exc}"
    return None


class _Writer:
    """Source lines of one function."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def __call__(self, depth: int, text: str) -> None:
        self.lines.append("    " * depth + text)


@dataclass(frozen=True)
class Segment:
    """One generated function: its name, the instructions it runs, in order, and what the
    numpy engine runs for each (``semantics``, aligned with ``instructions``)."""

    name: str
    # arithmetic instructions, and the lookups and kills sampling.py writes (they have no
    # semantics); a LOD pass (sampling.LodPass) is a segment of its own
    instructions: tuple[Instruction | sampling.Entry, ...]
    semantics: tuple[Semantics, ...] = ()


def storage_of(segments: Sequence[Segment]) -> str:
    """The registers' dtype name (the run's compute dtype: float32, or float64 for ref)."""
    found = {sem.storage for seg in segments for sem in seg.semantics}
    return found.pop() if len(found) == 1 else "float32"


class Variant(NamedTuple):
    """What the functions of a family of programs take besides the SM2 arguments (numba
    signature types, parameter names, before the outputs) and the writer of their
    arithmetic instructions, which returns the helpers its lines call (jit/flow.py)."""

    signature: str
    params: str
    instruction: Callable[..., Iterable[tuple[str, str]]]


def module_source(segments: Sequence[Segment], rules: Rules, inputs: Sequence[object],
                  outputs: Sequence[object], const_size: int,
                  variant: Variant | None = None) -> str:
    """The source of one module holding every segment's function."""
    storage = storage_of(segments)
    st = np.dtype(storage)
    bodies: list[list[str]] = []
    helpers: dict[str, str] = {}
    count = 0
    # texture lookups and kills: their parameters and sampling helpers (sampling.py)
    entries = [ins for seg in segments for ins in seg.instructions]
    extra = sampling.parameters(entries)
    samplers = sampling.helper_names(entries)
    layout = sampling.Layout(inputs, outputs, const_size)
    for seg in segments:
        body = _Writer()
        sems = iter(seg.semantics)
        for ins in seg.instructions:
            if isinstance(ins, sampling.LodPass):   # alone in its segment: no block loop
                sampling.emit_lod_pass(ins, layout, body)
            elif isinstance(ins, (sampling.CompiledLookup, sampling.CompiledKill)):
                body(2, f"# {format_instruction(ins.ins)}")
                sampling.emit_step(ins, layout, samplers, body)
            elif variant is not None:
                helpers.update(variant.instruction(ins, next(sems), f"t{count}_", inputs,
                                                   outputs, const_size, body))
                count += 1
            else:
                traced = trace_instruction(ins, next(sems), f"t{count}_")
                count += 1
                helpers.update(traced.helpers)
                _instruction(ins, traced, inputs, outputs, const_size, body)
        bodies.append(body.lines)
    w = _Writer()
    w(0, "# generated by ps2asm.interp.jit.codegen: do not edit")
    w(0, "import math")
    w(0, "import numpy as np")
    w(0, "from numba import njit")
    w(0, f"ZERO = {literal(0, st)}")
    w(0, f"ONE = {literal(1, st)}")
    w(0, f"BLOCK = {BLOCK}")
    for _, text in sorted(helpers.items()):
        w(0, "")
        w(0, "")
        w(0, '@njit(nogil=True, cache=True, error_model="numpy")')
        w.lines.extend(text.rstrip("\n").split("\n"))
    w.lines += sampling.helper_source(entries)
    out_names = [f"o{k}" for k in range(len(outputs))] + [name for name, _ in extra]
    # one signature, C-contiguous arrays (the runner passes only those): compiled once,
    # eagerly, and the inner loops vectorise
    sig = f"void(int64, int64, {storage}[:, :, ::1], {storage}[:, :, ::1], {storage}[:, ::1]" + \
        (", " + variant.signature if variant else "") + \
        f", {storage}[:, ::1]" * len(outputs) + "".join(", " + t for _, t in extra) + ")"
    params = "start, stop, T, I, C" + (", " + variant.params if variant else "")
    for seg, lines in zip(segments, bodies):
        w(0, "")
        w(0, "")
        w(0, f'@njit("{sig}", nogil=True, cache=True, error_model="numpy")')
        w(0, f"def {seg.name}({params}{''.join(', ' + o for o in out_names)}):")
        if not isinstance(seg.instructions[0], sampling.LodPass):
            w(1, "for lo in range(start, stop, BLOCK):")
            w(2, "hi = min(stop, lo + BLOCK)")
        w.lines.extend(lines)
    return "\n".join(w.lines) + "\n"


def _instruction(ins: Instruction, traced: Traced, inputs: Sequence[object],
                 outputs: Sequence[object], const_size: int, w: _Writer) -> None:
    info = INSTRUCTIONS[ins.opcode]
    assert ins.dst is not None   # step_reason admits only writing instructions
    mask = ins.dst.mask.components
    w(2, f"# {format_instruction(ins)}")   # no line number: one program, one kernel
    # each register row the instruction touches as a view of the block's lanes (indices
    # from 0 up: no negative-index wraparound in the loop, which then vectorises); constants
    # as scalars, read once
    rows: dict[str, str] = {}
    loads: list[str] = []
    wide = traced.compute
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        comps = components_read(info, k, mask)
        if role is Role.MATRIX:   # rows index, index + 1, ...: no swizzle, no negate
            for r in range(info.matrix_rows):
                reg = Register(src.register.file, src.register.index + r)
                for p in comps:
                    text = _operand(reg, p, inputs, const_size, rows, w)
                    loads.append(f"m{k}_{r}_{p} = {_widen(text, wide)}")
            continue
        if role not in (Role.VALUE, Role.SCALAR):
            continue
        swz = src.swizzle.components
        for p in comps:
            text = _operand(src.register, swz[p], inputs, const_size, rows, w)
            loads.append(f"s{k}_{p} = {_widen(('-' if src.negate else '') + text, wide)}")
    reg = ins.dst.register
    targets = {}
    for c in mask:
        if reg.file is RegisterFile.TEMP:
            targets[c] = _row(rows, f"T[{reg.index}, {c}, lo:hi]", w)
        else:
            targets[c] = _row(rows, f"o{list(outputs).index(reg)}[{c}, lo:hi]", w)
    w(2, "for i in range(hi - lo):")
    for line in loads:
        w(3, line)
    for line in traced.lines:
        w(3, line)
    for c, expr in traced.results:
        w(3, f"d_{c} = {expr}")
    for c, _ in traced.results:   # every component computed before any is written
        w(3, f"{targets[c]}[i] = d_{c}")


def _widen(text: str, compute: str) -> str:
    """A loaded register value in the dtype the trace computes in (a no-op cast when that
    is the registers' own)."""
    return f"np.{compute}({text})"

def _row(rows: dict[str, str], view: str, w: _Writer) -> str:
    if view not in rows:
        rows[view] = f"v{len(rows)}"
        w(2, f"{rows[view]} = {view}")
    return rows[view]


def _operand(reg: Register, comp: int, inputs: Sequence[object], const_size: int,
             rows: dict[str, str], w: _Writer) -> str:
    file = reg.file
    index = reg.index
    if file is RegisterFile.CONST:
        return _row(rows, f"C[{index}, {comp}]" if index < const_size else "ZERO", w)
    if file is RegisterFile.TEMP:
        return _row(rows, f"T[{index}, {comp}, lo:hi]", w) + "[i]"
    return _row(rows, f"I[{list(inputs).index(reg)}, {comp}, lo:hi]", w) + "[i]"
