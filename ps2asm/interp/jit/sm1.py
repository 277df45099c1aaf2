"""Shader model 1 on the compiled engine: ps_1_1-1_4 and vs_1_1 arithmetic as numba source.

codegen.py writes one loop per instruction over a block's lanes; for SM1 programs it hands
the segment's instructions to ``Sm1Code.body`` instead, which writes what sm1_arith.py and
kernels.py compute for these models, step for step:

* ps_1_x registers in the profile's ps_1_x format: a fixed-point format (fx8, fx9_nv2x,
  fx_r200, fx12; registers, inputs and constants then float64, as the numpy engine keeps
  them) or fp32.  Every intermediate step the numpy kernels round (``Arith.r``: mad's
  product, lrp's difference and product, each dot-product term and partial sum) and every
  register write round with ``FXR``, numba code for ``FixedFormat.round`` (scale, rint or
  trunc, clamp to the range, NaN to 0, -0 to +0);
* source modifiers (``_bias``, ``_bx2``, ``1-x``, ``_x2``), then the negation, then one
  rounding to the register format (sm1_arith.modified_reader: the clamp of a modified value
  to the register range);
* result shifts (``_x2 _x4 _x8 _d2 _d4 _d8``): the unrounded result times 2**shift, then
  ``_sat``, then the write's rounding (sm1_arith.shifted);
* co-issue: a ``+`` pair is one loop that reads every source of both halves, computes both,
  then writes the second half and after it the first (sm1_arith.CoIssue's commit order);
* vs_1_1 in fp32: the SM2 arithmetic (codegen's own), lit, dst, the m#x# macros and the
  vs_1_1 forms of expp and logp (kernels.VS_1_1_FORMS).

What stays on numpy, recorded per step (``step_reasons``): the texture instructions, bem
and phase (sm1_texture.py), ``mov a0.x`` and ``c[a0.x + n]`` (the address register is not
compiled: both run as numpy closures on the same state), and a co-issued half whose
partner cannot be compiled (both halves then run on numpy, which keeps the pair's scratch).
The runner (jit/__init__.py) keeps the rest of the contract: temps zeroed per tile (SM1
reads of unwritten temps give 0), t# rows refreshed after a numpy texture step writes
them, and r0 copied to the colour output at the end of a ps_1_x tile (``colour_row``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...ir import (
    INSTRUCTIONS,
    LIT_POWER_LIMIT,
    Instruction,
    Opcode,
    Register,
    RegisterFile,
    Role,
    SourceModifier,
    components_read,
    format_instruction,
)
from ...numerics.formats import FixedFormat, Format
from ..engine import CompiledOp
from ..sm1_arith import COLOR_OUT
from .codegen import JIT_OPCODES, Rules, _operand, _results, _row, _Writer, is_fp32

if TYPE_CHECKING:
    from ..engine import Plan

__all__ = ["Sm1Code", "applies", "run_reason", "step_reasons", "input_written",
           "colour_row", "PIXEL_OPCODES", "VERTEX_OPCODES"]

M = SourceModifier

# ps_1_x arithmetic written here (bem, phase and the texture instructions are sm1_texture's)
PIXEL_OPCODES = frozenset({
    Opcode.MOV, Opcode.ADD, Opcode.SUB, Opcode.MUL, Opcode.MAD, Opcode.LRP, Opcode.DP3,
    Opcode.DP4, Opcode.CND, Opcode.CMP, Opcode.NOP,
})
_MACROS = frozenset({Opcode.M4X4, Opcode.M4X3, Opcode.M3X4, Opcode.M3X3, Opcode.M3X2})
# vs_1_1: codegen's SM2 arithmetic (fp32 registers) and the forms written here
VERTEX_OPCODES = frozenset(JIT_OPCODES | _MACROS | {
    Opcode.LIT, Opcode.DST, Opcode.EXPP, Opcode.LOGP, Opcode.NOP})
_OWN_VERTEX = _MACROS | {Opcode.LIT, Opcode.DST, Opcode.EXPP, Opcode.LOGP}
_READABLE = (RegisterFile.TEMP, RegisterFile.CONST, RegisterFile.INPUT, RegisterFile.TEXCOORD)


def applies(plan: Plan) -> bool:
    """Whether the run is shader model 1 (this module writes its kernels)."""
    return bool(plan.sm1_pixel or plan.vs_1_1)


def run_reason(plan: Plan) -> str | None:
    """Why no part of this SM1 run can be compiled (None: some can)."""
    fmt = plan.reg_fmt
    if isinstance(fmt, FixedFormat) and np.dtype(plan.cdt) == np.float64:
        return None
    if is_fp32(fmt) and np.dtype(plan.cdt) == np.float32:
        return None
    return f"{plan.shader.profile}: registers in {fmt.name}: shader model 1 is compiled in " \
        "fp32 and the fixed-point formats only"


@dataclass(frozen=True)
class Sm1Code:
    """What the SM1 writer needs to know about a run besides codegen.Rules (hashable: it
    is part of the generated module's memo key)."""

    dtype: str                 # the compute dtype: 'float64' (fixed point) or 'float32'
    pixel: bool                # ps_1_x (modifiers, fixed rounding); False: vs_1_1
    # a fixed-point register format: (2**fraction_bits, low and high in steps, truncating)
    fixed: tuple[float, float, float, bool] | None

    @classmethod
    def of(cls, plan: Plan) -> Sm1Code:
        fmt: Format = plan.reg_fmt
        fixed = None
        if isinstance(fmt, FixedFormat):
            scale = float(1 << fmt.fraction_bits)
            fixed = (scale, float(fmt.low) * scale, float(fmt.high) * scale,
                     fmt.rounding != "nearest_even")
        return cls(np.dtype(plan.cdt).name, bool(plan.sm1_pixel), fixed)

    # -- the module ------------------------------------------------------------------------
    def prelude(self, w: _Writer) -> None:
        """Module-level constants in the run's dtype, and the fixed-point rounding."""
        t = self.dtype
        for name, value in (("K0", 0.0), ("K1", 1.0), ("KH", 0.5), ("K2", 2.0)):
            w(0, f"{name} = np.{t}({value!r})")
        if self.fixed is None:
            return
        scale, low, high, truncate = self.fixed
        # FixedFormat.round, value for value: x * 2**f (exact), to an integer, NaN to 0,
        # clamped to the range (inf too), back (exact), -0 to +0, through float32 storage
        w(0, "")
        w(0, "")
        w(0, "@njit(inline='always')")
        w(0, "def FXR(x):")
        w(1, f"v = np.{'trunc' if truncate else 'rint'}(x * {scale!r})")
        w(1, "if v != v:")
        w(2, "return K0")
        w(1, f"if v < {low!r}:")
        w(2, f"v = {low!r}")
        w(1, f"elif v > {high!r}:")
        w(2, f"v = {high!r}")
        w(1, f"return np.float64(np.float32(v / {scale!r} + 0.0))")

    def body(self, instructions: Sequence[Instruction], rules: Rules, inputs: Sequence[object],
             outputs: Sequence[object], const_size: int, w: _Writer) -> None:
        """The lines of one segment: an instruction, or a co-issued pair, per lane loop."""
        k = 0
        while k < len(instructions):
            group = [instructions[k]]
            if k + 1 < len(instructions) and instructions[k + 1].coissue:
                group.append(instructions[k + 1])
            self._group(group, rules, inputs, outputs, const_size, w)
            k += len(group)

    # -- one loop --------------------------------------------------------------------------
    def _group(self, group: Sequence[Instruction], rules: Rules, inputs: Sequence[object],
               outputs: Sequence[object], const_size: int, w: _Writer) -> None:
        rows: dict[str, str] = {}
        loads: list[str] = []
        writing: list[tuple[Instruction, str]] = []
        for h, ins in enumerate(group):
            w(2, f"# {'+ ' if ins.coissue else ''}{format_instruction(ins)}")
            if ins.dst is None:
                continue   # nop
            p = f"h{h}_" if len(group) > 1 else ""
            loads += self._loads(ins, p, inputs, const_size, rows, w)
            writing.append((ins, p))
        if not writing:
            return
        targets: list[dict[int, str]] = []
        for ins, _ in writing:
            assert ins.dst is not None   # only writing instructions are in ``writing``
            reg = ins.dst.register
            view = (f"T[{reg.index}, {{c}}, lo:hi]" if reg.file is RegisterFile.TEMP else
                    f"o{list(outputs).index(reg)}[{{c}}, lo:hi]")
            targets.append({c: _row(rows, view.format(c=c), w)
                            for c in ins.dst.mask.components})
        w(2, "for i in range(hi - lo):")
        for line in loads:
            w(3, line)
        finals: list[dict[int, str]] = []
        for ins, p in writing:
            finals.append(self._compute(ins, p, rules, w, 3))
        # every source of the group read and every result computed before any write; the
        # second half writes first, the first half's components after it (CoIssue.commit)
        for vals, tgt in reversed(list(zip(finals, targets))):
            for c, name in vals.items():
                w(3, f"{tgt[c]}[i] = {name}")

    def _loads(self, ins: Instruction, p: str, inputs: Sequence[object], const_size: int,
               rows: dict[str, str], w: _Writer) -> list[str]:
        info = INSTRUCTIONS[ins.opcode]
        assert ins.dst is not None   # the caller passes writing instructions only
        mask = ins.dst.mask.components
        out: list[str] = []
        for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
            if role is Role.MATRIX:   # rows index..index+n-1, no swizzle (matrix_reader)
                for r in range(info.matrix_rows):
                    reg = Register(src.register.file, src.register.index + r)
                    for c in range(info.matrix_width):
                        out.append(f"{p}m{r}_{c} = "
                                   f"{_operand(reg, c, inputs, const_size, rows, w)}")
                continue
            if role not in (Role.VALUE, Role.SCALAR):
                continue
            swz = src.swizzle.components
            for q in components_read(info, k, mask):
                raw = _operand(src.register, swz[q], inputs, const_size, rows, w)
                out.append(f"{p}s{k}_{q} = {self._source(src.modifier, src.negate, raw)}")
        return out

    def _source(self, modifier: SourceModifier, negate: bool, x: str) -> str:
        """A source value: plain, or (ps_1_x) modified, negated and rounded to the register
        format (sm1_arith.modified_reader, with its exact arithmetic in the run's dtype)."""
        if not self.pixel or (modifier is M.NONE and not negate):
            return f"-{x}" if negate else x
        if modifier is M.BIAS:
            x = f"({x} - KH)"
        elif modifier is M.SIGNED_SCALE:
            x = f"(K2 * ({x} - KH))"
        elif modifier is M.COMPLEMENT:
            x = f"(K1 - {x})"
        elif modifier is M.X2:
            x = f"(K2 * {x})"
        if negate:
            x = f"(-{x})"
        return self._r(x)

    def _r(self, x: str) -> str:
        """One step rounded to the register format (Arith.r: the identity in fp32)."""
        return f"FXR({x})" if self.fixed is not None else x

    def _mul(self, rules: Rules, a: str, b: str) -> str:
        if rules.legacy_mul:   # 0 * anything = 0 (inf and NaN included)
            return f"(K0 if ({a} == K0 or {b} == K0) else {a} * {b})"
        return f"({a} * {b})"

    def _dot(self, rules: Rules, a: str, b: str, comps: Sequence[int]) -> str:
        """kernels._dot: every product and partial sum rounded but the last sum."""
        acc = self._mul(rules, f"{a}{comps[0]}", f"{b}{comps[0]}")
        for c in comps[1:]:
            acc = f"({self._r(acc)} + {self._r(self._mul(rules, f'{a}{c}', f'{b}{c}'))})"
        return acc

    def _compute(self, ins: Instruction, p: str, rules: Rules, w: _Writer, d: int
                 ) -> dict[int, str]:
        """Lines computing the instruction's final values; {component: variable}."""
        assert ins.dst is not None   # the caller passes writing instructions only
        mask = ins.dst.mask.components
        if not self.pixel and ins.opcode not in _OWN_VERTEX:
            vals = _results(ins, mask, rules, w, d)   # SM2 arithmetic in fp32
        else:
            vals = self._own(ins, p, mask, rules, w, d)
        dt = self.dtype
        selecting = INSTRUCTIONS[ins.opcode].exact_result and not ins.shift
        out: dict[int, str] = {}
        for c, expr in vals.items():
            name = f"{p}d_{c}"
            val = f"np.{dt}({expr})"
            if ins.shift:   # the exact result times 2**shift (sm1_arith.shifted)
                val = f"({val} * np.{dt}({2.0 ** ins.shift!r}))"
            if ins.saturate:   # [0, 1], NaN -> 0, -0 -> +0 (kernels.saturate)
                w(d, f"{name} = {val}")
                w(d, f"{name} = ({name} if {name} > K0 else K0)")
                val = f"({name} if {name} < K1 else K1)"
            if self.fixed is not None and not selecting:
                val = f"FXR({val})"   # the register write's rounding
            w(d, f"{name} = {val}")
            out[c] = name
        return out

    def _own(self, ins: Instruction, p: str, mask: Sequence[int], rules: Rules, w: _Writer,
             d: int) -> dict[int, str]:
        """The kernels this module writes (kernels.py's, with the intermediate roundings)."""
        op = ins.opcode
        s0, s1, s2 = f"{p}s0_", f"{p}s1_", f"{p}s2_"
        r, mul = self._r, self._mul
        if op is Opcode.MOV:
            return {c: f"{s0}{c}" for c in mask}
        if op is Opcode.ADD:
            return {c: f"({s0}{c} + {s1}{c})" for c in mask}
        if op is Opcode.SUB:
            return {c: f"({s0}{c} - {s1}{c})" for c in mask}
        if op is Opcode.MUL:
            return {c: mul(rules, f"{s0}{c}", f"{s1}{c}") for c in mask}
        if op is Opcode.MAD:
            return {c: f"({r(mul(rules, f'{s0}{c}', f'{s1}{c}'))} + {s2}{c})" for c in mask}
        if op is Opcode.LRP:   # s2 + s0*(s1 - s2), both steps rounded
            return {c: f"({s2}{c} + {r(mul(rules, f'{s0}{c}', r(f'({s1}{c} - {s2}{c})')))})"
                    for c in mask}
        if op is Opcode.CND:   # s0 > 0.5 ? s1 : s2 per component (NaN picks s2)
            return {c: f"({s1}{c} if {s0}{c} > KH else {s2}{c})" for c in mask}
        if op is Opcode.CMP and rules.cmp_nan == "src1":
            return {c: f"({s2}{c} if {s0}{c} < K0 else {s1}{c})" for c in mask}
        if op is Opcode.CMP:
            return {c: f"({s1}{c} if {s0}{c} >= K0 else {s2}{c})" for c in mask}
        if op in (Opcode.DP3, Opcode.DP4):
            comps: tuple[int, ...] = (0, 1, 2) if op is Opcode.DP3 else (0, 1, 2, 3)
            w(d, f"{p}v = {self._dot(rules, s0, s1, comps)}")
            return {c: f"{p}v" for c in mask}
        if op in _MACROS:   # row c of the matrix against the vector (kernels._matrix)
            comps = tuple(range(INSTRUCTIONS[op].matrix_width))
            return {c: self._dot(rules, s0, f"{p}m{c}_", comps) for c in mask}
        if op is Opcode.DST:
            vals = {0: "K1", 1: mul(rules, f"{s0}1", f"{s1}1"), 2: f"{s0}2", 3: f"{s1}3"}
            return {c: vals[c] for c in mask}
        if op is Opcode.LIT:
            return self._lit(s0, mask, w, d)
        if op is Opcode.EXPP:   # vs_1_1: 2**floor(x), x - floor(x), 2**x, 1
            w(d, f"{p}x = np.float64({s0}3)")
            w(d, f"{p}f = np.floor({p}x)")
            vals = {0: f"np.exp2({p}f)", 1: f"({p}x - {p}f)", 2: f"np.exp2({p}x)", 3: "K1"}
            return {c: vals[c] for c in mask}
        if op is Opcode.LOGP:
            return self._logp(s0, p, mask, rules, w, d)
        raise AssertionError(f"{op} has no SM1 generator")  # step_reasons admits only these

    def _lit(self, s0: str, mask: Sequence[int], w: _Writer, d: int) -> dict[int, str]:
        vals = {0: "K1", 3: "K1", 1: f"({s0}0 if {s0}0 > K0 else K0)"}
        if 2 in mask:   # x > 0 and y > 0: y ** clamp(w, -limit, limit) in float64
            w(d, f"lp = np.float64({s0}3)")
            w(d, f"if lp < -{LIT_POWER_LIMIT!r}:")
            w(d + 1, f"lp = -{LIT_POWER_LIMIT!r}")
            w(d, f"elif lp > {LIT_POWER_LIMIT!r}:")
            w(d + 1, f"lp = {LIT_POWER_LIMIT!r}")
            w(d, f"lz = np.power(np.float64({s0}1), lp) if ({s0}0 > K0 and {s0}1 > K0) "
                 "else 0.0")
            vals[2] = "lz"
        return {c: vals[c] for c in mask}

    def _logp(self, s0: str, p: str, mask: Sequence[int], rules: Rules, w: _Writer, d: int
              ) -> dict[int, str]:
        """vs_1_1 logp: exponent, mantissa in [1, 2), log2|x|, 1 (kernels.k_logp_1_1; numpy's
        frexp gives (x, 0) for inf and NaN)."""
        low = "-MAXF64" if rules.log_zero == "flt_max" else "-np.inf"
        w(d, f"{p}x = abs(np.float64({s0}3))")
        w(d, f"if {p}x == 0.0:")
        w(d + 1, f"{p}e = {low}")
        w(d + 1, f"{p}m = 1.0")
        w(d + 1, f"{p}g = {low}")
        w(d, f"elif math.isinf({p}x) or math.isnan({p}x):")
        w(d + 1, f"{p}e = -1.0")
        w(d + 1, f"{p}m = 2.0 * {p}x")
        w(d + 1, f"{p}g = np.log2({p}x)")
        w(d, "else:")
        w(d + 1, f"{p}mm, {p}ee = math.frexp({p}x)")
        w(d + 1, f"{p}e = np.float64({p}ee - 1)")
        w(d + 1, f"{p}m = 2.0 * {p}mm")
        w(d + 1, f"{p}g = np.log2({p}x)")
        vals = {0: f"{p}e", 1: f"{p}m", 2: f"{p}g", 3: "K1"}
        return {c: vals[c] for c in mask}


# -- which steps compile ---------------------------------------------------------------------

def step_reasons(plan: Plan, rules: Rules) -> dict[int, str | None]:
    """Per scheduled instruction index: why it runs on numpy (None: compiled here)."""
    inputs = list(plan.input_reads)
    reasons = {index: _reason(plan, op, rules, inputs) for index, op in plan.ops.items()}
    # a co-issued pair shares a scratch register: both halves compiled, or neither
    for index, op in plan.ops.items():
        if op.ins.coissue and index - 1 in reasons:
            first, second = reasons[index - 1], reasons[index]
            if first is None and second is not None:
                reasons[index - 1] = f"co-issued with line {op.line}, which runs on numpy"
            elif second is None and first is not None:
                reasons[index] = f"co-issued with line {plan.ops[index - 1].line}, which " \
                    "runs on numpy"
    return reasons


def _reason(plan: Plan, op: object, rules: Rules, inputs: Sequence[Register]) -> str | None:
    if type(op) is not CompiledOp:
        return f"{op.ins.opcode.value} runs on the numpy engine (not compiled yet)"  # type: ignore[attr-defined]
    ins = op.ins
    if op.fmt is not plan.reg_fmt:
        return f"registers in {op.fmt.name} (_pp)"
    allowed = PIXEL_OPCODES if plan.sm1_pixel else VERTEX_OPCODES
    if ins.opcode not in allowed:
        return f"{ins.opcode.value} is not compiled yet"
    if ins.predicate is not None:
        return "a predicate"
    if ins.dst is None:
        return None if ins.opcode is Opcode.NOP else "no destination"
    if ins.dst.relative is not None:
        return "a relative destination"
    reg = ins.dst.register
    if reg.file is RegisterFile.ADDR:
        return "mov a0.x: the address register is not compiled"
    if reg.file is not RegisterFile.TEMP and reg not in plan.outputs:
        return f"destination {reg}"
    if ins.opcode in (Opcode.MIN, Opcode.MAX) and rules.minmax != "d3d9":
        return f"minmax rule {rules.minmax!r}"
    info = INSTRUCTIONS[ins.opcode]
    for src, role in zip(ins.srcs, info.roles):
        if src.relative is not None:
            return "a relative source (the address register is not compiled)"
        regs = [src.register]
        if role is Role.MATRIX:
            regs = [Register(src.register.file, src.register.index + r)
                    for r in range(info.matrix_rows)]
            if src.negate or src.modifier is not M.NONE:
                return "a modified matrix operand"
        elif role not in (Role.VALUE, Role.SCALAR):
            continue
        elif src.modifier is not M.NONE and (not plan.sm1_pixel or src.modifier not in (
                M.BIAS, M.SIGNED_SCALE, M.COMPLEMENT, M.X2)):
            return f"source modifier {src.modifier.value}"
        for r in regs:
            if r.file not in _READABLE:
                return f"source {r}"
            if r.file in (RegisterFile.INPUT, RegisterFile.TEXCOORD) and r not in inputs:
                return f"source {r} not loaded"
    return None


# -- the runner's side -------------------------------------------------------------------

def input_written(op: object, inputs: Sequence[Register]) -> int | None:
    """The index in ``inputs`` of the t# a numpy step writes (ps_1_1-1_3's texture
    instructions replace the t# rows), whose kernel copy the runner then refreshes."""
    ins = getattr(op, "ins", None)
    if ins is None or ins.dst is None:
        return None
    reg = ins.dst.register
    return list(inputs).index(reg) if reg in inputs else None


def colour_row(plan: Plan, outputs: Sequence[Register]) -> int | None:
    """The index in ``outputs`` that r0 is copied to after a ps_1_x tile (Plan.run_tile:
    r0 is the colour), or None."""
    if plan.sm1_pixel and 0 in plan.info.temps and COLOR_OUT in outputs:
        return list(outputs).index(COLOR_OUT)
    return None
