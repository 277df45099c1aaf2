"""The shader model 1 validator: vs_1_1 and ps_1_1 ... ps_1_4.

``validate_sm1(program, lenient)`` checks what the D3D9 assembly reference says about these
profiles (learn.microsoft.com, windows/win32/direct3dhlsl): "ps_1_1__ps_1_2__ps_1_3__ps_1_4
Registers", "Registers - vs_1_1", "Source Register Modifiers / Selectors (ps_1_x)",
"Instruction Modifiers (ps_1_x)", "Destination Register Write Mask (ps_1_x)", "ps_1_x"
(co-issue: a colour (rgb) and an alpha instruction share one slot), the pages of tex, texld -
ps_1_4, texcrd, cnd - ps, cmp - ps, dp4 - ps, phase - ps and texreg2ar - ps.  Register counts,
slot costs and the per-profile budgets come from ``ir.registers``, ``ir.opcodes`` and
``ir.profiles`` (the table's columns), never from here.

Decisions where the reference is silent (also in docs/shader-models.md, "SM1 validator"):
* a co-issued pair costs one arithmetic slot (the pair "in a single slot"); texture
  instructions cannot be co-issued;
* ps_1_1-1_3: t# is written by texture instructions only, once each, and an instruction
  that reads t(n) to sample stage m needs n < m and t(n) written before (texreg2ar's
  "t(m), t(n) where m > n");
* ps_1_4 without ``phase`` runs as phase 2 ("phase - ps"); an r# coordinate of texld must
  come from the previous phase ("texld - ps_1_4"), so without ``phase`` it is an error;
* ``_x8``, ``_d4``, ``_d8`` are ps_1_4 shifts ("Instruction Modifiers (ps_1_x)"); Wine's
  assembler takes them in ps_1_1-1_3, so the rule ``result-shift`` is lenient.
"""
from __future__ import annotations

from ..diagnostics import ShaderError
from ..ir import (
    Declaration,
    Definition,
    DefinitionKind,
    Instruction,
    Kind,
    Opcode,
    Profile,
    Program,
    Register,
    RegisterFiles,
    Role,
    Src,
)
from ..ir.nodes import SHIFT_SUFFIXES, SourceModifier
from ..ir.profiles import profile_limits
from ..ir.registers import register_count
from .info import ProgramInfo
from .operands import op_span, operand_span
from .outputs import collect_outputs
from .rules import Reporter
from .setup import check_order

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
P = Profile
M = SourceModifier

SM1_PROFILES = frozenset({P.VS_1_1, P.PS_1_1, P.PS_1_2, P.PS_1_3, P.PS_1_4})
_PS_1_3 = frozenset({P.PS_1_1, P.PS_1_2, P.PS_1_3})

# Register files a destination may name ("Registers - vs_1_1"; ps_1_x Registers: t# is
# written by texture instructions in 1_1-1_3; ps_1_4 writes r# only).
_DESTINATIONS = {
    P.VS_1_1: frozenset({R.TEMP, R.ADDR, R.POSITION_OUT, R.COLOR_OUT, R.TEXCOORD_OUT,
                         R.FOG_OUT, R.POINT_SIZE_OUT}),
    P.PS_1_4: frozenset({R.TEMP}),
    **{p: frozenset({R.TEMP, R.TEXCOORD}) for p in _PS_1_3},
}
_VS_VALUES = frozenset({R.TEMP, R.INPUT, R.CONST})
_PS_VALUES = frozenset({R.TEMP, R.INPUT, R.CONST, R.TEXCOORD})
_ROLE_FILES = {
    Role.TEXTURE: frozenset({R.TEXCOORD}),
    Role.COORD: frozenset({R.TEMP, R.TEXCOORD}),  # ps_1_4 texld/texcrd (c# fails at run time)
    Role.KILL: frozenset({R.TEMP, R.TEXCOORD}),
}
# ps_1_1-1_3 result shifts; ps_1_4 adds _x8, _d4, _d8
_SHIFTS_1_3 = frozenset({1, 2, -1})
# ps_1_1-1_3 arithmetic masks: colour, alpha, or both ("Destination Register Write Mask")
_PS_1_3_MASKS = frozenset({0b0111, 0b1000, 0b1111})
_RGB, _ALPHA = 0b0111, 0b1000
_DIVIDES = frozenset({M.DZ, M.DW})
_ALPHA_REPLICATE, _BLUE_REPLICATE = (3, 3, 3, 3), (2, 2, 2, 2)
_XYZ, _XYW = (0, 1, 2, 2), (0, 1, 3, 3)  # ps_1_4 texld/texcrd t# selectors


