"""Python source for numba: one structure-of-arrays kernel per program.

The engine's schedule (engine.Plan) is cut into segments: maximal runs of arithmetic steps
this module can write (``step_reason`` says why a step cannot), and the steps between them,
which stay the numpy engine's own closures (texture lookups, kill, anything outside the
subset).  The module has one C function (numba ``cfunc``), ``kernel``, running segment
``seg`` on lanes [start, stop) of a tile's registers, the arrays the numpy engine uses:
temps ``T`` (count, 4, n), the loaded inputs ``I`` (k, 4, n), the constant table ``C``
(size, 4) and the outputs ``O`` (m, 4, n), each passed as a pointer and its leading size
(``KERNEL_ARGS``), plus the caller's block buffer.  It takes no Python object and holds no
lock, so the caller runs parts of a tile on threads.  Inside, lanes go in blocks of ``BLOCK``; a
segment is one lane loop per block ("stage", ``LaneCode``) with the register values in
locals, its stores going to a block buffer ``_S`` copied to the registers after the loop.
Texture lookups and kills (sampling.py) run as a lane loop of their own (their helpers
loop over taps), reading and writing registers through ``LaneCode`` like any instruction; a
LOD pass is a segment of its own over every lane of the part.  sampling.py's arrays
(``sampling.parameters``) follow the block buffer, each as a pointer and its dimensions.
Names that start with ``_`` are the layout's; the op templates use others.

Why this shape, measured on hologram.psh (40 compiled instructions, two segments) with
numba 0.68: one function per segment and one loop per instruction and block, each over
fresh array views, took 4.5 s to compile on an idle 2-core machine (23 s on a loaded
one).  numba's own passes took 0.5 s of it, its lowering to LLVM IR 0.7 s, LLVM the rest:
1.6 s of function simplification on that raw IR (every view and loop is many blocks of
it), 0.7 s of module passes (one vectorised loop with runtime alias checks and a scalar
remainder per instruction) and 0.4 s of machine code per function.  Few, large lane
loops cut the IR to a fraction (1.2 s CPU for the same program); one C function is one
object file, loaded later without numba (store.py).  Stores go to ``_S``, one array with a
constant row stride, so the loop keeps one runtime alias check against the arrays it reads
and still vectorises (a lane loop storing to 16 rows of ``T`` directly is not: too many
checks).  A temp component nothing reads after the segment (``Segment.live``) is not stored at all.
Instructions calling float64 libm (``_ALONE``) get a lane loop of their own: they have no
vector form here, and would keep the loop around them scalar.

Each instruction's arithmetic is the numpy engine's own kernel traced on symbolic values
(trace.py): the same operations in the same order with numpy's own dtypes, each step
rounded to the instruction's format by rounding.py's functions.  Bit identity then rests on
scalar float32/float64 arithmetic without contraction (numba's default: no fastmath, so
no fused multiply-add), the float64 transcendentals numpy also uses, and
``error_model="numpy"`` so that x/0 gives inf as numpy does.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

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
            if reg.file not in (RegisterFile.TEMP, RegisterFile.CONST) and reg not in inputs:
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
    """One run of compiled steps: its name, the instructions it runs in order, what the
    numpy engine runs for each (``semantics``, aligned with ``instructions``), and the temp
    components something after it may read (``live``; None: every one it writes).  A temp
    component it writes and nothing reads later is left in a local, not stored."""

    name: str
    # arithmetic instructions, and the lookups and kills sampling.py writes (they have no
    # semantics); a LOD pass (sampling.LodPass) is a segment of its own
    instructions: tuple[Instruction | sampling.Entry, ...]
    semantics: tuple[Semantics, ...] = ()
    live: frozenset[tuple[Register, int]] | None = None


class ModelWriter(Protocol):
    """Writes whole segments for a model whose instructions the traced path does not
    write one by one (jit/sm1.py: co-issued pairs, SM1's source modifiers), into the
    segment's lane code (``LaneCode``)."""

    def body(self, seg: Segment, lane: LaneCode, count: int) -> dict[str, str]: ...


def storage_of(segments: Sequence[Segment]) -> str:
    """The registers' dtype name (the run's compute dtype: float32, or float64 for ref)."""
    found = {sem.storage for seg in segments for sem in seg.semantics}
    return found.pop() if len(found) == 1 else "float32"


def writes(ins: Instruction, sem: Semantics) -> tuple[int, ...]:
    """The destination components a compiled instruction writes (its trace's results)."""
    return tuple(c for c, _ in trace_instruction(ins, sem).results)


# calls the generated code makes to libm in float64 (no vector form without SVML): an
# instruction making one runs as a lane loop of its own, so that it does not keep the loop
# around it scalar
_LIBM = ("np.exp2(", "np.log2(", "np.power(", "np.cos(", "np.sin(", "math.")


def _alone(traced: Traced) -> bool:
    return any(call in text for text in (*traced.lines, *(e for _, e in traced.results))
               for call in _LIBM)


def module_source(segments: Sequence[Segment], rules: Rules, inputs: Sequence[object],
                  outputs: Sequence[object], const_size: int,
                  writer: ModelWriter | None = None) -> str:
    """The source of one module: one C function, ``kernel``, running segment ``seg``
    (``writer``: the segments' lane code, for shader model 1 and per-lane flow)."""
    storage = storage_of(segments)
    st = np.dtype(storage)
    # texture lookups and kills: their parameters and sampling helpers (sampling.py)
    entries = [ins for seg in segments for ins in seg.instructions]
    extras = [(name, *array_type(text)) for name, text in sampling.parameters(entries)]
    # a writer's own arrays (jit/flow.py: a0, p0, the split's lanes) follow sampling's
    extras += list(getattr(writer, "extras", ()))
    samplers = sampling.helper_names(entries)
    layout = sampling.Layout(inputs, outputs, const_size)
    bodies = []
    helpers: dict[str, str] = {}
    count = 0
    for seg in segments:
        if isinstance(seg.instructions[0], sampling.LodPass):   # alone: over every lane
            pass_lines = _Writer()
            sampling.emit_lod_pass(seg.instructions[0], layout, pass_lines)
            bodies.append(_Body([line[4:] for line in pass_lines.lines], 0))
            continue
        lane = LaneCode(inputs, outputs, const_size, seg.live)
        if writer is not None:   # SM1 and flow (sm1.py, flow.py): no lookups in segments
            helpers.update(writer.body(seg, lane, count))
            count += len(seg.instructions)
            bodies.append(lane.finish())
            continue
        sems = iter(seg.semantics)
        for ins in seg.instructions:
            if isinstance(ins, (sampling.CompiledLookup, sampling.CompiledKill)):
                lane.stage()   # a lookup's helper has loops of its own: a lane loop alone
                lane.line(f"# {format_instruction(ins.ins)}")
                sampling.emit_step(ins, lane.read_operand, lane.write, "_i", samplers,
                                   lane.line)
                lane.stage()
                continue
            assert isinstance(ins, Instruction)   # a LOD pass is a segment of its own
            traced = trace_instruction(ins, next(sems), f"t{count}_")
            count += 1
            helpers.update(traced.helpers)
            alone = _alone(traced)
            if alone:
                lane.stage()
            _instruction(ins, traced, lane)
            if alone:
                lane.stage()
        bodies.append(lane.finish())
    w = _Writer()
    w(0, "# generated by ps2asm.interp.jit.codegen: do not edit")
    w(0, "import math")
    w(0, "import numpy as np")
    w(0, "from numba import carray, cfunc, njit, types, uint64")
    w(0, f"ZERO = {literal(0, st)}")
    w(0, f"ONE = {literal(1, st)}")
    w(0, f"BLOCK = {BLOCK}")
    w(0, f"SLOTS = {max(max((b.slots for b in bodies), default=0), 1)}   # rows of _S")
    w(0, f"F = types.CPointer(types.{storage})")
    # the arrays after the block buffer (sampling.parameters): (name, dtype, dimensions)
    w(0, f"EXTRAS = {[(name, dtype, ndim) for name, dtype, ndim in extras]!r}")
    for _, text in sorted(helpers.items()):
        w(0, "")
        w(0, "")
        # compiled into the kernel's own machine code (no cache of their own)
        w(0, '@njit(nogil=True, error_model="numpy")')
        w.lines.extend(text.rstrip("\n").split("\n"))
    w.lines += [line.replace("cache=True, ", "") for line in sampling.helper_source(entries)]
    w(0, "")
    w(0, "")
    # a C function (KERNEL_ARGS): its machine code is stored and loaded without numba
    # (store.py); the arrays are C-contiguous in the storage dtype, passed as pointer and
    # leading size
    extra_types = "".join(f", types.CPointer(types.{dtype})" + ", types.int64" * ndim
                          for _, dtype, ndim in extras)
    extra_args = "".join(f", {name}p" + "".join(f", {name}n{d}" for d in range(ndim))
                         for name, _, ndim in extras)
    w(0, "@cfunc(types.void(types.int64, types.int64, types.int64, types.int64, F, "
         "types.int64, F, types.int64, F, types.int64, F, types.int64, F"
         f"{extra_types}), nogil=True, error_model=\"numpy\")")
    w(0, f"def kernel(seg, start, stop, n, Tp, nt, Ip, ni, Cp, nc, Op, no, Sp{extra_args}):")
    w(1, "T = carray(Tp, (nt, 4, n))")
    w(1, "I = carray(Ip, (ni, 4, n))")
    w(1, "C = carray(Cp, (nc, 4))")
    w(1, "O = carray(Op, (no, 4, n))")
    w(1, "_S = carray(Sp, (SLOTS, BLOCK))")
    for name, _, ndim in extras:
        w(1, f"{name} = carray({name}p, ({''.join(f'{name}n{d}, ' for d in range(ndim))}))")
    for k, body in enumerate(bodies):
        w(1, f"{'if' if k == 0 else 'elif'} seg == {k}:")
        w.lines += ["        " + line for line in body.lines]
    return "\n".join(w.lines) + "\n"


def array_type(text: str) -> tuple[str, int]:
    """(dtype name, dimensions) of a numba array type as sampling.parameters spells it:
    ``uint8[::1]`` or ``Array(uint32, 1, 'C', readonly=True)``."""
    if text.startswith("Array("):
        dtype, ndim = text[len("Array("):].split(",")[:2]
        return dtype.strip(), int(ndim)
    dtype, _, dims = text.partition("[")
    return dtype, dims.count(",") + 1


# the C signature of ``kernel``: segment, lanes [start, stop) of n, then each array as
# (pointer, leading size): temps (nt, 4, n), inputs (ni, 4, n), constants (nc, 4), outputs
# (no, 4, n), and the caller's block buffer (SLOTS, BLOCK), one per concurrent call
KERNEL_ARGS = ("seg", "start", "stop", "n", "T", "nt", "I", "ni", "C", "nc", "O", "no", "S")


@dataclass
class _Body:
    lines: list[str]
    slots: int


class LaneCode:
    """The code of one segment: its constants read once, then for each block of BLOCK lanes
    one or a few lane loops ("stages"), each running its instructions on one lane at a time
    with the register values in locals; a value a later stage reads, or one the segment
    leaves in a register, goes through ``_S`` (slot, lane in block), and after the last
    stage the slots are copied to the registers in one loop nest.  ``read`` gives an
    operand's expression, ``write`` binds a result, ``stage`` ends a lane loop (a step that
    needs other lanes' values, such as a quad's, starts a stage of its own)."""

    def __init__(self, inputs: Sequence[object], outputs: Sequence[object],
                 const_size: int, live: frozenset[tuple[Register, int]] | None) -> None:
        self.live = live
        self.inputs = list(inputs)
        self.outputs = list(outputs)
        self.const_size = const_size
        self.consts: dict[tuple[int, int], str] = {}
        self.stages: list[list[str]] = [[]]
        self.value: dict[tuple[Register, int], str] = {}   # written in this stage: local
        self.slot: dict[tuple[Register, int], int] = {}    # written in this segment: slot
        self.flushed: set[tuple[Register, int]] = set()    # its slot holds its value
        self.count = 0

    def line(self, text: str, indent: int = 0) -> None:
        self.stages[-1].append("    " * indent + text)

    def read(self, reg: Register, comp: int) -> str:
        """An expression for the lane's value of (reg, comp)."""
        key = (reg, comp)
        if key in self.value:
            return self.value[key]
        if key in self.slot:
            return f"_S[{self.slot[key]}, _k]"
        if reg.file is RegisterFile.CONST:
            if reg.index >= self.const_size:
                return "ZERO"
            return self.consts.setdefault((reg.index, comp), f"c{reg.index}_{comp}")
        if reg.file is RegisterFile.TEMP:
            return f"T[{reg.index}, {comp}, _i]"
        return f"I[{self.inputs.index(reg)}, {comp}, _i]"

    def read_operand(self, src: Any, p: int) -> str:
        """Source operand ``src`` at result-side position p (swizzle and negation)."""
        text = self.read(src.register, src.swizzle.components[p])
        return f"(-{text})" if src.negate else f"({text})"

    def write(self, reg: Register, comp: int, expr: str) -> None:
        """(reg, comp) takes the value of ``expr`` from here on (in program order)."""
        self.count += 1
        name = f"_v{self.count}"
        self.line(f"{name} = {expr}")
        key = (reg, comp)
        self.value[key] = name
        self.slot.setdefault(key, len(self.slot))
        self.flushed.discard(key)

    def stage(self) -> None:
        """End the current lane loop here (if it has any code): values go through S."""
        if not any(not text.lstrip().startswith("#") for text in self.stages[-1]):
            return
        self._flush()
        self.stages.append([])

    def _flush(self, final: bool = False) -> None:
        for key, name in self.value.items():
            if final and not self._kept(key):
                continue
            self.line(f"_S[{self.slot[key]}, _k] = {name}")
            self.flushed.add(key)
        self.value.clear()

    def _kept(self, key: tuple[Register, int]) -> bool:
        """Whether (reg, comp) leaves the segment in its register."""
        return key[0].file is not RegisterFile.TEMP or self.live is None or key in self.live

    def finish(self) -> _Body:
        self._flush(final=True)
        out = _Writer()
        for (index, comp), name in self.consts.items():
            out(0, f"{name} = C[{index}, {comp}]")
        out(0, "for _lo in range(start, stop, BLOCK):")
        out(1, "_ulo = uint64(_lo)")
        out(1, "_uhi = uint64(min(stop, _lo + BLOCK))")
        for lines in self.stages:
            if not lines:
                continue
            out(1, "for _i in range(_ulo, _uhi):")
            out(2, "_k = _i - _ulo")
            out.lines += ["        " + text for text in lines]
        temps = [(s, reg.index, c) for (reg, c), s in self.slot.items()
                 if reg.file is RegisterFile.TEMP and self._kept((reg, c))]
        outs = [(s, self.outputs.index(reg), c) for (reg, c), s in self.slot.items()
                if reg.file is not RegisterFile.TEMP]
        for table, array in ((temps, "T"), (outs, "O")):
            if not table:
                continue
            # one loop nest over a table of (slot, register, component): its size does not
            # grow with the number of rows written
            out(1, f"for _s, _r, _c in {tuple(table)!r}:")
            out(2, "for _i in range(_ulo, _uhi):")
            out(3, f"{array}[_r, _c, _i] = _S[_s, _i - _ulo]")
        return _Body(out.lines, len(self.slot))


def _instruction(ins: Instruction, traced: Traced, lane: LaneCode) -> None:
    assert ins.dst is not None   # step_reason admits only writing instructions
    lane.line(f"# {format_instruction(ins)}")   # no line number: one program, one kernel
    wide = traced.compute
    load_operands(ins, lane, lambda text: _widen(text, wide),
                  lambda src, comp, name: ("-" if src.negate else "") +
                  lane.read(src.register, comp))
    for line in traced.lines:
        lane.line(line)
    for c, expr in traced.results:
        lane.line(f"d_{c} = {expr}")
    for c, _ in traced.results:   # every component computed before any is written
        lane.write(ins.dst.register, c, f"d_{c}")


def load_operands(ins: Instruction, lane: LaneCode, widen: Callable[[str], str],
                  value: Callable[[Any, int, str], str]) -> None:
    """The lines loading an instruction's operands into ``s{k}_{p}`` (value and scalar
    sources, through ``value(src, component, "k_p")``) and ``m{k}_{r}_{p}`` (matrix rows),
    each passed through ``widen``: the names its trace reads."""
    info = INSTRUCTIONS[ins.opcode]
    mask = ins.dst.mask.components if ins.dst is not None else ()
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        comps = components_read(info, k, mask)
        if role is Role.MATRIX:   # rows index, index + 1, ...: no swizzle, no negate
            for r in range(info.matrix_rows):
                reg = Register(src.register.file, src.register.index + r)
                for p in comps:
                    lane.line(f"m{k}_{r}_{p} = {widen(lane.read(reg, p))}")
            continue
        if role not in (Role.VALUE, Role.SCALAR):
            continue
        swz = src.swizzle.components
        for p in comps:
            lane.line(f"s{k}_{p} = {widen(value(src, swz[p], f'{k}_{p}'))}")


def _widen(text: str, compute: str) -> str:
    """A loaded register value in the dtype the trace computes in (a no-op cast when that
    is the registers' own)."""
    return f"np.{compute}({text})"
