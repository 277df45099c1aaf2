"""One instruction's view of the emitter: source expressions, elementary steps, the write.

Rules in ``rules.py`` build GLSL expression text through this object, so that swizzles,
negation, relative addressing, the profile's special rules and precision emulation are
spelled in one place.  Rules return the *unrounded* final step; ``write`` applies ``_sat``,
rounds to the destination's format and assigns through the write mask (the interpreter's
engine does the same, ``ps2asm.interp.kernels``).
"""
from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import NoReturn

from ..diagnostics import Diagnostic, ShaderError
from ..ir import (
    COMPONENTS,
    Dst,
    Instruction,
    Register,
    RegisterFiles,
    RelativeAddress,
    Src,
)
from .emitter_view import EmitterView
from .literals import FLT_MAX, float_literal
from .precision import format_key
from .sm1 import VALUE_MODIFIERS, apply_modifier, shift_scale, writes_texture_registers

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook


class InstructionContext:
    def __init__(self, emitter: EmitterView, ins: Instruction) -> None:
        self.em = emitter
        self.ins = ins
        self.target = emitter.target
        self.profile = emitter.numerics
        self.fmt = emitter.instruction_format(ins)  # None: no rounding (float32)
        self.read_fmt = self.fmt if ins.partial and self.fmt is not emitter.full_format else None
        self.lines: list[str] = []
        self._rounded: set[str] = set()  # expressions already rounded to self.fmt
        self.exact = emitter.exact_steps_for(self.fmt)
        self._key = format_key(self.fmt) if self.exact and self.fmt is not None else ""
        self._locals = 0
        self._materialized: dict[int, str] = {}
        self.p = "precise " if self.target.precise else ""

    # --- errors -----------------------------------------------------------------------
    def fail(self, message: str, rule: str = "glsl-target") -> NoReturn:
        raise ShaderError(Diagnostic(message, self.ins.span, rule,
                                     filename=self.em.filename))

    # --- numbers ----------------------------------------------------------------------
    def lit(self, value: float) -> str:
        return float_literal(value, self.target)

    @property
    def maxf(self) -> str:
        """The profile's FLT_MAX: the largest finite value of the instruction's format."""
        limit = float(getattr(self.profile, "flt_max", FLT_MAX) or FLT_MAX)
        if self.fmt is not None and getattr(self.fmt, "max_finite", None) is not None:
            limit = min(limit, float(self.fmt.max_finite))
        return self.lit(min(limit, FLT_MAX))

    @property
    def inf(self) -> str:
        return self.lit(float("inf"))

    def rule(self, name: str, default: str) -> str:
        return str(getattr(self.profile, name, default))

    # --- elementary steps -------------------------------------------------------------
    def r(self, expr: str) -> str:
        """Round one intermediate step to the instruction's format (no-op for float32)."""
        if self.fmt is None or expr in self._rounded:
            return expr
        return f"{self.em.rounding(self.fmt)}({expr})"

    # + - * / : plain float32 operations, or for formats float32 would double-round (fp24)
    # helpers that round the exact result (``precision.exact_step_helpers``)
    def _step(self, op: str, a: str, b: str, symbol: str) -> str:
        if self.exact:
            assert self.fmt is not None  # exact steps exist only for a rounded format
            expr = f"{self.em.exact_steps(self.fmt)}{op}_{self._key}({a}, {b})"
            self._rounded.add(expr)
            return expr
        return f"({a} {symbol} {b})"

    def add(self, a: str, b: str) -> str:
        return self._step("add", a, b, "+")

    def sub(self, a: str, b: str) -> str:
        return self._step("sub", a, b, "-")

    def div(self, a: str, b: str) -> str:
        return self._step("div", a, b, "/")

    def mul(self, a: str, b: str) -> str:
        legacy = self.rule("mul_zero", "ieee") == "legacy"
        if self.exact:
            return self._step("lmul" if legacy else "mul", a, b, "*")
        if legacy:
            return f"{self.em.helper('d3d_lmul')}({a}, {b})"
        return f"({a} * {b})"

    def call(self, helper: str, *args: str) -> str:
        return f"{self.em.helper(helper)}({', '.join(args)})"

    def local(self, expr: str, glsl_type: str = "float") -> str:
        """Bind an intermediate to a fresh local (precise in glsl450), return its name."""
        name = f"q{self._locals}"
        self._locals += 1
        self.lines.append(f"{self.p}{glsl_type} {name} = {expr};")
        return name

    # --- sources ----------------------------------------------------------------------
    def register_value(self, reg: Register, src: Src | None = None) -> str:
        """vec4 expression of a register before swizzle/negate (rounded when emulating)."""
        em = self.em
        f = reg.file
        if f is R.CONST:
            if src is not None and src.relative is not None:
                if self.target.constant_loop_bounds and not em.is_vertex:
                    self.fail(f"target {self.target.name} cannot index the constant file "
                              f"with {src.relative.text()} in a fragment shader (ES 1.00 "
                              "appendix A: only constant-index-expressions)")
                index = relative_index(src.relative, reg.index)
                return em.full_read(f"{em.relative_fetch()}({index})")
            baked = em.baked_literal(reg)
            if baked is not None:
                return em.full_read(baked)
            return em.full_read(f"{em.constant_array('c')}[{reg.index}]")
        alias = em.read_aliases.get(reg) if em.read_aliases else None
        if alias is not None:  # a co-issued half reads the register as before the pair
            return alias
        if f is R.TEMP:
            return f"r{reg.index}"
        if f is R.INPUT and src is not None and src.relative is not None:
            return em.relative_input(relative_index(src.relative, reg.index))
        if f is R.TEXCOORD and writes_texture_registers(em.program.profile):
            return em.register_variable(reg)
        if f in (R.INPUT, R.TEXCOORD):
            return em.input_read(reg)
        if f is R.POSITION_IN:
            return em.full_read("vec4(gl_FragCoord.xy - 0.5, 0.0, 0.0)")  # D3D9 centres: integers
        if f is R.FACE_IN:
            return "vec4(gl_FrontFacing ? 1.0 : -1.0)"
        if f is R.OUTPUT:
            return em.register_variable(reg)  # vs_3_0 may read back what it wrote
        self.fail(f"register {reg} cannot be read here")

    def src(self, i: int) -> str:
        """Source i as a vec4 expression: swizzle, negate, and _pp rounding applied."""
        src = self.ins.srcs[i]
        expr = self.register_value(src.register, src)
        if not src.swizzle.is_identity:
            expr = f"{expr}.{_expand(src)}"
        expr = apply_modifier(expr, src.modifier)
        if src.negate:
            expr = f"(-{expr})"
        expr = self._modified_rounding(src, expr)
        if self.read_fmt is not None:
            expr = f"{self.em.rounding(self.read_fmt)}({expr})"
        return expr

    def _modified_rounding(self, src: Src, expr: str) -> str:
        """ps_1_x: a modified or negated source is a register-format value (a fixed-point
        pipe has no wider operand: R200's -8 - 0.5 reads as -8), as the interpreter's
        ``sm1_arith.modified_reader`` rounds it."""
        if not self.em.pixel_sm1 or self.fmt is None:
            return expr
        if src.negate or src.modifier in VALUE_MODIFIERS:
            return f"{self.em.rounding(self.fmt)}({expr})"
        return expr

    def vec(self, i: int) -> str:
        """Source i bound to a local vec4 (for rules that pick components)."""
        if i not in self._materialized:
            self._materialized[i] = self.local(self.src(i), "vec4")
        return self._materialized[i]

    def comp(self, i: int, c: int) -> str:
        """Result-side component c of source i (after the swizzle)."""
        return f"{self.vec(i)}.{COMPONENTS[c]}"

    def scalar(self, i: int) -> str:
        """The replicate component a scalar instruction reads (the swizzle's last one)."""
        return self.local(self.scalar_expr(i))

    def scalar_expr(self, i: int) -> str:
        """``scalar(i)`` as an expression, bound to no local (flow conditions)."""
        src = self.ins.srcs[i]
        expr = self.register_value(src.register, src)
        expr = f"{expr}.{COMPONENTS[src.swizzle.scalar_component]}"
        expr = apply_modifier(expr, src.modifier)
        if src.negate:
            expr = f"(-{expr})"
        expr = self._modified_rounding(src, expr)
        if self.read_fmt is not None:
            expr = f"{self.em.rounding(self.read_fmt)}({expr})"
        return expr

    def matrix_row(self, k: int) -> str:
        """Row k of a macro's matrix operand (src1 + k), bound to a local vec4."""
        src = self.ins.srcs[1]
        reg = Register(src.register.file, src.register.index + k)
        expr = self.register_value(reg, Src(reg, relative=src.relative))
        if self.read_fmt is not None:
            expr = f"{self.em.rounding(self.read_fmt)}({expr})"
        return self.local(expr, "vec4")

    def dot(self, a: str, b: str, comps: Sequence[int]) -> str:
        """((a0*b0 + a1*b1) + a2*b2) + a3*b3, written out (llvmpipe's dot() sums in
        reverse), every product and partial sum rounded but the last."""
        acc = self.mul(f"{a}.{COMPONENTS[comps[0]]}", f"{b}.{COMPONENTS[comps[0]]}")
        for c in comps[1:]:
            term = self.mul(f"{a}.{COMPONENTS[c]}", f"{b}.{COMPONENTS[c]}")
            acc = self.add(self.r(acc), self.r(term))
        return acc

    # --- the write --------------------------------------------------------------------
    @property
    def dst(self) -> Dst:
        """The destination (only the rules of instructions that have one read it)."""
        assert self.ins.dst is not None, self.ins.opcode
        return self.ins.dst

    def write(self, value: str, scalar: bool = False) -> None:
        """Assign value (vec4, or a float replicated) through the destination mask."""
        dst = self.dst
        mask = dst.mask.components
        if scalar:
            value = self.local(value)
            value = f"vec4({value})"
        scale = shift_scale(self.ins.shift)
        if scale is not None:  # a power of two: exact, before _sat ("Instruction Modifiers")
            value = f"({value} * {scale})"
        if self.ins.saturate:
            value = self.call("d3d_sat", value)
        value = self.em.write_rounding(self.ins, value)
        self.assign(dst, value, mask)

    def assign(self, dst: Dst, value: str, mask: Sequence[int], glsl_type: str = "vec4") -> None:
        """``dst.mask = value.mask``, through the instruction's predicate (component c is
        written where p0's swizzled component c is true) and a relative destination
        (vs_3_0 ``o[a0.x + n]``: an if-chain over the declared outputs, no array index)."""
        pred = self.ins.predicate
        letters = _letters(tuple(mask))
        if dst.relative is not None:
            index = self.local(relative_index(dst.relative, dst.register.index), "int")
            v = self.local(value, glsl_type)
            chain = []
            for reg in self.em.relative_outputs():
                cond = f"{index} == {reg.index}"
                chain.append(f"if ({cond}) {{ {self._masked(reg, v, mask, pred)} }}")
            self.lines.append(" else ".join(chain) if chain else "/* no output declared */")
            return
        name = self.em.register_variable(dst.register)
        if pred is None:
            if len(mask) == 4:
                self.lines.append(f"{name} = {value};")
            else:
                self.lines.append(f"{name}.{letters} = ({value}).{letters};")
            return
        v = self.local(value, glsl_type)
        self.lines.append(self._masked(dst.register, v, mask, pred))

    def _masked(self, reg: Register, v: str, mask: Sequence[int], pred) -> str:
        name = self.em.register_variable(reg)
        if pred is None:
            letters = "".join(COMPONENTS[c] for c in mask)
            return f"{name}.{letters} = {v}.{letters};" if len(mask) < 4 else f"{name} = {v};"
        parts = []
        for c in mask:
            k = COMPONENTS[c]
            test = f"p0.{COMPONENTS[pred.swizzle.components[c]]}"
            parts.append(f"if ({'!' if pred.negate else ''}{test}) {name}.{k} = {v}.{k};")
        return " ".join(parts)

    def per_component(self, values: dict[int, str]) -> str:
        """A vec4 constructor with the given components (others 0.0, never written)."""
        return "vec4(" + ", ".join(values.get(c, "0.0") for c in range(4)) + ")"


def relative_index(rel: RelativeAddress, offset: int) -> str:
    """The GLSL int of ``[a0.c + n]`` / ``[aL + n]`` (the offset is the register's index)."""
    index = "aL" if rel.register.file is R.LOOP else f"a0.{COMPONENTS[rel.component]}"
    return f"{index} + {offset}" if offset else index


def _expand(src: Src) -> str:
    return _letters(src.swizzle.components)


@lru_cache(maxsize=512)  # every write and swizzled read spells a few of the 256 patterns
def _letters(components: Sequence[int]) -> str:
    return "".join(COMPONENTS[c] for c in components)