def validate_sm1(program: Program, lenient: bool) -> ProgramInfo:
    return _Checker(program, Reporter(lenient)).run()


class _Checker:
    def __init__(self, program: Program, rep: Reporter):
        self.program, self.rep = program, rep
        self.profile = program.profile
        self.limits = profile_limits(self.profile)
        self.declared: dict[Register, Declaration] = {}
        self.definitions: dict[Register, Definition] = {}
        self.textures_written: set[int] = set()  # ps_1_1-1_3 t# written by texture ops
        # ps_1_4: "if no phase instruction is present, the entire shader runs as if it is a
        # phase 2 shader" (phase - ps)
        self.has_phase = any(i.opcode is Opcode.PHASE for i in program.instructions)
        self.phase = 1 if self.has_phase else 2
        self.arithmetic_seen = False  # in this phase
        self.slots = [[0, 0], [0, 0]]  # per phase: arithmetic, texture
        self.previous: Instruction | None = None

    def report(self, rule: str, message: str, span, stmt, pos: int) -> None:
        self.rep.report(rule, message, span, stmt, pos)

    def run(self) -> ProgramInfo:
        check_order(self.program.statements, self.rep)
        instructions = 0
        for pos, stmt in enumerate(self.program.statements):
            if isinstance(stmt, Declaration):
                self._declaration(stmt, pos)
            elif isinstance(stmt, Definition):
                self._definition(stmt, pos)
            elif isinstance(stmt, Instruction):
                instructions += 1
                self._instruction(stmt, pos)
                self.previous = stmt
        if self.rep.errors:
            raise ShaderError(self.rep.errors)
        arithmetic = sum(a for a, _ in self.slots)
        texture = sum(t for _, t in self.slots)
        return ProgramInfo(
            profile=self.profile, arithmetic_slots=arithmetic, texture_slots=texture,
            instruction_count=instructions, temps=frozenset(
                ins.dst.register.index for ins in self.program.instructions
                if ins.dst is not None and ins.dst.register.file is R.TEMP),
            inputs=dict(self.declared), samplers={}, constants_read=frozenset(
                s.register.index for ins in self.program.instructions for s in ins.srcs
                if s.register.file is R.CONST and s.relative is None),
            relative_constants=any(s.relative is not None for ins in self.program.instructions
                                   for s in ins.srcs),
            int_constants_read=frozenset(), bool_constants_read=frozenset(),
            # vs_1_1's oPos/oD#/oT#/oFog/oPts (ps_1_x has none: its colour is r0)
            outputs_written=collect_outputs(enumerate(self.program.instructions))[0],
            definitions=dict(self.definitions),
            dependent_read_depth=0, warnings=tuple(self.rep.warnings), lenient=self.rep.lenient)

    # -- setup statements ----------------------------------------------------------------
    def _declaration(self, dcl: Declaration, pos: int) -> None:
        reg, span = dcl.register, operand_span(dcl.dst, dcl)
        if self.profile.is_pixel:
            self.report("declaration", f"{self.profile} has no dcl statements (t# and v# need "
                        "no declaration)", dcl.span, dcl, pos)
            return
        if reg.file is not R.INPUT or dcl.usage is None or dcl.sampler_type is not None \
                or dcl.partial or dcl.centroid:
            self.report("declaration", "vs_1_1 declares input registers only, with a usage "
                        "(dcl_position v0)", dcl.span, dcl, pos)
            return
        if not self._in_range(reg, span, dcl, pos):
            return
        if reg in self.declared:
            self.report("duplicate-declaration", f"{reg} is already declared", dcl.span, dcl,
                        pos)
            return
        self.declared[reg] = dcl

    def _definition(self, d: Definition, pos: int) -> None:
        if d.kind is not DefinitionKind.FLOAT:
            self.report("definition-profile", f"{d.kind.value} is a shader model 2 statement; "
                        f"{self.profile} has def only", d.span, d, pos)
            return
        if d.register.file is not R.CONST:
            self.report("definition-register", f"def defines c# registers, not {d.register}",
                        d.span, d, pos)
            return
        if not self._in_range(d.register, d.span, d, pos):
            return
        bounds = self.limits.constant_range
        if bounds is not None:
            low, high = bounds
            for value in d.values:
                if not low <= value <= high:  # NaN fails too
                    self.report("constant-range", f"{self.profile} constants lie in "
                                f"[{low:g}, {high:g}]; {value!r} does not", d.span, d, pos)
                    break
        self.definitions[d.register] = d

    # -- instructions --------------------------------------------------------------------
    def _instruction(self, ins: Instruction, pos: int) -> None:
        info, profile = ins.info, self.profile
        if not info.available(profile):
            self.report("instruction-profile", f"'{info.mnemonic}' is not an instruction of "
                        f"{profile}", op_span(ins), ins, pos)
            return
        roles = info.roles_in(profile)
        if len(ins.srcs) != len(roles) or (ins.dst is None) == info.has_dst:
            self.report("operand-count", f"'{info.mnemonic}' takes "
                        f"{int(info.has_dst) + len(roles)} operands", ins.span, ins, pos)
            return
        self._modifiers(ins, pos)
        if ins.dst is not None:
            self._destination(ins, pos)
        for index, (src, role) in enumerate(zip(ins.srcs, roles)):
            self._source(ins, index, src, role, pos)
        if profile.is_pixel:
            self._pixel_order(ins, pos)
            if profile in _PS_1_3:
                self._texture_registers(ins, pos)
            elif info.kind is Kind.TEXTURE and ins.srcs:
                self._ps_1_4_coordinate(ins, pos)
            if ins.opcode is Opcode.CND and profile in _PS_1_3:
                cond = ins.srcs[0]
                if cond.register != Register(R.TEMP, 0) or \
                        cond.swizzle.components != _ALPHA_REPLICATE:
                    self.report("cnd-condition", f"cnd's condition is r0.a in {profile}",
                                operand_span(cond, ins), ins, pos)
        self._count(ins, pos)

    def _modifiers(self, ins: Instruction, pos: int) -> None:
        profile, span = self.profile, op_span(ins)
        if ins.saturate and (not ins.info.saturate_ok and ins.info.kind is not Kind.TEXTURE
                             or profile.is_vertex):
            where = "vs_1_1" if profile.is_vertex else f"'{ins.info.mnemonic}'"
            self.report("saturate", f"_sat is not allowed on {where}", span, ins, pos)
        if ins.partial:
            self.report("partial-precision", f"_pp is a shader model 2 modifier, not one of "
                        f"{profile}", span, ins, pos)
        if ins.centroid:
            self.report("centroid", f"_centroid is not a modifier of {profile}", span, ins, pos)
        if ins.shift and (profile.is_vertex or not self.limits.shifts):
            self.report("result-shift", f"{profile} has no result shifts", span, ins, pos)
        elif ins.shift and profile in _PS_1_3 and ins.shift not in _SHIFTS_1_3:
            self.report("result-shift", f"_{SHIFT_SUFFIXES.get(ins.shift, ins.shift)} is a "
                        "ps_1_4 shift; ps_1_1-1_3 have _x2, _x4 and _d2", span, ins, pos)
        if ins.coissue:
            self._coissue(ins, pos)

    def _coissue(self, ins: Instruction, pos: int) -> None:
        span, prev = op_span(ins), self.previous
        if not self.limits.coissue:
            self.report("coissue", f"co-issue ('+') exists only in ps_1_x, not in "
                        f"{self.profile}", span, ins, pos)
            return
        if prev is None or prev.coissue:
            self.report("coissue", "'+' pairs an instruction with the one before it, which "
                        "must not be co-issued itself", span, ins, pos)
            return
        for one in (prev, ins):
            if one.info.kind is not Kind.ARITHMETIC or one.opcode is Opcode.DP4 or \
                    one.dst is None:
                self.report("coissue", f"'{one.info.mnemonic}' cannot be co-issued (only "
                            "arithmetic instructions other than dp4 pair up)", span, ins, pos)
                return
        masks = {prev.dst.mask.bits, ins.dst.mask.bits} if prev.dst and ins.dst else set()
        if masks != {_RGB, _ALPHA}:
            self.report("coissue", "a co-issued pair writes .rgb in one instruction and .a in "
                        "the other", span, ins, pos)

    def _destination(self, ins: Instruction, pos: int) -> None:
        dst, profile, info = ins.dst, self.profile, ins.info
        assert dst is not None
        reg, span = dst.register, operand_span(dst, ins)
        if reg.file not in _DESTINATIONS[profile]:
            self.report("register-type", f"{profile} cannot write {reg}", span, ins, pos)
            return
        if not self._in_range(reg, span, ins, pos):
            return
        if info.dst_temp_only and reg.file is not R.TEMP:
            self.report("destination-temp", f"'{info.mnemonic}' writes an r# register", span,
                        ins, pos)
        if reg.file is R.ADDR and (ins.opcode is not Opcode.MOV or dst.mask.bits != 0b0001):
            self.report("address-write", "a0 is written with mov a0.x, ... in vs_1_1", span,
                        ins, pos)
        if info.dst_masks is not None and dst.mask.text() not in \
                {m if m != "xyzw" else "" for m in info.dst_masks}:
            self.report("write-mask", f"'{info.mnemonic}' writes "
                        f"{' or '.join('.' + m for m in info.dst_masks)}", span, ins, pos)
        elif profile in _PS_1_3 and info.kind is Kind.ARITHMETIC and \
                dst.mask.bits not in _PS_1_3_MASKS:
            self.report("write-mask", f"{profile} write masks are .rgb, .a or none", span, ins,
                        pos)
        elif profile.is_pixel and info.kind is Kind.TEXTURE and info.opcode is not \
                Opcode.TEXCRD and not dst.mask.is_full:
            self.report("write-mask", f"'{info.mnemonic}' writes the whole register", span,
                        ins, pos)

    def _source(self, ins: Instruction, index: int, src: Src, role: Role, pos: int) -> None:
        profile, span, info = self.profile, operand_span(src, ins), ins.info
        reg = src.register
        allowed = _ROLE_FILES.get(role, _PS_VALUES if profile.is_pixel else _VS_VALUES)
        if reg.file not in allowed:
            self.report("register-type", f"{reg} cannot be a source of '{info.mnemonic}' in "
                        f"{profile}", span, ins, pos)
            return
        if src.relative is not None:
            self._relative(ins, src, pos)
        elif not self._in_range(reg, span, ins, pos):
            return
        modifier = src.modifier
        if modifier not in self.limits.source_modifiers:
            name = "1 - r" if modifier is M.COMPLEMENT else f"_{modifier.value}"
            self.report("source-modifier", f"the source modifier '{name}' is not one of "
                        f"{profile}", span, ins, pos)
        elif modifier in _DIVIDES and ins.opcode not in (Opcode.TEXLD, Opcode.TEXCRD):
            self.report("source-modifier", f"_{modifier.value} divides a texld or texcrd "
                        "coordinate only", span, ins, pos)
        elif src.negate and modifier in (M.COMPLEMENT, *_DIVIDES):
            name = "1 - r" if modifier is M.COMPLEMENT else f"_{modifier.value}"
            self.report("source-modifier", f"'{name}' cannot be negated", span, ins, pos)
        elif src.negate and role in (Role.TEXTURE, Role.COORD, Role.KILL):
            self.report("source-modifier", f"the operand of '{info.mnemonic}' cannot be "
                        "negated", span, ins, pos)
        self._swizzle(ins, src, role, pos)

    def _relative(self, ins: Instruction, src: Src, pos: int) -> None:
        rel, span = src.relative, operand_span(src, ins)
        assert rel is not None
        if self.profile.is_pixel or src.register.file is not R.CONST:
            self.report("relative-addressing", f"{self.profile} addresses c# only relatively, "
                        "in vertex shaders", span, ins, pos)
            return
        if rel.register.file is not R.ADDR or rel.swizzle.components != (0, 0, 0, 0):
            self.report("address-swizzle", "vs_1_1 indexes c# with a0.x only (c0[a0.x])",
                        span, ins, pos)
        if src.register.index >= register_count(self.profile, R.CONST):
            self.report("register-index", f"c{src.register.index} is beyond the {self.profile}"
                        " constants", span, ins, pos)

    def _swizzle(self, ins: Instruction, src: Src, role: Role, pos: int) -> None:
        profile, comps, span = self.profile, src.swizzle.components, operand_span(src, ins)
        if profile.is_vertex:
            if role is Role.SCALAR and not src.swizzle.is_replicate:
                self.report("replicate-swizzle", f"'{ins.info.mnemonic}' reads one component: "
                            "write .x, .y, .z or .w", span, ins, pos)
            return
        if role is Role.COORD:  # ps_1_4 texld/texcrd
            ok = src.swizzle.is_identity or comps in (_XYZ, _XYW)
            what = ".xyz or .xyw"
        elif role in (Role.TEXTURE, Role.KILL):
            ok, what = src.swizzle.is_identity, "no swizzle"
        elif profile is P.PS_1_4:
            ok, what = src.swizzle.is_identity or src.swizzle.is_replicate, \
                "none or a replicate (.r, .g, .b, .a)"
        else:
            ok = src.swizzle.is_identity or comps in (_ALPHA_REPLICATE, _BLUE_REPLICATE)
            what = "none, .a or .b"
        if not ok:
            self.report("ps-swizzle", f"{profile} source selectors here are {what}", span, ins,
                        pos)

    def _in_range(self, reg: Register, span, stmt, pos: int) -> bool:
        n = register_count(self.profile, reg.file)
        if 0 <= reg.index < n:
            return True
        have = (f"{self.profile} has no {reg.file.value}# register" if n == 0 else
                f"{self.profile} has {reg.file.value}0-{reg.file.value}{n - 1}"
                if reg.file.numbered else f"{self.profile} has no {reg.file.value}")
        self.report("register-index" if n else "register-type", f"{reg}: {have}", span, stmt,
                    pos)
        return False

    # -- pixel-shader structure ----------------------------------------------------------
    def _pixel_order(self, ins: Instruction, pos: int) -> None:
        span = op_span(ins)
        if ins.opcode is Opcode.PHASE:
            if self.phase == 2:
                self.report("phase", "phase comes once: it ends phase 1", span, ins, pos)
            self.phase, self.arithmetic_seen = 2, False
            return
        if ins.info.kind is Kind.TEXTURE:
            if self.arithmetic_seen:
                where = "in a phase" if self.profile is P.PS_1_4 else "in ps_1_1-1_3"
                self.report("texture-order", f"texture instructions come before the "
                            f"arithmetic ones {where}", span, ins, pos)
            if ins.opcode is Opcode.TEXDEPTH and self.phase == 1:
                self.report("phase", "texdepth belongs to phase 2", span, ins, pos)
            if ins.opcode is Opcode.TEXDEPTH and ins.dst is not None and \
                    ins.dst.register != Register(R.TEMP, 5):
                self.report("destination-temp", "texdepth writes r5", operand_span(ins.dst, ins),
                            ins, pos)
        elif ins.opcode is not Opcode.NOP:
            self.arithmetic_seen = True
            if ins.opcode is Opcode.BEM and self.phase == 2:
                self.report("phase", "bem belongs to phase 1", span, ins, pos)

    def _texture_registers(self, ins: Instruction, pos: int) -> None:
        """ps_1_1-1_3: t# comes from texture instructions, each stage once, in order."""
        info, dst = ins.info, ins.dst
        is_texture = info.kind is Kind.TEXTURE
        for src, role in zip(ins.srcs, info.roles_in(self.profile)):
            if src.register.file is not R.TEXCOORD or role is Role.KILL:
                continue  # texkill tests t#'s texture coordinate, not a texture result
            span = operand_span(src, ins)
            if src.register.index not in self.textures_written:
                self.report("texture-register", f"{src.register} is read before a texture "
                            "instruction writes it", span, ins, pos)
            elif role is Role.TEXTURE and dst is not None and \
                    src.register.index >= dst.register.index:
                self.report("texture-register", f"stage {dst.register.index} can read only "
                            f"the results of earlier stages (t0-t{dst.register.index - 1})",
                            span, ins, pos)
        if dst is None or dst.register.file is not R.TEXCOORD:
            if is_texture and dst is not None:
                self.report("texture-register", f"'{info.mnemonic}' writes t#",
                            operand_span(dst, ins), ins, pos)
            return
        span = operand_span(dst, ins)
        if not is_texture:
            self.report("texture-register", f"t# registers are written by texture "
                        f"instructions only in {self.profile}; use r0 or r1", span, ins, pos)
        elif dst.register.index in self.textures_written:
            self.report("texture-register", f"{dst.register} is already written by a texture "
                        "instruction", span, ins, pos)
        else:
            self.textures_written.add(dst.register.index)

    def _ps_1_4_coordinate(self, ins: Instruction, pos: int) -> None:
        """ps_1_4 texld/texcrd: t# coordinates; r# (a dependent read) only in phase 2."""
        coord = ins.srcs[0]
        if coord.register.file is R.TEMP:
            if ins.opcode is Opcode.TEXCRD:
                self.report("register-type", "texcrd copies a t# coordinate",
                            operand_span(coord, ins), ins, pos)
            elif self.phase == 1 or not self.has_phase:
                # "the first three components (XYZ) must have been initialized in the
                # previous phase" (texld - ps_1_4)
                self.report("dependent-read", "texld from an r# reads a value of phase 1: it "
                            "belongs to phase 2 (after 'phase')", operand_span(coord, ins), ins,
                            pos)
        elif coord.modifier is M.DZ and ins.opcode is Opcode.TEXLD:
            self.report("source-modifier", "_dz divides an r# coordinate of texld (phase 2)",
                        operand_span(coord, ins), ins, pos)

    def _count(self, ins: Instruction, pos: int) -> None:
        cost = ins.info.slots(self.profile) or 0
        if self.profile.is_vertex:
            before = self.slots[0][0]
            self.slots[0][0] += cost
            if before <= self.limits.slots < self.slots[0][0]:
                self.report("slot-limit", f"more than {self.limits.slots} instruction slots",
                            op_span(ins), ins, pos)
            return
        phase = self.slots[self.phase - 1]
        texture = ins.info.kind is Kind.TEXTURE
        if ins.coissue:
            return  # shares the slot of the instruction it pairs with
        column, limit = (1, self.limits.texture_slots) if texture else \
            (0, self.limits.arithmetic_slots)
        before = phase[column]
        phase[column] += cost
        if limit is not None and before <= limit < phase[column]:
            what = "texture" if texture else "arithmetic"
            where = " in this phase" if self.profile is P.PS_1_4 else ""
            self.report("slot-limit", f"more than {limit} {what} slots{where}", op_span(ins),
                        ins, pos)
