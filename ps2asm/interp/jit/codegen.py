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
segment is one lane loop per block ("stage", ``_Lane``) with the register values in
locals, its stores going to a block buffer ``_S`` copied to the registers after the loop.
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

Bit identity with the numpy engine (kernels.py) holds by construction for the subset: fp32
registers in a float32 compute dtype, where every rounding of ``Arith.r`` is the identity;
the same evaluation orders; float32 arithmetic without contraction (numba's default: no
fastmath, so no fused multiply-add); float64 transcendentals rounded once to float32, as
the numpy kernels do; ``error_model="numpy"`` so that x/0 gives inf as numpy does.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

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

if TYPE_CHECKING:
    from ...numerics.profiles import HardwareProfile

# the opcodes written here; the numpy engine runs every other one (``step_reason``)
JIT_OPCODES = frozenset({
    Opcode.MOV, Opcode.ADD, Opcode.SUB, Opcode.MUL, Opcode.MAD, Opcode.ABS, Opcode.MIN,
    Opcode.MAX, Opcode.SLT, Opcode.SGE, Opcode.CMP, Opcode.FRC, Opcode.LRP, Opcode.DP3,
    Opcode.DP4, Opcode.DP2ADD, Opcode.RCP, Opcode.RSQ, Opcode.EXP, Opcode.LOG, Opcode.POW,
    Opcode.NRM, Opcode.CRS,
})

BLOCK = 1024  # lanes per parallel work item: a few rows of registers fit in L1/L2

_READABLE = (RegisterFile.TEMP, RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.TEXCOORD)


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
                   float(np.float32(fmt.max_finite)))


def step_reason(ins: Instruction, fmt: Format, outputs: Sequence[object],
                inputs: Sequence[object], rules: Rules) -> str | None:
    """Why this arithmetic instruction cannot be compiled here (None: it can)."""
    if ins.opcode not in JIT_OPCODES:
        return f"{ins.opcode.value} is not compiled yet"
    if not is_fp32(fmt):
        return f"registers in {fmt.name} (only fp32 is compiled yet)"
    if ins.shift or ins.coissue or ins.predicate is not None:
        return "shift, co-issue or predicate"
    if ins.dst is None or ins.dst.relative is not None:
        return "no destination or a relative one"
    reg = ins.dst.register
    if reg.file is not RegisterFile.TEMP and reg not in outputs:
        return f"destination {reg}"
    if ins.opcode in (Opcode.MIN, Opcode.MAX) and rules.minmax != "d3d9":
        return f"minmax rule {rules.minmax!r}"
    for src in ins.srcs:
        if src.relative is not None or src.modifier is not SourceModifier.NONE:
            return "a relative or modified source"
        if src.register.file not in _READABLE:
            return f"source {src.register}"
        if src.register.file in (RegisterFile.INPUT, RegisterFile.TEXCOORD) and \
                src.register not in inputs:
            return f"source {src.register} not loaded"
    return None


