"""``emit``: a validated SM2 program -> one GLSL shader and its interface.

Layout of the emitted text: version and precision lines, the uniforms / samplers / inputs /
outputs the program uses, the registers as globals (``precise`` in glsl450, so nothing is
folded or fused), helper functions and ``main`` (subroutines inlined at their calls).  Every
line that comes from an instruction ends with ``// asm line N: <asm text>``.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import NoReturn

from ..diagnostics import Diagnostic, ShaderError, Span, UsageError
from ..ir import (
    COMPONENTS,
    Comparison,
    Declaration,
    Definition,
    Instruction,
    Opcode,
    Program,
    Register,
    RegisterFile,
    SamplerType,
    Src,
    Usage,
    format_instruction,
    require,
)
from ..numerics import Format, HardwareProfile, get_profile
from ..numerics.formats import FORMATS
from ..shader import Shader, from_program
from . import declarations, sm1
from .glsl_module import GlslModule
from .helpers import helper_source
from .literals import float_literal, vec4_literal
from .operands import InstructionContext
from .precision import (
    exact_step_helpers,
    fixed_point_of,
    format_key,
    needs_exact_steps,
    needs_rounding,
    rounding_function_name,
    rounding_helper,
)
from .resources import constant_array_name, input_name, register_variable, sampler_name, scan
from .rules import RULES
from .sm1_rules import SM1_FORMS
from .targets import Target, get_target

# the float formats, and every fixed-point format numerics defines (the ps_1_x pipes)
EMULATIONS = ("fp16", "fp24") + tuple(name for name, fmt in FORMATS.items()
                                     if fixed_point_of(fmt) is not None)


def emit(shader: Shader | Program, target: str | Target = "glsl330", *,
         emulate: str | None = None, profile: str | HardwareProfile | None = None,
         d3d9_position_fixup: bool = False,
         stage_samplers: Mapping[int, str] | None = None) -> GlslModule:
    """Translate a validated ``Shader`` (or an IR ``Program``) to GLSL for ``target``.

    ``emulate`` ('fp16' | 'fp24') rounds like the interpreter at that precision (targets with
    bit casts only); a fixed-point format's name (``EMULATIONS``) quantises and clamps every
    ps_1_x register write to it (every target); ``profile`` names the numerics profile
    (default 'ieee'; its ``ps_1x`` format is the ps_1_x pipe's);
    ``d3d9_position_fixup`` adds the ``posFixup`` uniform and D3D9's clip-space conventions.
    ``stage_samplers`` ({stage: '2d' | 'cube' | 'volume'}) gives the kind of texture bound to
    each ps_1_x stage (ps_1_x declares no samplers: 2D where not given).
    Raises ``ShaderError`` for what a target cannot express, ``UsageError`` for bad arguments.
    """
    return Emitter(shader, target, emulate, profile, d3d9_position_fixup, stage_samplers).run()


def _validated(shader: object) -> Shader:
    if isinstance(shader, Program):
        return from_program(shader)
    if isinstance(shader, Shader):
        return shader.validated()
    raise UsageError("shader", f"expected a ps2asm.Shader or an IR Program, not "
                     f"{type(shader).__name__}")


class Emitter:
    def __init__(self, shader: Shader | Program, target: str | Target, emulate: str | None,
                 profile: str | HardwareProfile | None, fixup: bool,
                 stage_samplers: Mapping[int, str] | None = None) -> None:
        self.shader = _validated(shader)
        require("glsl", self.shader.program)
        self.program: Program = self.shader.program
        assert self.shader.info is not None  # _validated validates
        self.info = self.shader.info
        self.filename = self.shader.filename
        self.target: Target = get_target(target)
        if emulate is not None and emulate not in EMULATIONS:
            raise UsageError("emulate", f"expected one of {', '.join(EMULATIONS)} or None, "
                             f"not {emulate!r}")
        self.emulate = emulate
        self.profile_name = profile
        self.fixup = bool(fixup)
        self.is_vertex = self.program.profile.is_vertex
        self.numerics, self.full_format, self.partial_format = self._formats()
        self.sampler_types = dict(self.info.samplers)
        self.sm1 = sm1.is_sm1(self.program.profile)
        self.pixel_sm1 = sm1.is_pixel_sm1(self.program.profile)
        if self.pixel_sm1 and stage_samplers:
            self.sampler_types.update(sm1.stage_sampler_types(stage_samplers))
        self.res = scan(self.program, self.sampler_types)
        sm1.extend_resources(self.program, self.res, self.sampler_types)
        self.read_aliases: dict[Register, str] = {}
        self.definitions: dict[Register, Definition] = dict(self.info.definitions)
        self._check_target()
        self._helpers: dict[str, str] = {}
        self._baked_literals: dict[int, str | None] = {}  # c# index -> vec4 literal
        self.indent = 1
        self._flow_counter = 0
        self._span: Span | None = None  # span of the instruction being emitted (diagnostics)

    def _check_target(self) -> None:
        """Refuse, at the first instruction that needs it, what the target cannot spell."""
        t = self.target
        for ins in self.program.instructions:
            self._span = ins.span
            op = ins.opcode
            if op in (Opcode.DSX, Opcode.DSY) and t.name == "es100":
                self.fail_target(f"target {t.name} cannot express {op.value}: dFdx/dFdy need "
                                 "OES_standard_derivatives in ES 1.00")
            if op is Opcode.TEXLDD and not t.modern_io:
                self.fail_target(f"target {t.name} cannot express texldd: textureGrad is "
                                 "GLSL 1.30 / ES 3.00 (ARB/EXT_shader_texture_lod before)")
            if op is Opcode.TEXLDL and not t.modern_io and (not self.is_vertex or not t.es):
                self.fail_target(f"target {t.name} cannot express texldl here: texture2DLod "
                                 "is vertex-only in ES 1.00 and needs "
                                 "ARB_shader_texture_lod in GLSL 1.10")
        self._span = None

    # --- numerics -------------------------------------------------------------------------
    def _formats(self) -> tuple[HardwareProfile, Format | None, Format | None]:
        # the same resolution as the interpreter's run(profile=, precision=)
        prof = get_profile(self.profile_name, self.emulate)
        full: Format | None
        partial: Format | None
        ps_1x: Format | None = getattr(prof, "ps_1x", None)  # the ps_1_x pipe's format
        if self.is_vertex:
            full = partial = prof.vertex
            if fixed_point_of(full) is not None:  # fixed point is a pixel-pipe format
                full = partial = None
        elif sm1.is_pixel_sm1(self.program.profile) and ps_1x is not None:
            # the ps_1_x pipe's own format (fixed point on DX8-class profiles); no _pp
            full = partial = ps_1x
        else:
            full = prof.full
            partial = prof.partial if prof.honour_partial else prof.full
        return (prof, full if full is not None and needs_rounding(full) else None,
                partial if partial is not None and needs_rounding(partial) else None)

    def instruction_format(self, ins: Instruction) -> Format | None:
        return self.partial_format if ins.partial else self.full_format

    @property
    def numerics_name(self) -> str:
        return getattr(self.numerics, "name", "ieee")

    def fail_target(self, message: str, span: Span | None = None) -> NoReturn:
        """A located ``glsl-target`` error: at ``span`` (a declaration's), else at the
        instruction being emitted."""
        raise ShaderError(Diagnostic(message, span or self._span, "glsl-target",
                                     filename=self.filename))

    def rounding(self, fmt: Format) -> str:
        if not self.target.bit_casts and fixed_point_of(fmt) is None:
            self.fail_target(f"target {self.target.name} cannot emulate {fmt.name} rounding "
                             "(it has no floatBitsToUint/uintBitsToFloat); use glsl330, "
                             "glsl450 or es300")
        name = rounding_function_name(fmt)
        if name not in self._helpers:
            self._helpers[name] = rounding_helper(fmt, self.target)
        return name

    def exact_steps_for(self, fmt: Format | None) -> bool:
        return fmt is not None and needs_exact_steps(fmt)

    def exact_steps(self, fmt: Format) -> str:
        """Request the exact-step helpers of ``fmt``; returns the name prefix ``d3d_``."""
        name = f"d3d_exact_{format_key(fmt)}"
        if name not in self._helpers:
            self.rounding(fmt)
            self._helpers[name] = exact_step_helpers(fmt, self.target)
        return "d3d_"

    def full_read(self, expr: str) -> str:
        """A constant as the interpreter loads it: rounded to the full format; in ps_1_x
        first clamped to the profile's constant range (``constant_clamp``)."""
        limit = getattr(self.numerics, "constant_clamp", None) if self.pixel_sm1 else None
        if limit is not None:
            c = float_literal(float(limit), self.target)
            expr = f"{self.helper_of('d3d_cclamp', sm1.constant_clamp_helper(c))}({expr})"
        if self.full_format is None:
            return expr
        return f"{self.rounding(self.full_format)}({expr})"

    def helper_of(self, name: str, source: str) -> str:
        """A helper whose source the caller writes (once per name)."""
        self._helpers.setdefault(name, source)
        return name

    def input_read(self, reg: Register) -> str:
        """An input as the interpreter loads it: ps colours quantised to 8-bit UNORM when
        the profile says so, then rounded to the register's format (partial for dcl_pp)."""
        expr = self.input_variable(reg)
        dcl = self.info.inputs.get(reg)
        colour = self.program.profile.major < 3 or (dcl is not None and dcl.usage is Usage.COLOR)
        if self.pixel_sm1 and reg.file is RegisterFile.INPUT:
            expr = f"{self.helper('d3d_sat')}({expr})"  # ps_1_x colours are in [0, 1]
        if not self.is_vertex and reg.file is RegisterFile.INPUT and colour and \
                getattr(self.numerics, "color_input_bits", None) == 8:
            expr = f"{self.helper('d3d_unorm8')}({self.helper('d3d_sat')}({expr}))"
        dcl = self.info.inputs.get(reg)
        fmt = self.partial_format if dcl is not None and dcl.partial else self.full_format
        return expr if fmt is None else f"{self.rounding(fmt)}({expr})"

    def write_rounding(self, ins: Instruction, value: str) -> str:
        fmt = self.instruction_format(ins)
        return value if fmt is None else f"{self.rounding(fmt)}({value})"

    # --- names ----------------------------------------------------------------------------
    def helper(self, name: str) -> str:
        if name not in self._helpers:
            self._helpers[name] = helper_source(name, self.target)
        return name

    def constant_array(self, file: str) -> str:
        return constant_array_name(self.program.profile, file)

    def baked_constant(self, reg: Register) -> tuple[float, ...] | None:
        d = self.definitions.get(reg)
        return None if d is None else d.values

    def baked_literal(self, reg: Register) -> str | None:
        """The vec4 literal of a def'd c# (spelt once per emit: read many times; kept by
        index, since hashing a Register costs more than the lookup)."""
        index = reg.index
        if index not in self._baked_literals:
            values = self.baked_constant(reg)
            self._baked_literals[index] = None if values is None else \
                vec4_literal(values, self.target)
        return self._baked_literals[index]

    def relative_fetch(self) -> str:
        return "d3d_c_rel"

    def input_declarations(self) -> dict[Register, Declaration]:
        return dict(self.info.inputs)

    def output_declarations(self) -> dict[Register, Declaration]:
        """vs_3_0's dcl'd o# (usage, index) by register."""
        return {d.register: d for d in self.program.declarations
                if d.register.file is RegisterFile.OUTPUT}

    def input_variable(self, reg: Register) -> str:
        dcl = self.info.inputs.get(reg)
        if dcl is None:
            return input_name(self.program.profile, reg)
        return input_name(self.program.profile, reg, dcl.usage, dcl.usage_index)

    def relative_input(self, index: str) -> str:
        """``v[aL + n]``: the declared input at that index, vec4(0) for any other index
        (an if-chain in the helper ``d3d_v_rel``: no target needs dynamic indexing)."""
        if "d3d_v_rel" not in self._helpers:
            rows = ["vec4 d3d_v_rel(int i) {"]
            for reg in sorted(self.info.inputs):
                if reg.file is RegisterFile.INPUT:
                    rows.append(f"    if (i == {reg.index}) return {self.input_read(reg)};")
                    self.res.inputs.setdefault(reg, set()).update(range(4))
            rows.append("    return vec4(0.0);")
            rows.append("}")
            self._helpers["d3d_v_rel"] = "\n".join(rows) + "\n"
        return f"d3d_v_rel({index})"

    def relative_outputs(self) -> list[Register]:
        regs = sorted(self.output_declarations())
        for reg in regs:
            self.res.outputs.setdefault(reg, set()).update(range(4))
        return regs

    def predicate_condition(self, src: Src) -> str:
        """``p0.c`` / ``!p0.c`` of an if, callnz or breakp operand."""
        text = f"p0.{COMPONENTS[src.swizzle.components[0]]}"
        return f"!{text}" if src.negate else text

    def register_variable(self, reg: Register) -> str:
        return register_variable(reg)

    def sampler(self, index: int) -> str:
        return sampler_name(index, self.is_vertex)

    def sampler_type(self, index: int) -> SamplerType:
        return self.sampler_types.get(index, SamplerType.TWO_D)

    def int_constant(self, index: int) -> str:
        d = self.definitions.get(Register(RegisterFile.CONST_INT, index))
        if d is not None:
            return "ivec4(" + ", ".join(str(int(v)) for v in d.values) + ")"
        return f"{self.constant_array('i')}[{index}]"

    def bool_constant(self, src: Src) -> str:
        if src.register.file is RegisterFile.PREDICATE:
            return self.predicate_condition(src)
        d = self.definitions.get(Register(RegisterFile.CONST_BOOL, src.register.index))
        text = ("true" if d.values[0] else "false") if d is not None else \
            f"{self.constant_array('b')}[{src.register.index}]"
        return f"!{text}" if src.negate else text

    # --- flow control ---------------------------------------------------------------------
    def flow_statement(self, ins: Instruction) -> list[str]:
        op = ins.opcode
        self._flow_counter += 1
        n = self._flow_counter
        if op is Opcode.IF:
            return [f"if ({self.bool_constant(ins.srcs[0])}) {{"]
        if op is Opcode.ELSE:
            return ["} else {"]
        if op is Opcode.ENDIF:
            return ["}"]
        if op is Opcode.ENDLOOP:
            i, saved = self._loop_stack.pop()
            tail = [f"    aL += {i}.z;", "}"]
            # the enclosing loop's aL is back after the inner loop (aL is the innermost's)
            return tail + ([f"aL = {saved};"] if saved else [])
        if op is Opcode.REP:
            count = f"{self.int_constant(ins.srcs[0].register.index)}.x"
            self._loop_stack.append(("", ""))
            return self._counted_loop(f"rep{n}", count)
        if op is Opcode.ENDREP:
            self._loop_stack.pop()
            return ["}"]
        if op is Opcode.LOOP:
            i = self.int_constant(ins.srcs[1].register.index)
            outer = any(k for k, _ in self._loop_stack)
            saved = f"aL_outer{n}" if outer else ""
            self._loop_stack.append((i, saved))
            head = [f"int {saved} = aL;"] if saved else []
            return head + [f"aL = {i}.y;"] + self._counted_loop(f"loop{n}", f"{i}.x")
        if op is Opcode.BREAK:
            return ["break;"]
        if op is Opcode.BREAKP:
            return [f"if ({self.predicate_condition(ins.srcs[0])}) break;"]
        return []  # label and ret shape the routines; call/callnz are inlined by _body

    def comparison(self, ins: Instruction, a: str, b: str) -> str:
        """``a <comp> b`` of if_comp / break_comp (scalars)."""
        assert ins.comparison is not None  # the validator gives every _comp one
        return f"{a} {_COMPARE[ins.comparison]} {b}"

    def _counted_loop(self, var: str, count: str) -> list[str]:
        if self.target.constant_loop_bounds:
            # ES 1.00 appendix A: a constant bound (rep/loop counts are 0..255) and a break
            return [f"for (int {var} = 0; {var} < 255; ++{var}) {{",
                    f"    if ({var} >= {count}) break;"]
        return [f"for (int {var} = 0; {var} < {count}; ++{var}) {{"]

    # --- the body -------------------------------------------------------------------------
    def _routines(self) -> tuple[list[tuple[int, Instruction]],
                                 list[tuple[int | None, list[tuple[int, Instruction]]]]]:
        """(main's (asm line, instruction) pairs, [(label, pairs)]): split at the top-level
        rets.  An instruction without a span (one a pass made) gets its line in the canonical
        printout, counted from its position: identical instructions have different lines."""
        routines: list[tuple[int | None, list[tuple[int, Instruction]]]] = [(None, [])]
        for position, ins in enumerate(self.program.statements):
            if not isinstance(ins, Instruction):
                continue
            line = ins.span.line if ins.span is not None else position + 2  # after the version
            if ins.opcode is Opcode.LABEL:
                routines.append((ins.srcs[0].register.index, []))
            elif ins.opcode is not Opcode.RET:
                routines[-1][1].append((line, ins))
        return routines[0][1], routines[1:]

    def _body(self, instructions, out: list) -> None:
        """Append (text, asm line, span) rows for a routine's (asm line, instruction) pairs."""
        snapshots = sm1.coissue_snapshots([ins for _, ins in instructions]) if self.sm1 else {}
        for position, (line, ins) in enumerate(instructions):
            op = ins.opcode
            self.read_aliases = {}
            if position + 1 in snapshots:  # the co-issued half after this one reads these
                for reg in snapshots[position + 1]:
                    name = f"pair{position}_{self.register_variable(reg)}"
                    comment = f"  // asm line {line}: before the co-issued pair"
                    out.append(("    " * self.indent + f"vec4 {name} = "
                                f"{self.register_variable(reg)};" + comment, line, ins.span))
            if position in snapshots:
                self.read_aliases = {reg: f"pair{position - 1}_{self.register_variable(reg)}"
                                     for reg in snapshots[position]}
            if op in _CALLS:
                self._inline_call(ins, line, out)
                continue
            if op in _BLOCK_CLOSERS:
                self.indent -= 1
            self._span = ins.span
            ctx = InstructionContext(self, ins)
            (SM1_FORMS.get(op, RULES[op]) if self.sm1 else RULES[op])(ctx)
            lines = ctx.lines
            block = ctx._locals > 0 and op not in RULES_WITHOUT_BLOCK
            if block:
                lines = ["{"] + ["    " + ln for ln in lines] + ["}"]
            comment = f"  // asm line {line}: {format_instruction(ins)}"
            for ln in lines:
                out.append(("    " * self.indent + ln + comment, line, ins.span))
            if op in _BLOCK_OPENERS:
                self.indent += 1

    def _inline_call(self, ins: Instruction, line: int, out: list) -> None:
        """A subroutine call, inlined: vs_2_0 has no nested calls, and GLSL functions that
        touch ``precise`` globals make glslang 12 emit invalid SPIR-V (spirv-val: "does not
        dominate its use")."""
        label = ins.srcs[0].register.index
        comment = f"  // asm line {line}: {format_instruction(ins)}"
        head = "{" if ins.opcode is Opcode.CALL else \
            f"if ({self.bool_constant(ins.srcs[1])}) {{"
        out.append(("    " * self.indent + head + f"  // l{label}" + comment,
                    line, ins.span))
        self.indent += 1
        self._body(self._subroutines[label], out)
        self.indent -= 1
        out.append(("    " * self.indent + "}" + comment, line, ins.span))

    def run(self) -> GlslModule:
        self._loop_stack: list[tuple[str, str]] = []  # (i# text, saved outer aL) per loop
        main, subs = self._routines()
        self._subroutines = dict(subs)
        main_rows: list = []
        self.indent = 1
        self._body(main, main_rows)
        if self.pixel_sm1:  # ps_1_x: r0 is the colour
            main_rows.append((f"    {self.register_variable(sm1.COLOR_OUTPUT)} = r0;  "
                              "// ps_1_x: r0 is the pixel colour", None, None))
        return declarations.assemble(self, main_rows)


# flow statements open or close GLSL blocks themselves: never wrap them in { }
RULES_WITHOUT_BLOCK = frozenset({Opcode.IF, Opcode.IFC, Opcode.ELSE, Opcode.ENDIF, Opcode.REP,
                                 Opcode.ENDREP, Opcode.LOOP, Opcode.ENDLOOP})
# the instruction words _body tests for every instruction (frozensets: no enum lookups)
_CALLS = frozenset({Opcode.CALL, Opcode.CALLNZ})
_BLOCK_CLOSERS = frozenset({Opcode.ELSE, Opcode.ENDIF, Opcode.ENDREP, Opcode.ENDLOOP})
_BLOCK_OPENERS = frozenset({Opcode.IF, Opcode.IFC, Opcode.ELSE, Opcode.REP, Opcode.LOOP})
_COMPARE = {Comparison.GT: ">", Comparison.EQ: "==", Comparison.GE: ">=", Comparison.LT: "<",
            Comparison.NE: "!=", Comparison.LE: "<="}

__all__ = ["EMULATIONS", "GlslModule", "emit"]
