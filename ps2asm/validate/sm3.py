"""The rules of vs_2_x, ps_2_x, vs_3_0 and ps_3_0 (the SM2 ones live in the sibling modules).

Facts come from the D3D9 assembly reference (learn.microsoft.com, windows/win32/direct3dhlsl):
"Registers - vs_2_x / vs_3_0 / ps_2_x / ps_3_0", "Instructions - ..." (availability and slots
are the instruction table's), "dcl_usage input register (sm3 - vs asm / ps asm)", "dcl
(Sampler) - vs / ps", "Flow Control Limitations", "Predicate register", "Relative
addressing" (vs_3_0: c#, v# and o# by a0 or aL; ps_3_0: c# and v# by aL only), and the 2_x
caps (D3DVSHADERCAPS2_0 / D3DPSHADERCAPS2_0, ``ir.profiles.Caps2x``).

Decisions where the docs are silent (docs/shader-models.md, "SM3 and 2_x front end"):
* vFace is read by any instruction: the reference limits it to setp_comp/if_comp/
  break_comp, but Wine's test_vface_register reads it with cmp and ran on real hardware;
* a 2_x program is checked against the caps named (``caps=``), else the widest caps
  (``ir.profiles.DEFAULT_CAPS``), as Wine's assembler takes every 2_x instruction;
* vs_3_0/ps_3_0 may hold up to 32768 slots (``profiles.SM3_MOST_SLOTS``): 512 is what every
  device gives, more is the device's choice, so only beyond 32768 is an error;
* uninitialized temps are found in program order (a component read before any instruction
  above it writes it), not along the flow graph: a write in one branch counts for the code
  after the if, a predicated write counts as a write; so it misses some faults, never
  refuses a program whose every path writes before it reads (subroutines excepted, which
  come after main and see main's writes);
* not checked yet: read ports, output completeness and the call-nesting depth.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from ..diagnostics import Span, UsageError, plural
from ..ir import (
    TEXTURE_LOOKUPS,
    Declaration,
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Kind,
    Opcode,
    Profile,
    Register,
    RegisterFile,
    RegisterFiles,
    Role,
    SourceModifier,
    Src,
    Statement,
)
from ..ir.profiles import (
    CAPS_PRESETS,
    DEFAULT_CAPS,
    SM3_MOST_SLOTS,
    Caps2x,
    ProfileLimits,
    caps_preset,
    profile_limits,
)
from ..ir.registers import register_count
from .operands import comps_text, op_span, operand_span, source_components
from .registers import PS_SWIZZLES
from .rules import Reporter
from .setup import check_order

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
P = Profile

# Files an instruction may write, per profile ("Registers - <profile>", output registers).
_DESTINATIONS = {
    P.VS_2_X: frozenset({R.TEMP, R.ADDR, R.PREDICATE, R.POSITION_OUT, R.COLOR_OUT,
                         R.TEXCOORD_OUT, R.FOG_OUT, R.POINT_SIZE_OUT}),
    P.VS_3_0: frozenset({R.TEMP, R.ADDR, R.PREDICATE, R.OUTPUT}),
    P.PS_2_X: frozenset({R.TEMP, R.PREDICATE, R.RENDER_TARGET, R.DEPTH_OUT}),
    P.PS_3_0: frozenset({R.TEMP, R.PREDICATE, R.RENDER_TARGET, R.DEPTH_OUT}),
}
# Files a float source (value, scalar, matrix) may read.
_VALUES = {
    P.VS_2_X: frozenset({R.TEMP, R.INPUT, R.CONST}),
    P.VS_3_0: frozenset({R.TEMP, R.INPUT, R.CONST}),
    P.PS_2_X: frozenset({R.TEMP, R.INPUT, R.TEXCOORD, R.CONST}),
    P.PS_3_0: frozenset({R.TEMP, R.INPUT, R.CONST, R.POSITION_IN, R.FACE_IN}),
}
# Texture coordinates and texkill operands: ps_2_x reads t#/r#, SM3 v#/r# (vs_3_0 texldl c# too).
_COORDS = {
    P.VS_3_0: frozenset({R.TEMP, R.INPUT, R.CONST}),
    P.PS_2_X: frozenset({R.TEMP, R.TEXCOORD}),
    P.PS_3_0: frozenset({R.TEMP, R.INPUT}),
}
_FIXED_ROLES = {Role.SAMPLER: frozenset({R.SAMPLER}), Role.SINCOS_CONST: frozenset({R.CONST}),
                Role.SCRATCH: frozenset({R.TEMP}), Role.INT: frozenset({R.CONST_INT}),
                Role.LABEL: frozenset({R.LABEL}), Role.LOOP: frozenset({R.LOOP}),
                Role.PREDICATE: frozenset({R.PREDICATE})}
# Which files may be relatively addressed, and by which address registers.
_RELATIVE = {
    P.VS_2_X: {R.CONST: frozenset({R.ADDR, R.LOOP})},
    # "Registers - vs_3_0": v# and c# RelAddr a0/aL; o# likewise ("Output registers")
    P.VS_3_0: {R.CONST: frozenset({R.ADDR, R.LOOP}), R.INPUT: frozenset({R.ADDR, R.LOOP}),
               R.OUTPUT: frozenset({R.ADDR, R.LOOP})},
    P.PS_2_X: {},
    P.PS_3_0: {R.CONST: frozenset({R.LOOP}), R.INPUT: frozenset({R.LOOP})},
}
# Registers read only after a dcl.
_DECLARED = {
    P.VS_2_X: frozenset({R.INPUT}),
    P.VS_3_0: frozenset({R.INPUT, R.SAMPLER, R.OUTPUT}),
    P.PS_2_X: frozenset({R.INPUT, R.TEXCOORD, R.SAMPLER}),
    P.PS_3_0: frozenset({R.INPUT, R.SAMPLER, R.POSITION_IN, R.FACE_IN}),
}
_NO_SWIZZLE = frozenset({Role.COORD, Role.SAMPLER, Role.MATRIX, Role.SINCOS_CONST,
                         Role.SCRATCH, Role.INT, Role.LABEL, Role.LOOP, Role.KILL})
# Instructions that need the dynamic flow-control caps in 2_x (DynamicFlowControlDepth > 0).
_DYNAMIC = frozenset({Opcode.IFC, Opcode.BREAK, Opcode.BREAKC, Opcode.BREAKP})
# ... and the static flow-control caps (StaticFlowControlDepth > 0): if b#, rep, loop, call
_STATIC = frozenset({Opcode.IF, Opcode.REP, Opcode.LOOP, Opcode.CALL, Opcode.CALLNZ})
_GRADIENTS = frozenset({Opcode.DSX, Opcode.DSY, Opcode.TEXLDD})
_LOOPS = frozenset({Opcode.REP, Opcode.LOOP})
_OPENERS = {Opcode.IF: Opcode.ENDIF, Opcode.IFC: Opcode.ENDIF, Opcode.REP: Opcode.ENDREP,
            Opcode.LOOP: Opcode.ENDLOOP}
_BREAKS = frozenset({Opcode.BREAK, Opcode.BREAKC, Opcode.BREAKP})
_VALUE_READS = frozenset({Role.VALUE, Role.SCALAR, Role.COORD, Role.MATRIX, Role.KILL})
_USAGE_INDEX_LIMIT = 16  # D3DDECLUSAGE index 0-15


def resolve_caps(profile: Profile, caps: str | Caps2x | None) -> Caps2x | None:
    """The caps a 2_x program is checked against (None for the other profiles): ``caps`` as
    given (a preset name or a Caps2x), else the widest caps of its stage."""
    if not profile.is_2_x:
        return None
    if caps is None:
        return CAPS_PRESETS[DEFAULT_CAPS[profile]]
    if isinstance(caps, str):
        try:
            caps = caps_preset(caps)
        except ValueError as exc:
            raise UsageError("caps", str(exc)) from None
    if not isinstance(caps, Caps2x):
        raise UsageError("caps", f"caps are a preset name or a Caps2x, not "
                         f"{type(caps).__name__}")
    if caps.stage != profile.value[:2]:
        raise UsageError("caps", f"caps '{caps.name}' are for {caps.stage}_2_x shaders, not "
                         f"{profile}")
    return caps


@dataclass
class Sm3Result:
    """What the SM3 checks hand back to ``validate`` for ProgramInfo."""

    steps: list[tuple[int, Instruction]] = field(default_factory=list)
    declared: dict[Register, Declaration] = field(default_factory=dict)
    definitions: dict[Register, Definition] = field(default_factory=dict)
    arithmetic: int = 0
    texture: int = 0
    slot_limit: int = 0


class _Checker:
    def __init__(self, profile: Profile, rep: Reporter, caps: Caps2x | None):
        self.profile, self.rep, self.caps = profile, rep, caps
        self.limits: ProfileLimits = profile_limits(profile, caps)
        self.result = Sm3Result()

    # -- helpers -------------------------------------------------------------------------
    def count(self, file: RegisterFile) -> int:
        if file is R.TEMP and self.caps is not None:
            return self.caps.temps
        return register_count(self.profile, file)

    def describe(self, file: RegisterFile) -> str:
        n = self.count(file)
        if n == 0:
            return f"{self.profile} has no {file.value}{'#' if file.numbered else ''} register"
        if not file.numbered:
            return file.value
        return f"{self.profile} has {file.value}0-{file.value}{n - 1}"

    def report(self, rule: str, message: str, span: Span | None, stmt: Statement,
               pos: int) -> None:
        self.rep.report(rule, message, span, stmt, pos)

    def in_range(self, reg: Register, span, stmt, pos: int, rows: int = 1) -> bool:
        n = self.count(reg.file)
        last = reg.index + rows - 1
        if n == 0:
            self.report("register-type", self.describe(reg.file), span, stmt, pos)
            return False
        if reg.index < 0 or last >= n:
            what = f"{reg}" if rows == 1 else f"{reg}..{reg.file.value}{last} ({rows} rows)"
            self.report("register-index", f"{what} is out of range: "
                        f"{self.describe(reg.file)}", span, stmt, pos)
            return False
        return True

    @property
    def predication(self) -> bool:
        return self.limits.predication

    # -- declarations ----------------------------------------------------------------------
    def declaration(self, dcl: Declaration, pos: int) -> None:
        reg, span, head = dcl.register, operand_span(dcl.dst, dcl), dcl.span
        profile = self.profile
        allowed = _DECLARED[profile]
        if reg.file not in allowed:
            names = ", ".join(f"{f.value}{'#' if f.numbered else ''}" for f in sorted(allowed))
            self.report("declaration", f"{profile} declares {names} only, not {reg}", span,
                        dcl, pos)
            return
        if not self.in_range(reg, span, dcl, pos):
            return
        usage_files = {R.INPUT, R.OUTPUT} if profile.major == 3 or profile.is_vertex \
            else set()
        if reg.file is R.SAMPLER:
            if dcl.sampler_type is None:
                self.report("sampler-dimension", f"{reg} needs a dimension: dcl_2d, dcl_cube "
                            "or dcl_volume", head, dcl, pos)
            if dcl.partial or dcl.centroid or not dcl.dst.mask.is_full:
                self.report("declaration", "a sampler declaration takes no modifier or mask",
                            head, dcl, pos)
        else:
            if dcl.sampler_type is not None:
                self.report("declaration", f"dcl_{dcl.sampler_type} declares samplers, not "
                            f"{reg}", head, dcl, pos)
            if reg.file in usage_files and dcl.usage is None:
                self.report("declaration", f"{reg} needs a usage: dcl_texcoord0, dcl_color, "
                            "...", head, dcl, pos)
            elif reg.file not in usage_files and dcl.usage is not None:
                self.report("declaration", f"{reg} is declared without a usage (plain dcl) "
                            f"in {profile}", head, dcl, pos)
            elif dcl.usage is not None and not 0 <= dcl.usage_index < _USAGE_INDEX_LIMIT:
                self.report("declaration", f"usage index {dcl.usage_index} is out of range "
                            "(0-15)", head, dcl, pos)
            if profile.is_vertex and (dcl.partial or dcl.centroid):
                self.report("declaration", f"a {profile} declaration takes no _pp or "
                            "_centroid", head, dcl, pos)
            elif dcl.centroid and reg.file not in (R.INPUT, R.TEXCOORD):
                self.report("centroid", "_centroid applies to v# and t# declarations only",
                            head, dcl, pos)
            if dcl.dst.mask.bits == 0:
                self.report("write-mask", "the declaration mask must name a component", span,
                            dcl, pos)
            elif reg.file is R.POSITION_IN and dcl.dst.mask.text() not in ("x", "y", "xy"):
                # "Registers - ps_3_0", position register: one of .x, .y, .xy
                self.report("declaration", "vPos is declared with the mask .x, .y or .xy",
                            span, dcl, pos)
        if reg in self.result.declared:
            self.report("duplicate-declaration", f"{reg} is already declared", head or span,
                        dcl, pos)
            return
        self.result.declared[reg] = dcl

    # -- definitions -----------------------------------------------------------------------
    def definition(self, d: Definition, pos: int) -> None:
        want = {DefinitionKind.FLOAT: R.CONST, DefinitionKind.INT: R.CONST_INT,
                DefinitionKind.BOOL: R.CONST_BOOL}[d.kind]
        if d.register.file is not want:
            self.report("definition-register", f"{d.kind.value} defines {want.value}# "
                        f"registers, not {d.register}", d.span, d, pos)
            return
        if not self.in_range(d.register, d.span, d, pos):
            return
        expected = 1 if d.kind is DefinitionKind.BOOL else 4
        if len(d.values) != expected:
            self.report("definition-values", f"{d.kind.value} takes "
                        f"{plural(expected, 'value')}", d.span, d, pos)
            return
        if d.kind is DefinitionKind.INT:
            # loop/rep ranges ("loop - vs", "rep - ps"): count 0-255, start 0-255, step -128-127
            for value, (name, low, high) in zip(d.values, (("count (x)", 0, 255),
                                                           ("start (y)", 0, 255),
                                                           ("step (z)", -128, 127))):
                if not low <= value <= high:
                    self.report("definition-range", f"the {name} of defi {d.register} must "
                                f"be {low}..{high}, got {value}", d.span, d, pos)
                    return
        self.result.definitions[d.register] = d

    # -- instructions ----------------------------------------------------------------------
    def instruction(self, ins: Instruction, pos: int) -> bool:
        profile, info = self.profile, ins.info
        span = op_span(ins)
        if not info.available(profile):
            self.report("instruction-profile", f"'{info.mnemonic}' is not a {profile} "
                        "instruction", span, ins, pos)
            return False
        caps = self.caps
        if caps is not None:
            if ins.opcode in _GRADIENTS and profile.is_pixel and not caps.gradient_instructions:
                self.report("caps", f"'{ins.opcode}' needs the gradient-instruction caps "
                            f"(D3DPS20CAPS_GRADIENTINSTRUCTIONS), which '{caps.name}' lacks",
                            span, ins, pos)
            static = ins.opcode in _STATIC and not _is_dynamic(ins)
            if static and caps.static_flow_depth == 0:
                self.report("caps", f"'{info.mnemonic}' needs static flow control "
                            f"(StaticFlowControlDepth > 0), which '{caps.name}' lacks",
                            span, ins, pos)
            if ins.opcode in _DYNAMIC and caps.dynamic_flow_depth == 0:
                self.report("caps", f"'{info.mnemonic}' needs dynamic flow control "
                            f"(DynamicFlowControlDepth > 0), which '{caps.name}' lacks",
                            span, ins, pos)
        roles = info.roles_in(profile)
        if (ins.dst is not None) != info.has_dst or len(ins.srcs) != len(roles):
            want = len(roles) + info.has_dst
            self.report("operand-count", f"'{info.mnemonic}' takes {plural(want, 'operand')} "
                        f"in {profile}, not {len(ins.srcs) + (ins.dst is not None)}", span,
                        ins, pos)
            return False
        if info.compares != (ins.comparison is not None):
            self.report("operand-count", f"'{ins.opcode}' needs a comparison", span, ins, pos)
        self._modifiers(ins, pos)
        if ins.predicate is not None:
            self._predicate(ins, pos)
        if ins.dst is not None:
            self._destination(ins, ins.dst, pos)
        for index, role in enumerate(roles):
            self._source(ins, index, role, pos)
        return True

    def _modifiers(self, ins: Instruction, pos: int) -> None:
        span, profile, info = op_span(ins), self.profile, ins.info
        if ins.partial and profile.is_vertex:
            self.report("partial-precision", f"_pp is a pixel-shader modifier, not allowed in "
                        f"{profile}", span, ins, pos)
        if ins.centroid and (profile.is_vertex or ins.opcode not in TEXTURE_LOOKUPS):
            self.report("centroid", f"_centroid is allowed only on dcl and texture lookups, "
                        f"not on '{ins.opcode}'", span, ins, pos)
        if ins.saturate:
            if not info.saturate_ok or ins.dst is None:
                self.report("saturate", f"'{info.mnemonic}' does not take _sat", span, ins, pos)
            elif profile is P.VS_2_X:
                self.report("vs-saturate", "_sat is not a vs_2_x modifier (vs_3_0 and later)",
                            span, ins, pos)
            elif ins.dst.register.file is R.PREDICATE:
                self.report("saturate", "_sat does not apply to p0", span, ins, pos)

    def _predicate(self, ins: Instruction, pos: int) -> None:
        pred = ins.predicate
        assert pred is not None
        span = pred.span or ins.span
        if not self.predication:
            self.report("caps" if self.caps is not None else "predication",
                        f"predication needs the predication caps, which "
                        f"'{self.caps.name if self.caps else self.profile}' lacks", span, ins,
                        pos)
        elif ins.info.kind is Kind.FLOW:
            self.report("predication", f"'{ins.info.mnemonic}' cannot be predicated", span,
                        ins, pos)

    def _destination(self, ins: Instruction, dst: Dst, pos: int) -> None:
        info, profile = ins.info, self.profile
        reg, span = dst.register, operand_span(dst, ins)
        if reg.file not in _DESTINATIONS[profile]:
            self.report("register-type", f"{reg} cannot be written in {profile}", span, ins, pos)
            return
        if dst.relative is not None:
            self._relative(ins, reg, dst.relative, span, pos)
        elif not self.in_range(reg, span, ins, pos):
            return
        elif reg.file is R.OUTPUT and reg not in self.result.declared:
            # vs_3_0 outputs carry their usage in a dcl ("dcl_usage output register")
            self.report("undeclared-register", f"{reg} is written without a dcl (dcl_position "
                        f"{reg}, dcl_texcoord0 {reg}, ...)", span, ins, pos)
        # vs_3_0 texldl may write an output: Wine's test_vertex_texture does (texldl o1, ...)
        # and the runtime's validator took it on real hardware
        vs_fetch = profile is P.VS_3_0 and ins.opcode is Opcode.TEXLDL and reg.file is R.OUTPUT
        if info.dst_temp_only and reg.file is not R.TEMP and not vs_fetch:
            self.report("destination-temp", f"'{info.mnemonic}' writes an r# register, not "
                        f"{reg}", span, ins, pos)
        if (reg.file is R.PREDICATE) != (ins.opcode is Opcode.SETP):
            what = "setp writes p0 only" if ins.opcode is Opcode.SETP else \
                "p0 is written by setp only"
            self.report("register-type", what, span, ins, pos)
        if reg.file is R.ADDR and ins.opcode is not Opcode.MOVA:
            self.report("address-write", "a0 is written by mova only", span, ins, pos)
        if dst.mask.bits == 0:
            self.report("write-mask", "the write mask names no component", span, ins, pos)
        elif info.dst_masks is not None and dst.mask.text() not in \
                [m if m != "xyzw" else "" for m in info.dst_masks]:
            allowed = ", ".join("." + m for m in info.dst_masks)
            self.report("write-mask", f"'{info.mnemonic}' takes the write mask {allowed}",
                        span, ins, pos)

    def _relative(self, ins: Instruction, reg: Register, relative, span, pos: int) -> None:
        allowed = _RELATIVE[self.profile].get(reg.file)
        by = relative.register.file
        if allowed is None:
            self.report("relative-addressing", f"{reg.file.value}# cannot be relatively "
                        f"addressed in {self.profile}", span, ins, pos)
            return
        if by not in allowed or self.count(by) == 0:
            names = " or ".join(sorted("aL" if f is R.LOOP else "a0" for f in allowed))
            self.report("relative-addressing", f"{reg.file.value}# is indexed by {names} in "
                        f"{self.profile}, not {relative.register}", span, ins, pos)
            return
        if by is R.ADDR and not relative.swizzle.is_replicate:
            self.report("address-swizzle", "the a0 index carries one component (c0[a0.x])",
                        span, ins, pos)
        if by is R.LOOP and not self._in_loop:
            self.report("loop-counter-scope", "aL is used only inside loop...endloop", span,
                        ins, pos)

    def _source(self, ins: Instruction, index: int, role: Role, pos: int) -> None:
        src: Src = ins.srcs[index]
        profile, info = self.profile, ins.info
        reg, span = src.register, operand_span(src, ins)
        files = self._files(role)
        if reg.file not in files:
            self.report("register-type", f"{reg} cannot be operand {index + 1 + info.has_dst} "
                        f"of '{info.mnemonic}' in {profile}", span, ins, pos)
            return
        rows = info.matrix_rows if role is Role.MATRIX else 1
        if src.relative is not None:
            self._relative(ins, reg, src.relative, span, pos)
        elif reg.file is R.LABEL:
            if not 0 <= reg.index < self.count(R.LABEL) and not (
                    0 <= reg.index < 2048 and profile.is_2_x):
                self.report("register-index", f"{reg} is out of range (l0-l2047)", span,
                            ins, pos)
        elif not self.in_range(reg, span, ins, pos, rows):
            return
        if reg.file in _DECLARED[profile] and reg not in self.result.declared and \
                src.relative is None:
            self.report("undeclared-register", f"{reg} is read without a dcl", span, ins, pos)
        if reg.file is R.LOOP and role is not Role.LOOP and not self._in_loop:
            self.report("loop-counter-scope", "aL is used only inside loop...endloop", span,
                        ins, pos)
        # modifiers
        if src.modifier is not SourceModifier.NONE and (
                src.modifier not in self.limits.source_modifiers or
                role not in (Role.VALUE, Role.SCALAR, Role.COORD)):
            self.report("source-modifier", f"the source modifier '_{src.modifier.value}' is "
                        f"not allowed here in {profile}", span, ins, pos)
        boolean = role in (Role.BOOL, Role.PREDICATE)
        if src.negate and not boolean and role not in (Role.VALUE, Role.SCALAR):
            self.report("source-modifier", f"operand {index + 1 + info.has_dst} of "
                        f"'{info.mnemonic}' cannot be negated", span, ins, pos)
        # swizzles
        if role in _NO_SWIZZLE or reg.file is R.CONST_BOOL:
            if not src.swizzle.is_identity and not (role is Role.COORD and profile.major == 3):
                self.report("no-swizzle", f"{reg} takes no swizzle here", span, ins, pos)
        elif reg.file is R.PREDICATE or role is Role.SCALAR:
            if not src.swizzle.is_replicate:
                self.report("replicate-swizzle", f"{reg} needs a one-component swizzle "
                            "(.x, .y, .z or .w)", span, ins, pos)
        elif profile is P.PS_2_X and self.caps is not None and \
                not self.caps.arbitrary_swizzle and src.swizzle.components not in PS_SWIZZLES:
            self.report("ps-swizzle", f"'{src.swizzle.text()}' needs the arbitrary-swizzle "
                        f"caps, which '{self.caps.name}' lacks", span, ins, pos)

    def _files(self, role: Role) -> frozenset[RegisterFile]:
        profile = self.profile
        if role in (Role.VALUE, Role.SCALAR, Role.MATRIX):
            return _VALUES[profile]
        if role in (Role.COORD, Role.KILL):
            return _COORDS.get(profile, frozenset())
        if role is Role.BOOL:
            return frozenset({R.CONST_BOOL, R.PREDICATE}) if self.predication \
                else frozenset({R.CONST_BOOL})
        return _FIXED_ROLES[role]

    # -- data flow -------------------------------------------------------------------------
    def _coords(self, ins: Instruction) -> int:
        """Coordinates a lookup's sampler takes (2 when it is not declared)."""
        if ins.opcode in TEXTURE_LOOKUPS and len(ins.srcs) > 1:
            dcl = self.result.declared.get(ins.srcs[1].register)
            if dcl is not None and dcl.sampler_type is not None:
                return dcl.sampler_type.coordinate_count
        return 2

    def data_flow(self, ins: Instruction, pos: int, written: dict[int, set[int]]) -> None:
        """Report temp components read before any earlier instruction wrote them, then
        record what ``ins`` writes."""
        info = ins.info
        for index, role in enumerate(info.roles_in(self.profile)):
            src = ins.srcs[index]
            if src.register.file is not R.TEMP or role not in _VALUE_READS:
                continue
            rows = info.matrix_rows if role is Role.MATRIX else 1
            for row in range(rows):
                have = written.get(src.register.index + row, set())
                missing = [c for c in source_components(ins, index, self._coords(ins))
                           if c not in have]
                if missing:
                    reg = f"r{src.register.index + row}"
                    self.report("uninitialized-temp", f"{reg}.{comps_text(missing)} is read "
                                "before it is written", operand_span(src, ins), ins, pos)
                    break
        dst = ins.dst
        if dst is not None and dst.register.file is R.TEMP:
            written.setdefault(dst.register.index, set()).update(dst.mask.components)

    # -- flow control ----------------------------------------------------------------------
    _in_loop = False
    _previous: Opcode | None = None  # the instruction before this one

    def flow(self, ins: Instruction, pos: int, stack: list[tuple[Instruction, int]],
             labels: dict[int, int], calls: list[tuple[Instruction, int]]) -> None:
        op, span = ins.opcode, op_span(ins)
        if op in _OPENERS:
            stack.append((ins, pos))
            self._depths(ins, pos, stack)
        elif op is Opcode.ELSE:
            if not stack or stack[-1][0].opcode not in (Opcode.IF, Opcode.IFC):
                self.report("flow-balance", "else without an open if", span, ins, pos)
        elif op in (Opcode.ENDIF, Opcode.ENDREP, Opcode.ENDLOOP):
            if not stack or _OPENERS[stack[-1][0].opcode] is not op:
                what = "an open if" if op is Opcode.ENDIF else \
                    f"an open {'rep' if op is Opcode.ENDREP else 'loop'}"
                self.report("flow-balance", f"{op} without {what}", span, ins, pos)
            else:
                stack.pop()
        elif op in _BREAKS:
            if not any(o.opcode in _LOOPS for o, _ in stack):
                self.report("flow-balance", f"'{ins.info.mnemonic}' outside rep/loop", span,
                            ins, pos)
        if op is Opcode.LABEL and self._previous is not Opcode.RET:
            self.report("label-placement", "a label directly follows a ret", span, ins, pos)
        if op is Opcode.RET or op is Opcode.LABEL:
            for opened, at in stack:
                self.report("flow-balance", f"'{opened.info.mnemonic}' is not closed before "
                            f"'{op}'", op_span(opened), opened, at)
            stack.clear()
            if op is Opcode.LABEL and ins.srcs:
                number = ins.srcs[0].register.index
                if number in labels:
                    self.report("label-duplicate", f"l{number} is defined twice", span, ins,
                                pos)
                labels.setdefault(number, pos)
        if op in (Opcode.CALL, Opcode.CALLNZ):
            calls.append((ins, pos))
        self._previous = op
        # a subroutine may be called from inside a loop: aL is not checked there
        self._in_loop = bool(labels) or any(o.opcode is Opcode.LOOP for o, _ in stack)

    def _depths(self, ins: Instruction, pos: int, stack: list[tuple[Instruction, int]]) -> None:
        limits, span = self.limits, op_span(ins)
        loops = sum(o.opcode in _LOOPS for o, _ in stack)
        dynamic = sum(_is_dynamic(o) for o, _ in stack)
        static = sum(o.opcode is Opcode.IF and not _is_dynamic(o) for o, _ in stack)
        # 2_x: the caps' static depth (0 is refused as 'caps'); 3_0: the profile's 4
        loop_limit = max(limits.loop_depth, 1)
        if ins.opcode in _LOOPS and loops > loop_limit:
            self.report("loop-nesting", f"rep/loop nest {loops} deep; {self.profile} allows "
                        f"{loop_limit}", span, ins, pos)
        elif _is_dynamic(ins) and dynamic > limits.dynamic_depth:
            self.report("flow-depth", f"dynamic flow control nests {dynamic} deep; "
                        f"{self.profile} allows {limits.dynamic_depth}", span, ins, pos)
        elif ins.opcode is Opcode.IF and not _is_dynamic(ins) and static > limits.if_depth:
            self.report("flow-depth", f"if blocks nest {static} deep; {self.profile} allows "
                        f"{limits.if_depth}", span, ins, pos)


