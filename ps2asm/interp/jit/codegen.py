"""Python source for numba: one structure-of-arrays kernel per run of compiled steps.

The engine's schedule (engine.Plan) is cut into segments: maximal runs of arithmetic steps
this module can write (``step_reason`` says why a step cannot), and the steps between them,
which stay the numpy engine's own closures (texture lookups, kill, anything outside the
subset).  Each segment becomes one function over a tile's registers, the same arrays the
numpy engine uses: temps ``T`` (count, 4, n), the loaded inputs ``I`` (k, 4, n), the
constant table ``C`` (size, 4) and one (4, n) array per output.  A call runs lanes
[start, stop) without the GIL (``nogil``), so the caller runs parts of a tile on threads;
inside, lanes go in blocks, and each instruction is one loop over a block's lanes
(structure of arrays: the block's rows stay in cache between instructions).

Bit identity with the numpy engine (kernels.py) holds by construction for the subset: fp32
registers in a float32 compute dtype, where every rounding of ``Arith.r`` is the identity;
the same evaluation orders; float32 arithmetic without contraction (numba's default: no
fastmath, so no fused multiply-add); float64 transcendentals rounded once to float32, as
the numpy kernels do; ``error_model="numpy"`` so that x/0 gives inf as numpy does.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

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
    """One generated function: its name and the instructions it runs, in order."""

    name: str
    instructions: tuple[Instruction, ...]


class Variant(NamedTuple):
    """What the functions of a family of programs take besides the SM2 arguments (numba
    signature types, parameter names) and the writer of their instructions (jit/flow.py)."""

    signature: str
    params: str
    instruction: Callable[..., None]


def module_source(segments: Sequence[Segment], rules: Rules, inputs: Sequence[object],
                  outputs: Sequence[object], const_size: int,
                  variant: Variant | None = None) -> str:
    """The source of one module holding every segment's function."""
    w = _Writer()
    w(0, "# generated by ps2asm.interp.jit.codegen: do not edit")
    w(0, "import math")
    w(0, "import numpy as np")
    w(0, "from numba import njit")
    w(0, "ZERO = np.float32(0.0)")
    w(0, "ONE = np.float32(1.0)")
    w(0, "INF = np.float32(np.inf)")
    w(0, f"MAXF = np.float32({rules.maxf!r})")
    w(0, f"MAXF64 = {rules.maxf!r}")
    w(0, f"BLOCK = {BLOCK}")
    out_names = [f"o{k}" for k in range(len(outputs))]
    # one signature, C-contiguous arrays (the runner passes only those): compiled once,
    # eagerly, and the inner loops vectorise
    sig = "void(int64, int64, float32[:, :, ::1], float32[:, :, ::1], float32[:, ::1]" + \
        (", " + variant.signature if variant else "") + ", float32[:, ::1]" * len(outputs) + ")"
    params = "start, stop, T, I, C" + (", " + variant.params if variant else "")
    emit = variant.instruction if variant else _instruction
    for seg in segments:
        w(0, "")
        w(0, "")
        w(0, f'@njit("{sig}", nogil=True, cache=True, error_model="numpy")')
        w(0, f"def {seg.name}({params}{''.join(', ' + o for o in out_names)}):")
        w(1, "for lo in range(start, stop, BLOCK):")
        w(2, "hi = min(stop, lo + BLOCK)")
        for ins in seg.instructions:
            emit(ins, rules, inputs, outputs, const_size, w)
    return "\n".join(w.lines) + "\n"


def _instruction(ins: Instruction, rules: Rules, inputs: Sequence[object],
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
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        if role not in (Role.VALUE, Role.SCALAR):
            continue
        swz = src.swizzle.components
        for p in components_read(info, k, mask):
            text = _operand(src.register, swz[p], inputs, const_size, rows, w)
            loads.append(f"s{k}_{p} = {'-' if src.negate else ''}{text}")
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
    vals = _results(ins, mask, rules, w, 3)
    for c, expr in vals.items():
        val = f"np.float32({expr})"
        if ins.saturate:   # [0, 1], NaN -> 0, -0 -> +0 (kernels.saturate)
            w(3, f"d_{c} = {val}")
            w(3, f"d_{c} = (d_{c} if d_{c} > ZERO else ZERO)")
            val = f"(d_{c} if d_{c} < ONE else ONE)"
        w(3, f"d_{c} = {val}")
    for c in vals:   # every component computed before any is written (dst may be a source)
        w(3, f"{targets[c]}[i] = d_{c}")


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