class _Writer:
    """Source lines of one function."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def __call__(self, depth: int, text: str) -> None:
        self.lines.append("    " * depth + text)


def _mul(rules: Rules, a: str, b: str) -> str:
    if rules.legacy_mul:   # 0 * anything = 0 (inf and NaN included)
        return f"(ZERO if ({a} == ZERO or {b} == ZERO) else {a} * {b})"
    return f"({a} * {b})"


def _dot(rules: Rules, comps: Sequence[int]) -> str:
    acc = _mul(rules, f"s0_{comps[0]}", f"s1_{comps[0]}")
    for c in comps[1:]:
        acc = f"({acc} + {_mul(rules, f's0_{c}', f's1_{c}')})"
    return acc


def _results(ins: Instruction, mask: tuple[int, ...], rules: Rules, w: _Writer, d: int
             ) -> dict[int, str]:
    """Lines computing the instruction's results; {component: expression} (float32 or
    float64: the caller rounds once to float32, as the numpy engine's store does)."""
    op = ins.opcode
    per: Callable[[int], str] | None = None
    if op is Opcode.MOV:
        def per(c: int) -> str: return f"s0_{c}"
    elif op is Opcode.ADD:
        def per(c: int) -> str: return f"(s0_{c} + s1_{c})"
    elif op is Opcode.SUB:
        def per(c: int) -> str: return f"(s0_{c} - s1_{c})"
    elif op is Opcode.MUL:
        def per(c: int) -> str: return _mul(rules, f"s0_{c}", f"s1_{c}")
    elif op is Opcode.MAD:
        def per(c: int) -> str: return f"({_mul(rules, f's0_{c}', f's1_{c}')} + s2_{c})"
    elif op is Opcode.ABS:
        def per(c: int) -> str: return f"abs(s0_{c})"
    elif op is Opcode.MIN:   # d3d9: s0 < s1 ? s0 : s1 (NaN picks s1)
        def per(c: int) -> str: return f"(s0_{c} if s0_{c} < s1_{c} else s1_{c})"
    elif op is Opcode.MAX:
        def per(c: int) -> str: return f"(s0_{c} if s0_{c} >= s1_{c} else s1_{c})"
    elif op is Opcode.SLT:
        def per(c: int) -> str: return f"(ONE if s0_{c} < s1_{c} else ZERO)"
    elif op is Opcode.SGE:
        def per(c: int) -> str: return f"(ONE if s0_{c} >= s1_{c} else ZERO)"
    elif op is Opcode.CMP and rules.cmp_nan == "src1":
        def per(c: int) -> str: return f"(s2_{c} if s0_{c} < ZERO else s1_{c})"
    elif op is Opcode.CMP:
        def per(c: int) -> str: return f"(s1_{c} if s0_{c} >= ZERO else s2_{c})"
    elif op is Opcode.FRC:
        def per(c: int) -> str: return f"(s0_{c} - np.floor(s0_{c}))"
    elif op is Opcode.LRP:
        def per(c: int) -> str:
            return f"(s2_{c} + {_mul(rules, f's0_{c}', f'(s1_{c} - s2_{c})')})"
    if per is not None:
        return {c: per(c) for c in mask}
    if op in (Opcode.DP3, Opcode.DP4):
        w(d, f"v = {_dot(rules, (0, 1, 2) if op is Opcode.DP3 else (0, 1, 2, 3))}")
        return {c: "v" for c in mask}
    if op is Opcode.DP2ADD:
        w(d, f"v = {_dot(rules, (0, 1))} + s2_3")
        return {c: "v" for c in mask}
    if op is Opcode.CRS:
        out = {}
        for c in mask:
            if c == 3:
                continue   # crs never writes w
            i, j = (c + 1) % 3, (c + 2) % 3
            out[c] = f"({_mul(rules, f's0_{i}', f's1_{j}')} - {_mul(rules, f's0_{j}', f's1_{i}')})"
        return out
    if op is Opcode.RCP:
        w(d, "v = ONE / s0_3")
        if rules.rcp_zero == "flt_max":
            zero = "np.float32(math.copysign(MAXF, s0_3))" if rules.rcp_zero_signed else "MAXF"
            w(d, f"if s0_3 == ZERO: v = {zero}")
        elif not rules.rcp_zero_signed:
            w(d, "if s0_3 == ZERO: v = INF")
        return {c: "v" for c in mask}
    if op is Opcode.RSQ:
        w(d, "x = abs(np.float64(s0_3))")
        w(d, "v = 1.0 / np.sqrt(x)")
        if rules.rsq_zero == "flt_max":
            w(d, "if x == 0.0: v = MAXF64")
        return {c: "v" for c in mask}
    if op is Opcode.EXP:
        w(d, "v = np.exp2(np.float64(s0_3))")
        return {c: "v" for c in mask}
    if op is Opcode.LOG:
        _log(rules, "s0_3", "v", w, d)
        return {c: "v" for c in mask}
    if op is Opcode.POW:
        if rules.pow_mode == "exp_log":
            _log(rules, "s0_3", "lg", w, d)
            w(d, "m = s1_3 * np.float32(lg)")
            w(d, "v = np.exp2(np.float64(m))")
        else:
            w(d, "v = np.power(abs(np.float64(s0_3)), np.float64(s1_3))")
        return {c: "v" for c in mask}
    if op is Opcode.NRM:
        w(d, f"f = {_dot(rules, (0, 1, 2)).replace('s1_', 's0_')}")  # dp3(s, s)
        w(d, "k = np.float32(1.0 / np.sqrt(abs(np.float64(f))))")
        if rules.nrm_zero == "flt_max":
            w(d, "if f == ZERO: k = MAXF")
        if rules.nrm_zero == "zero":
            return {c: f"(ZERO if f == ZERO else s0_{c} * k)" for c in mask}
        return {c: f"(s0_{c} * k)" for c in mask}
    raise AssertionError(f"{op} has no generator")  # JIT_OPCODES and this function agree


def _log(rules: Rules, x: str, out: str, w: _Writer, d: int) -> None:
    w(d, f"x = abs(np.float64({x}))")
    w(d, f"{out} = np.log2(x)")
    if rules.log_zero == "flt_max":
        w(d, f"if x == 0.0: {out} = -MAXF64")


@dataclass(frozen=True)
class Segment:
    """One run of compiled steps: its name, the instructions it runs in order, and the
    temp components something after it may read (``live``; None: every one it writes).
    A temp component it writes and nothing reads later is left in a local, not stored."""

    name: str
    instructions: tuple[Instruction, ...]
    live: frozenset[tuple[Register, int]] | None = None