def _is_dynamic(ins: Instruction) -> bool:
    """if_comp and if on p0 branch per pixel/vertex (dynamic); if b# is static."""
    return ins.opcode is Opcode.IFC or (ins.opcode is Opcode.IF and bool(ins.srcs) and
                                        ins.srcs[0].register.file is R.PREDICATE)


def check_sm3(statements: Sequence[Statement], profile: Profile, rep: Reporter,
              caps: Caps2x | None) -> Sm3Result:
    """Report every violation of the vs_2_x/ps_2_x/vs_3_0/ps_3_0 rules in ``statements``."""
    checker = _Checker(profile, rep, caps)
    result = checker.result
    check_order(statements, rep)
    stack: list[tuple[Instruction, int]] = []
    labels: dict[int, int] = {}
    calls: list[tuple[Instruction, int]] = []
    written: dict[int, set[int]] = {}  # temp index -> components written so far
    for pos, stmt in enumerate(statements):
        if isinstance(stmt, Declaration):
            checker.declaration(stmt, pos)
        elif isinstance(stmt, Definition):
            checker.definition(stmt, pos)
        elif isinstance(stmt, Instruction):
            if checker.instruction(stmt, pos):
                result.steps.append((pos, stmt))
                checker.flow(stmt, pos, stack, labels, calls)
                checker.data_flow(stmt, pos, written)
        else:
            raise UsageError("program", f"statement {pos} is not a Declaration, Definition or "
                             f"Instruction: {type(stmt).__name__}")
    for opened, at in stack:
        checker.report("flow-balance", f"'{opened.info.mnemonic}' is never closed",
                       op_span(opened), opened, at)
    for ins, pos in calls:
        number = ins.srcs[0].register.index
        if number not in labels:
            checker.report("label-undefined", f"l{number} is called but never defined",
                           operand_span(ins.srcs[0], ins), ins, pos)
    _count_slots(checker)
    return result


def _count_slots(checker: _Checker) -> None:
    """Slots: 2_x has one pool of the caps' size; 3_0 guarantees 512 and allows up to
    SM3_MOST_SLOTS (the device's MaxVertexShader30InstructionSlots/MaxPixel...)."""
    result, profile = checker.result, checker.profile
    limit = SM3_MOST_SLOTS if profile.major == 3 else checker.limits.slots
    result.slot_limit = limit
    total = 0
    for pos, ins in result.steps:
        cost = ins.info.slots(profile) or 0
        if profile.is_pixel and ins.info.kind is Kind.TEXTURE:
            result.texture += cost
        else:
            result.arithmetic += cost
        before, total = total, total + cost
        if before <= limit < total:
            checker.report("slot-limit", f"more than {limit} instruction slots in {profile}",
                           op_span(ins), ins, pos)