def writes(ins: Instruction) -> tuple[int, ...]:
    """The destination components a compiled instruction writes (``_results``' keys)."""
    assert ins.dst is not None   # step_reason admits only writing instructions
    mask = ins.dst.mask.components
    return tuple(c for c in mask if c != 3) if ins.opcode is Opcode.CRS else mask


# instructions whose generated code calls libm in float64 (no vector form without SVML): each
# runs as a lane loop of its own, so that it does not keep the loop around it scalar
_ALONE = frozenset({Opcode.EXP, Opcode.LOG, Opcode.POW})


def module_source(segments: Sequence[Segment], rules: Rules, inputs: Sequence[object],
                  outputs: Sequence[object], const_size: int) -> str:
    """The source of one module: one function, ``kernel``, running segment ``seg``."""
    w = _Writer()
    w(0, "# generated by ps2asm.interp.jit.codegen: do not edit")
    w(0, "import math")
    w(0, "import numpy as np")
    w(0, "from numba import carray, cfunc, types, uint64")
    w(0, "ZERO = np.float32(0.0)")
    w(0, "ONE = np.float32(1.0)")
    w(0, "INF = np.float32(np.inf)")
    w(0, f"MAXF = np.float32({rules.maxf!r})")
    w(0, f"MAXF64 = {rules.maxf!r}")
    w(0, f"BLOCK = {BLOCK}")
    bodies = []
    for seg in segments:
        lane = _Lane(inputs, outputs, const_size, seg.live)
        for ins in seg.instructions:
            if ins.opcode in _ALONE:
                lane.stage()
            _instruction(ins, rules, lane)
            if ins.opcode in _ALONE:
                lane.stage()
        bodies.append(lane.finish())
    w(0, f"SLOTS = {max(max((b.slots for b in bodies), default=0), 1)}   # rows of _S")
    w(0, "F = types.CPointer(types.float32)")
    w(0, "")
    w(0, "")
    # a C function (KERNEL_ARGS): its machine code is stored and loaded without numba
    # (store.py); the arrays are C-contiguous float32, passed as pointer and leading size
    w(0, "@cfunc(types.void(types.int64, types.int64, types.int64, types.int64, F, "
         "types.int64, F, types.int64, F, types.int64, F, types.int64, F), nogil=True, "
         "error_model=\"numpy\")")
    w(0, "def kernel(seg, start, stop, n, Tp, nt, Ip, ni, Cp, nc, Op, no, Sp):")
    w(1, "T = carray(Tp, (nt, 4, n))")
    w(1, "I = carray(Ip, (ni, 4, n))")
    w(1, "C = carray(Cp, (nc, 4))")
    w(1, "O = carray(Op, (no, 4, n))")
    w(1, "_S = carray(Sp, (SLOTS, BLOCK))")
    for k, body in enumerate(bodies):
        w(1, f"{'if' if k == 0 else 'elif'} seg == {k}:")
        w.lines += ["        " + line for line in body.lines]
    return "\n".join(w.lines) + "\n"


# the C signature of ``kernel``: segment, lanes [start, stop) of n, then each array as
# (pointer, leading size): temps (nt, 4, n), inputs (ni, 4, n), constants (nc, 4), outputs
# (no, 4, n), and the caller's block buffer (SLOTS, BLOCK), one per concurrent call
KERNEL_ARGS = ("seg", "start", "stop", "n", "T", "nt", "I", "ni", "C", "nc", "O", "no", "S")


@dataclass
class _Body:
    lines: list[str]
    slots: int


class _Lane:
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


def _instruction(ins: Instruction, rules: Rules, lane: _Lane) -> None:
    info = INSTRUCTIONS[ins.opcode]
    assert ins.dst is not None   # step_reason admits only writing instructions
    mask = ins.dst.mask.components
    lane.line(f"# {format_instruction(ins)}")   # no line number: one program, one kernel
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        if role not in (Role.VALUE, Role.SCALAR):
            continue
        swz = src.swizzle.components
        for p in components_read(info, k, mask):
            lane.line(f"s{k}_{p} = {'-' if src.negate else ''}{lane.read(src.register, swz[p])}")
    w = _Writer()
    vals = _results(ins, mask, rules, w, 0)
    for c, expr in vals.items():
        val = f"np.float32({expr})"
        if ins.saturate:   # [0, 1], NaN -> 0, -0 -> +0 (kernels.saturate)
            w(0, f"d_{c} = {val}")
            w(0, f"d_{c} = (d_{c} if d_{c} > ZERO else ZERO)")
            val = f"(d_{c} if d_{c} < ONE else ONE)"
        w(0, f"d_{c} = {val}")
    for text in w.lines:
        lane.line(text)
    for c in vals:   # every component computed before any is written (dst may be a source)
        lane.write(ins.dst.register, c, f"d_{c}")
