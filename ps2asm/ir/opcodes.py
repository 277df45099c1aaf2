"""The instruction table: the one source of instruction facts.

The validator (operand roles, slots, masks, modifiers), the interpreter (which kernel, which
components a source feeds, which results need no rounding), the folder and the range facts
(what folds, what is left undefined), the GLSL emitter and ``ps2asm ops`` all read this
table; nothing else keeps a second copy.  Facts come from ``sm2-reference.md`` §5–§6 and the
D3D9 assembly reference on learn.microsoft.com (windows/win32/direct3dhlsl): slot costs and
availability from the "Instructions - vs_1_1 / vs_2_0 / vs_2_x / vs_3_0", "ps_1_1, ps_1_2,
ps_1_3, ps_1_4 Instructions" and "ps_2_0 / ps_2_x / ps_3_0 Instructions" tables; token numbers
from D3DSHADER_INSTRUCTION_OPCODE_TYPE (d3d9types.h, windows-hardware/drivers/ddi/d3d9types).
docs/shader-models.md lists them.

The semantics of each kind (interpreter kernels, GLSL rules, range transfer, exact replay,
program strategies) are registries keyed by opcode elsewhere; ``tests/ir/test_registries.py``
checks that each covers every opcode this table says it must.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property, lru_cache
from typing import Any


class Opcode(StrEnum):
    NOP = "nop"
    MOV = "mov"
    MOVA = "mova"
    ADD = "add"
    SUB = "sub"
    MUL = "mul"
    MAD = "mad"
    ABS = "abs"
    DP3 = "dp3"
    DP4 = "dp4"
    DP2ADD = "dp2add"
    MIN = "min"
    MAX = "max"
    SLT = "slt"
    SGE = "sge"
    SGN = "sgn"
    CMP = "cmp"
    FRC = "frc"
    LRP = "lrp"
    RCP = "rcp"
    RSQ = "rsq"
    EXP = "exp"
    EXPP = "expp"
    LOG = "log"
    LOGP = "logp"
    POW = "pow"
    NRM = "nrm"
    CRS = "crs"
    DST = "dst"
    LIT = "lit"
    SINCOS = "sincos"
    M4X4 = "m4x4"
    M4X3 = "m4x3"
    M3X4 = "m3x4"
    M3X3 = "m3x3"
    M3X2 = "m3x2"
    TEXLD = "texld"
    TEXLDP = "texldp"
    TEXLDB = "texldb"
    TEXKILL = "texkill"
    IF = "if"
    ELSE = "else"
    ENDIF = "endif"
    REP = "rep"
    ENDREP = "endrep"
    LOOP = "loop"
    ENDLOOP = "endloop"
    CALL = "call"
    CALLNZ = "callnz"
    LABEL = "label"
    RET = "ret"
    # shader model 1 pixel shaders
    TEX = "tex"
    TEXCOORD = "texcoord"
    TEXCRD = "texcrd"
    TEXBEM = "texbem"
    TEXBEML = "texbeml"
    TEXREG2AR = "texreg2ar"
    TEXREG2GB = "texreg2gb"
    TEXREG2RGB = "texreg2rgb"
    TEXM3X2PAD = "texm3x2pad"
    TEXM3X2TEX = "texm3x2tex"
    TEXM3X2DEPTH = "texm3x2depth"
    TEXM3X3PAD = "texm3x3pad"
    TEXM3X3TEX = "texm3x3tex"
    TEXM3X3SPEC = "texm3x3spec"
    TEXM3X3VSPEC = "texm3x3vspec"
    TEXM3X3 = "texm3x3"
    TEXDP3 = "texdp3"
    TEXDP3TEX = "texdp3tex"
    TEXDEPTH = "texdepth"
    BEM = "bem"
    CND = "cnd"
    PHASE = "phase"
    # 2_x and shader model 3
    TEXLDL = "texldl"
    TEXLDD = "texldd"
    DSX = "dsx"
    DSY = "dsy"
    SETP = "setp"  # setp_comp: written setp_gt ... (Instruction.comparison)
    BREAK = "break"
    BREAKC = "breakc"  # break_comp: written break_gt ...
    BREAKP = "breakp"
    IFC = "ifc"  # if_comp: written if_gt ...


class Kind(StrEnum):
    ARITHMETIC = "arithmetic"
    TEXTURE = "texture"
    FLOW = "flow"


class Role(StrEnum):
    """What an operand slot holds."""

    VALUE = "value"  # a float source, swizzle/negate allowed
    SCALAR = "scalar"  # a float source that must carry a replicate swizzle
    COORD = "coord"  # texture coordinate: t#/r#, no swizzle or modifier
    SAMPLER = "sampler"
    MATRIX = "matrix"  # first of N consecutive registers, no swizzle or negate
    SINCOS_CONST = "sincos_const"  # vs/ps 2.0 sincos constant operands
    SCRATCH = "scratch"  # sgn's two scratch temporaries (contents undefined after)
    BOOL = "bool"  # b# (or !b#); p0.c / !p0.c where the profile has predication (if, callnz)
    INT = "int"
    LABEL = "label"
    LOOP = "loop"  # the aL operand of loop
    KILL = "kill"  # texkill's operand
    TEXTURE = "texture"  # ps_1_1-1_3: a t# holding an earlier texture stage's result
    PREDICATE = "predicate"  # p0 with a replicate swizzle, or !p0 (breakp)


class Roles:
    """``Role``'s members as plain class attributes, for code that tests an operand's role
    per operand (as ``nodes.RegisterFiles``: on Python 3.11 ``Role.MATRIX`` passes through
    ``EnumType.__getattr__``'s lookup hook)."""

    VALUE = Role.VALUE
    SCALAR = Role.SCALAR
    COORD = Role.COORD
    SAMPLER = Role.SAMPLER
    MATRIX = Role.MATRIX
    SINCOS_CONST = Role.SINCOS_CONST
    SCRATCH = Role.SCRATCH
    BOOL = Role.BOOL
    INT = Role.INT
    LABEL = Role.LABEL
    LOOP = Role.LOOP
    KILL = Role.KILL
    TEXTURE = Role.TEXTURE
    PREDICATE = Role.PREDICATE


class Result(StrEnum):
    """How the result relates to the destination mask."""

    VECTOR = "vector"  # per component: d.c depends on the sources' component c
    REPLICATE = "replicate"  # one scalar written to every masked component
    SPECIAL = "special"  # per-instruction component rules (crs, dst, lit, sincos, nrm, m*x*)
    NONE = "none"


class Lookup(StrEnum):
    """How a texture instruction forms its sample position."""

    NONE = "none"  # not a lookup (texkill included)
    PLAIN = "plain"  # texld: the coordinate as it is
    PROJECTED = "projected"  # texldp: the coordinate divided by its w
    BIASED = "biased"  # texldb: the coordinate, LOD bias from its w
    LOD = "lod"  # texldl: the coordinate, LOD from its w
    GRADIENTS = "gradients"  # texldd: the coordinate and two gradient operands


class Trait(StrEnum):
    """Yes/no facts about an instruction (a small frozen set per row)."""

    SMALL_INTEGER_RESULT = "small_integer_result"  # every result is -1, 0 or 1 (slt, sge, sgn)
    NO_FOLD = "no_fold"  # never replaced by ``mov d, c#`` (a0 rounding, undefined components)
    # reads texture-stage state (the bump-environment matrix, the luminance scale/offset) of
    # the stage its destination register names: texbem, texbeml, bem
    STAGE_STATE = "stage_state"
    DERIVATIVE = "derivative"  # reads the other lanes of its 2x2 pixel quad (dsx, dsy)


# lit clamps its exponent to +-127.9961 (8.8 fixed point, sm2-reference §6.2)
LIT_POWER_LIMIT = 127.9961

# Components a source feeds: "mask" = the destination's masked components through the
# swizzle; "scalar" = the replicate component; a string of letters = those components.
Reads = str


@dataclass(frozen=True)
class InstructionInfo:
    opcode: Opcode
    kind: Kind
    # (profile name, slot cost) for each profile that has the instruction; a profile not
    # listed lacks it.  Per-profile data so that other shader models are more rows of data.
    profile_slots: tuple[tuple[str, int], ...]
    has_dst: bool
    roles: tuple[Role, ...]
    reads: tuple[Reads, ...]  # one per source
    result: Result
    saturate_ok: bool = True
    dst_temp_only: bool = False  # destination must be r#
    dst_masks: tuple[str, ...] | None = None  # allowed masks as letters; None = any
    dst_not_src: tuple[int, ...] = ()  # sources the destination register must not alias
    no_swizzle: tuple[int, ...] = ()  # sources that take no swizzle (crs)
    matrix_rows: int = 0  # m*x*: number of consecutive src1 registers (result components)
    matrix_width: int = 0  # m*x*: components of each row (and of src0) in the dot products
    lookup: Lookup = Lookup.NONE
    selects: tuple[int, ...] = ()  # sources each result component is taken from unchanged
    #                                (up to its sign): no rounding step (mov, abs, min, max, cmp)
    clobbers_srcs: tuple[int, ...] = ()  # sources whose whole register is undefined afterwards
    undefined_dst: str = ""  # destination components left undefined when outside the mask
    traits: frozenset[Trait] = frozenset()
    doc: str = ""
    # D3DSIO_* number (the instruction token's low 16 bits) and the control bits (16-23)
    # that tell texldp (1) and texldb (2) from texld
    token: int = 0
    token_controls: int = 0
    # other operand shapes in some profiles: (profiles, roles, reads); ``roles``/``reads``
    # above are the form every other profile uses
    forms: tuple[tuple[tuple[str, ...], tuple[Role, ...], tuple[Reads, ...]], ...] = ()
    compares: bool = False  # takes a comparison (if_comp, break_comp, setp_comp)
    slot_note: str = ""  # where the cost depends on more than the profile
    # ps_1_x: samples the texture bound to the stage its destination register names (tex,
    # texbem, texm3x3tex, ps_1_4 texld r#, ...); not texcoord, texcrd, the pads or texdp3
    stage_lookup: bool = False

    @property
    def mnemonic(self) -> str:
        """The reference's name: ``if_comp`` for IFC, else the opcode's spelling."""
        return f"{COMPARISON_STEMS[self.opcode]}_comp" if self.compares else self.opcode.value

    def roles_in(self, profile: str) -> tuple[Role, ...]:
        return self._form(profile)[0]

    def reads_in(self, profile: str) -> tuple[Reads, ...]:
        return self._form(profile)[1]

    def _form(self, profile: str) -> tuple[tuple[Role, ...], tuple[Reads, ...]]:
        name = str(profile)
        for profiles, roles, reads in self.forms:
            if name in profiles:
                return roles, reads
        return self.roles, self.reads

    def available(self, profile: str) -> bool:
        return self.slots(profile) is not None

    def slots(self, profile: str) -> int | None:
        """Slot cost in ``profile``; None where the profile lacks the instruction."""
        return self._slots_by_profile.get(profile)

    @cached_property
    def _slots_by_profile(self) -> dict[str, int]:
        # kept: the validator and back ends ask for every instruction they check (a Profile
        # is the str of its value, so it finds its row)
        return dict(self.profile_slots)

    @property
    def folds(self) -> bool:
        """Whether an instruction with exact results may become ``mov d, c#``."""
        return Trait.NO_FOLD not in self.traits

    @property
    def leaves_undefined(self) -> bool:
        """Whether registers or components beyond the written ones are undefined after it."""
        return bool(self.clobbers_srcs or self.undefined_dst)

    @property
    def exact_result(self) -> bool:
        """Whether every result is already a value of the sources' format (the interpreter
        skips the rounding step): a selected source or a small integer."""
        return bool(self.selects) or Trait.SMALL_INTEGER_RESULT in self.traits


# Every shader model, in the order the table's columns are shown (ir.Profile has the same
# values; this module cannot import it, nodes.py imports this one).
VS_PROFILES = ("vs_1_1", "vs_2_0", "vs_2_x", "vs_3_0")
PS_PROFILES = ("ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4", "ps_2_0", "ps_2_x", "ps_3_0")
PROFILES = VS_PROFILES + PS_PROFILES


def _short(name: str) -> str:
    return name.replace("_", "")[:4]  # vs_1_1 -> vs11, ps_2_x -> ps2x


_SHORT = {_short(p): p for p in PROFILES}


def _cost(spec: str) -> tuple[tuple[str, int], ...]:
    """``"vs11-vs30=1 ps20-ps30=2"`` → ((profile, slots), ...): ranges run within a stage."""
    out: dict[str, int] = {}
    for item in spec.split():
        names, n = item.split("=")
        first, _, last = names.partition("-")
        order = VS_PROFILES if first.startswith("vs") else PS_PROFILES
        lo = order.index(_SHORT[first])
        hi = order.index(_SHORT[last or first])
        for p in order[lo:hi + 1]:
            out[p] = int(n)
    return tuple((p, out[p]) for p in PROFILES if p in out)


def _i(opcode: Opcode, kind: Kind, cost: str, token: int, dst: bool, roles: Iterable[Role],
       reads: Iterable[Reads], result: Result, traits: Iterable[Trait] = (),
       **kw: Any) -> InstructionInfo:  # kw: InstructionInfo's other fields, each its own type
    return InstructionInfo(opcode, kind, _cost(cost), dst, tuple(roles), tuple(reads), result,
                           traits=frozenset(traits), token=token, **kw)


A, T, F = Kind.ARITHMETIC, Kind.TEXTURE, Kind.FLOW
V, S = Role.VALUE, Role.SCALAR
VEC, REP, SPEC, NONE = Result.VECTOR, Result.REPLICATE, Result.SPECIAL, Result.NONE
SMALL_INT = Trait.SMALL_INTEGER_RESULT
TX = Role.TEXTURE

# Slot-cost shorthands for the common spreads.
ALL1 = "vs11-vs30=1 ps11-ps30=1"  # every profile, one slot
VS1_PS2 = "vs11-vs30=1 ps20-ps30=1"  # every vertex model, pixel models from 2_0
SM2UP = "vs20-vs30={n} ps20-ps30={n}"  # from shader model 2 on
VS_FLOW = "vs20-vs30={n} ps2x-ps30={n}"  # static flow control: vs_2_0 on, ps_2_x on
DYN_FLOW = "vs2x-vs30={n} ps2x-ps30={n}"  # dynamic flow control / predication: the 2_x on
PS1 = "ps11-ps13=1"  # the ps_1_1-1_3 texture-addressing instructions
SM3_SINCOS = ((("vs_3_0", "ps_3_0"), (S,), ("scalar",)),)  # one source in shader model 3

_TABLE = [
    _i(Opcode.NOP, A, "vs11-vs30=1 ps11-ps14=0 ps20-ps30=1", 0, False, [], [], NONE,
       doc="no operation (costs a slot)"),
    _i(Opcode.MOV, A, ALL1, 1, True, [V], ["mask"], VEC, selects=(0,), doc="d = s"),
    _i(Opcode.MOVA, A, "vs20-vs30=1", 46, True, [V], ["mask"], VEC, saturate_ok=False,
       traits=[Trait.NO_FOLD], doc="a0.c = round-to-nearest(s.c)"),
    _i(Opcode.ADD, A, ALL1, 2, True, [V, V], ["mask", "mask"], VEC, doc="d = s0 + s1"),
    _i(Opcode.SUB, A, ALL1, 3, True, [V, V], ["mask", "mask"], VEC, doc="d = s0 - s1"),
    _i(Opcode.MUL, A, ALL1, 5, True, [V, V], ["mask", "mask"], VEC, doc="d = s0 * s1"),
    _i(Opcode.MAD, A, ALL1, 4, True, [V, V, V], ["mask"] * 3, VEC, doc="d = s0 * s1 + s2"),
    _i(Opcode.ABS, A, SM2UP.format(n=1), 35, True, [V], ["mask"], VEC, selects=(0,),
       doc="d = |s|"),
    _i(Opcode.DP3, A, ALL1, 8, True, [V, V], ["xyz", "xyz"], REP, doc="d = s0.xyz . s1.xyz"),
    _i(Opcode.DP4, A, "vs11-vs30=1 ps12-ps13=2 ps14-ps30=1", 9, True, [V, V],
       ["xyzw", "xyzw"], REP, doc="d = s0 . s1"),
    _i(Opcode.DP2ADD, A, "ps20-ps30=2", 90, True, [V, V, S], ["xy", "xy", "scalar"], REP,
       doc="d = s0.x*s1.x + s0.y*s1.y + s2"),
    _i(Opcode.MIN, A, VS1_PS2, 10, True, [V, V], ["mask", "mask"], VEC, selects=(0, 1),
       doc="d = s0 < s1 ? s0 : s1"),
    _i(Opcode.MAX, A, VS1_PS2, 11, True, [V, V], ["mask", "mask"], VEC, selects=(0, 1),
       doc="d = s0 >= s1 ? s0 : s1"),
    _i(Opcode.SLT, A, "vs11-vs30=1", 12, True, [V, V], ["mask", "mask"], VEC,
       traits=[SMALL_INT], doc="d = s0 < s1 ? 1 : 0"),
    _i(Opcode.SGE, A, "vs11-vs30=1", 13, True, [V, V], ["mask", "mask"], VEC,
       traits=[SMALL_INT], doc="d = s0 >= s1 ? 1 : 0"),
    _i(Opcode.SGN, A, "vs20-vs30=3", 34, True, [V, Role.SCRATCH, Role.SCRATCH], ["mask", "", ""],
       VEC, clobbers_srcs=(1, 2), traits=[SMALL_INT, Trait.NO_FOLD],
       doc="d = sign(s0); s1, s2 are scratch temporaries"),
    _i(Opcode.CMP, A, "ps12-ps13=2 ps14-ps30=1", 88, True, [V, V, V], ["mask"] * 3, VEC,
       selects=(1, 2), doc="d = s0 >= 0 ? s1 : s2"),
    _i(Opcode.CND, A, "ps11-ps14=1", 80, True, [V, V, V], ["mask"] * 3, VEC, selects=(1, 2),
       doc="d = s0 > 0.5 ? s1 : s2 (ps_1_1-1_3: s0 must be r0.a)"),
    _i(Opcode.FRC, A, "vs11=3 vs20-vs30=1 ps20-ps30=1", 19, True, [V], ["mask"], VEC,
       saturate_ok=False, doc="d = s - floor(s)"),
    _i(Opcode.LRP, A, "vs20-vs30=2 ps11-ps14=1 ps20-ps30=2", 18, True, [V, V, V], ["mask"] * 3,
       VEC, doc="d = s2 + s0 * (s1 - s2)"),
    _i(Opcode.RCP, A, VS1_PS2, 6, True, [S], ["scalar"], REP, doc="d = 1 / s"),
    _i(Opcode.RSQ, A, VS1_PS2, 7, True, [S], ["scalar"], REP, doc="d = 1 / sqrt(|s|)"),
    _i(Opcode.EXP, A, "vs11=10 vs20-vs30=1 ps20-ps30=1", 14, True, [S], ["scalar"], REP,
       doc="d = 2^s"),
    _i(Opcode.EXPP, A, "vs11-vs30=1", 78, True, [S], ["scalar"], REP,
       doc="d = 2^s, 10-bit precision"),
    _i(Opcode.LOG, A, "vs11=10 vs20-vs30=1 ps20-ps30=1", 15, True, [S], ["scalar"], REP,
       doc="d = log2(|s|)"),
    _i(Opcode.LOGP, A, "vs11-vs30=1", 79, True, [S], ["scalar"], REP,
       doc="d = log2(|s|), 10-bit precision"),
    _i(Opcode.POW, A, SM2UP.format(n=3), 32, True, [S, S], ["scalar", "scalar"], REP,
       dst_temp_only=True, dst_not_src=(1,), doc="d = |s0|^s1"),
    _i(Opcode.NRM, A, SM2UP.format(n=3), 36, True, [V], ["xyz"], SPEC, dst_temp_only=True,
       dst_not_src=(0,), doc="d = s / |s.xyz| (all four components scaled)"),
    _i(Opcode.CRS, A, SM2UP.format(n=2), 33, True, [V, V], ["xyz", "xyz"], SPEC,
       no_swizzle=(0, 1), dst_temp_only=True,
       dst_masks=("x", "y", "z", "xy", "xz", "yz", "xyz"), dst_not_src=(0, 1),
       doc="d.xyz = s0 x s1"),
    _i(Opcode.DST, A, "vs11-vs30=1", 17, True, [V, V], ["yz", "yw"], SPEC,
       doc="d = (1, s0.y*s1.y, s0.z, s1.w)"),
    _i(Opcode.LIT, A, "vs11=1 vs20-vs30=3", 16, True, [V], ["xyw"], SPEC,
       doc=f"d = (1, max(s.x, 0), s.x > 0 and s.y > 0 ? s.y^p : 0, 1), p = s.w clamped to "
           f"+-{LIT_POWER_LIMIT}"),
    _i(Opcode.SINCOS, A, SM2UP.format(n=8), 37, True, [S, Role.SINCOS_CONST, Role.SINCOS_CONST],
       ["scalar", "", ""], SPEC, saturate_ok=False, dst_temp_only=True,
       dst_masks=("x", "y", "xy"), undefined_dst="xyz", traits=[Trait.NO_FOLD],
       forms=SM3_SINCOS, doc="d.x = cos(s0), d.y = sin(s0) (vs_3_0/ps_3_0: s0 alone)"),
    _i(Opcode.M4X4, A, "vs11-vs30=4 ps20-ps30=4", 20, True, [V, Role.MATRIX], ["xyzw", "xyzw"],
       SPEC, dst_masks=("xyzw", "xyz"), dst_not_src=(0,), matrix_rows=4, matrix_width=4,
       doc="d.c = dp4(s0, s1[c])"),
    _i(Opcode.M4X3, A, "vs11-vs30=3 ps20-ps30=3", 21, True, [V, Role.MATRIX], ["xyzw", "xyzw"],
       SPEC, dst_masks=("xyz",), dst_not_src=(0,), matrix_rows=3, matrix_width=4,
       doc="d.xyz = dp4(s0, s1[c])"),
    _i(Opcode.M3X4, A, "vs11-vs30=4 ps20-ps30=4", 22, True, [V, Role.MATRIX], ["xyz", "xyz"],
       SPEC, dst_masks=("xyzw", "xyz"), dst_not_src=(0,), matrix_rows=4, matrix_width=3,
       doc="d.c = dp3(s0, s1[c])"),
    _i(Opcode.M3X3, A, "vs11-vs30=3 ps20-ps30=3", 23, True, [V, Role.MATRIX], ["xyz", "xyz"],
       SPEC, dst_masks=("xyz",), dst_not_src=(0,), matrix_rows=3, matrix_width=3,
       doc="d.xyz = dp3(s0, s1[c])"),
    _i(Opcode.M3X2, A, "vs11-vs30=2 ps20-ps30=2", 24, True, [V, Role.MATRIX], ["xyz", "xyz"],
       SPEC, dst_masks=("xy",), dst_not_src=(0,), matrix_rows=2, matrix_width=3,
       doc="d.xy = dp3(s0, s1[c])"),
    _i(Opcode.BEM, A, "ps14=2", 89, True, [V, V], ["xy", "xy"], SPEC, dst_masks=("xy",),
       dst_temp_only=True, traits=[Trait.STAGE_STATE],
       doc="d.xy = s0.xy + bump matrix of stage d * s1.xy (phase 1 only)"),
    _i(Opcode.DSX, A, "ps2x-ps30=2", 91, True, [V], ["mask"], VEC, [Trait.DERIVATIVE],
       doc="d = rate of change of s along screen x (ps_2_x: gradient caps)"),
    _i(Opcode.DSY, A, "ps2x-ps30=2", 92, True, [V], ["mask"], VEC, [Trait.DERIVATIVE],
       doc="d = rate of change of s along screen y (ps_2_x: gradient caps)"),
    _i(Opcode.SETP, A, DYN_FLOW.format(n=1), 94, True, [V, V], ["mask", "mask"], VEC,
       saturate_ok=False, compares=True,
       doc="p0.c = s0.c <comp> s1.c (the reference lists it with flow control)"),
    # -- texture instructions -----------------------------------------------------------
    _i(Opcode.TEXLD, T, "ps14-ps30=1", 66, True, [Role.COORD, Role.SAMPLER], ["coord", ""], SPEC,
       lookup=Lookup.PLAIN, saturate_ok=False,
       stage_lookup=True, dst_temp_only=True, dst_masks=("xyzw",),
       forms=((("ps_1_4",), (Role.COORD,), ("coord",)),),
       slot_note="ps_3_0: 4 slots for a cube map",
       doc="d = sample(s1, s0) (ps_1_4: texld r#, t#/r# samples stage #)"),
    _i(Opcode.TEXLDP, T, "ps20-ps2x=1 ps30=3", 66, True, [Role.COORD, Role.SAMPLER], ["coord", ""],
       SPEC, lookup=Lookup.PROJECTED, saturate_ok=False, dst_temp_only=True, dst_masks=("xyzw",),
       token_controls=1, slot_note="ps_3_0: 4 slots for a cube map",
       doc="d = sample(s1, s0 / s0.w)"),
    _i(Opcode.TEXLDB, T, "ps20-ps2x=1 ps30=6", 66, True, [Role.COORD, Role.SAMPLER], ["coord", ""],
       SPEC, lookup=Lookup.BIASED, saturate_ok=False, dst_temp_only=True, dst_masks=("xyzw",),
       token_controls=2, slot_note="ps_2_x: 6 slots without a texture-instruction limit",
       doc="d = sample(s1, s0) with LOD bias s0.w"),
    _i(Opcode.TEXLDL, T, "vs30=2 ps30=2", 95, True, [Role.COORD, Role.SAMPLER], ["coord", ""],
       SPEC, lookup=Lookup.LOD, saturate_ok=False, dst_temp_only=True,
       slot_note="5 slots for a cube map", doc="d = sample(s1, s0) at LOD s0.w"),
    _i(Opcode.TEXLDD, T, "ps2x-ps30=3", 93, True, [Role.COORD, Role.SAMPLER, V, V],
       ["coord", "", "coord", "coord"], SPEC, lookup=Lookup.GRADIENTS, saturate_ok=False,
       dst_temp_only=True, doc="d = sample(s1, s0) with gradients s2 (x) and s3 (y)"),
    _i(Opcode.TEXKILL, T, "ps11-ps2x=1 ps30=2", 65, False, [Role.KILL], ["xyzw"], NONE,
       saturate_ok=False,
       doc="discard the pixel if any component < 0 (ps_1_x: xyz of t#/r#)"),
    _i(Opcode.TEX, T, PS1, 66, True, [], [], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="t# = sample(stage #, texture coordinate #)"),
    _i(Opcode.TEXCOORD, T, PS1, 64, True, [], [], SPEC, saturate_ok=False,
       doc="t# = (u, v, w, 1) of texture coordinate #, clamped to [0, 1]"),
    _i(Opcode.TEXCRD, T, "ps14=1", 64, True, [Role.COORD], ["mask"], SPEC, saturate_ok=False,
       dst_temp_only=True, doc="r# = texture coordinate t# (rgb or rg)"),
    _i(Opcode.TEXBEM, T, PS1, 67, True, [TX], ["xy"], SPEC, saturate_ok=False,
       stage_lookup=True,
       traits=[Trait.STAGE_STATE], doc="t(m) = sample(stage m, t(m) + bump matrix * s.xy)"),
    _i(Opcode.TEXBEML, T, "ps11-ps13=2", 68, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       slot_note="1 texture + 1 arithmetic slot",
       traits=[Trait.STAGE_STATE], doc="texbem, then scaled by luminance s.z * scale + offset"),
    _i(Opcode.TEXREG2AR, T, PS1, 69, True, [TX], ["xw"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="t(m) = sample(stage m, (s.a, s.r))"),
    _i(Opcode.TEXREG2GB, T, PS1, 70, True, [TX], ["yz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="t(m) = sample(stage m, (s.g, s.b))"),
    _i(Opcode.TEXREG2RGB, T, "ps12-ps13=1", 82, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="t(m) = sample(stage m, s.rgb)"),
    _i(Opcode.TEXM3X2PAD, T, PS1, 71, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       doc="first row of a 3x2 matrix: texcoord(m) . s.rgb"),
    _i(Opcode.TEXM3X2TEX, T, PS1, 72, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="last row of a 3x2 matrix, then t(m) = sample(stage m, (u, v))"),
    _i(Opcode.TEXM3X2DEPTH, T, "ps13=1", 84, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       doc="last row of a 3x2 matrix; depth = u / v"),
    _i(Opcode.TEXM3X3PAD, T, PS1, 73, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       doc="first or second row of a 3x3 matrix: texcoord(m) . s.rgb"),
    _i(Opcode.TEXM3X3TEX, T, PS1, 74, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="last row of a 3x3 matrix, then t(m) = sample(stage m, (u, v, w))"),
    _i(Opcode.TEXM3X3SPEC, T, PS1, 76, True, [TX, V], ["xyz", "xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="last row of a 3x3 matrix, then sample the reflection about the normal of eye ray s1"),
    _i(Opcode.TEXM3X3VSPEC, T, PS1, 77, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="texm3x3spec with the eye ray in the w of the three texture coordinates"),
    _i(Opcode.TEXM3X3, T, "ps12-ps13=1", 86, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       doc="last row of a 3x3 matrix; t(m) = (u, v, w, 1), no lookup"),
    _i(Opcode.TEXDP3, T, "ps12-ps13=1", 85, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       doc="t(m) = replicate(texcoord(m) . s.rgb)"),
    _i(Opcode.TEXDP3TEX, T, "ps12-ps13=1", 83, True, [TX], ["xyz"], SPEC, saturate_ok=False,
       stage_lookup=True,
       doc="t(m) = sample(stage m, (texcoord(m) . s.rgb, 0))"),
    _i(Opcode.TEXDEPTH, T, "ps14=1", 87, True, [], [], SPEC, saturate_ok=False,
       dst_temp_only=True, doc="depth = r5.r / r5.g (phase 2, dst r5 only)"),
    # -- flow control ---------------------------------------------------------------------
    _i(Opcode.IF, F, VS_FLOW.format(n=3), 40, False, [Role.BOOL], [""], NONE, saturate_ok=False,
       doc="if b# (or !b#; p0.c / !p0.c with predication)"),
    _i(Opcode.IFC, F, DYN_FLOW.format(n=3), 41, False, [S, S], ["scalar", "scalar"], NONE,
       saturate_ok=False, compares=True, doc="if s0 <comp> s1"),
    _i(Opcode.ELSE, F, VS_FLOW.format(n=1), 42, False, [], [], NONE, saturate_ok=False,
       doc="else branch of if"),
    _i(Opcode.ENDIF, F, VS_FLOW.format(n=1), 43, False, [], [], NONE, saturate_ok=False,
       doc="end of if"),
    _i(Opcode.REP, F, VS_FLOW.format(n=3), 38, False, [Role.INT], [""], NONE, saturate_ok=False,
       doc="repeat i#.x times"),
    _i(Opcode.ENDREP, F, VS_FLOW.format(n=2), 39, False, [], [], NONE, saturate_ok=False,
       doc="end of rep"),
    _i(Opcode.LOOP, F, "vs20-vs30=3 ps30=3", 27, False, [Role.LOOP, Role.INT], ["", ""], NONE,
       saturate_ok=False, doc="aL = i#.y; repeat i#.x times; aL += i#.z"),
    _i(Opcode.ENDLOOP, F, "vs20-vs30=2 ps30=2", 29, False, [], [], NONE, saturate_ok=False,
       doc="end of loop"),
    _i(Opcode.BREAK, F, DYN_FLOW.format(n=1), 44, False, [], [], NONE, saturate_ok=False,
       doc="leave the innermost rep/loop"),
    _i(Opcode.BREAKC, F, DYN_FLOW.format(n=3), 45, False, [S, S], ["scalar", "scalar"], NONE,
       saturate_ok=False, compares=True, doc="leave the innermost rep/loop if s0 <comp> s1"),
    _i(Opcode.BREAKP, F, DYN_FLOW.format(n=3), 96, False, [Role.PREDICATE], [""], NONE,
       saturate_ok=False, doc="leave the innermost rep/loop if p0.c (or !p0.c)"),
    _i(Opcode.CALL, F, VS_FLOW.format(n=2), 25, False, [Role.LABEL], [""], NONE,
       saturate_ok=False, doc="call subroutine l#"),
    _i(Opcode.CALLNZ, F, VS_FLOW.format(n=3), 26, False, [Role.LABEL, Role.BOOL], ["", ""], NONE,
       saturate_ok=False, doc="call subroutine l# if b# (or !b#; p0.c / !p0.c with predication)"),
    _i(Opcode.LABEL, F, VS_FLOW.format(n=0), 30, False, [Role.LABEL], [""], NONE,
       saturate_ok=False, doc="start of subroutine l#"),
    _i(Opcode.RET, F, VS_FLOW.format(n=1), 28, False, [], [], NONE, saturate_ok=False,
       doc="end of main program or subroutine"),
    _i(Opcode.PHASE, F, "ps14=0", 0xFFFD, False, [], [], NONE, saturate_ok=False,
       doc="ps_1_4: end of phase 1, start of phase 2"),
]

INSTRUCTIONS: dict[Opcode, InstructionInfo] = {info.opcode: info for info in _TABLE}
assert set(INSTRUCTIONS) == set(Opcode), "every opcode needs a table row"

MACROS = frozenset(op for op, info in INSTRUCTIONS.items() if info.matrix_rows)
# if_comp (IFC) and 'if p0' also close with endif; IFC is left out here because
# validate/flow.py inverts this map (one opener per closer) — the SM3 validator adds it.
FLOW_OPENERS = {Opcode.IF: Opcode.ENDIF, Opcode.REP: Opcode.ENDREP, Opcode.LOOP: Opcode.ENDLOOP}
TEXTURE_LOOKUPS = frozenset(op for op, info in INSTRUCTIONS.items()
                            if info.lookup is not Lookup.NONE)

# The comparison instructions are written <stem>_<comparison> (if_gt, break_le, setp_ne).
COMPARISON_STEMS = {Opcode.IFC: "if", Opcode.BREAKC: "break", Opcode.SETP: "setp"}

# Token numbers of the statements that are not instructions (D3DSHADER_INSTRUCTION_OPCODE_TYPE:
# D3DSIO_DCL, D3DSIO_DEF, D3DSIO_DEFI, D3DSIO_DEFB, D3DSIO_COMMENT, D3DSIO_END); the keys are
# the mnemonics (ir.DefinitionKind's values for the definitions).
STATEMENT_TOKENS = {"dcl": 31, "def": 81, "defi": 48, "defb": 47, "comment": 0xFFFE,
                    "end": 0xFFFF}


def opcode_for_token(token: int, profile: str, controls: int = 0) -> Opcode | None:
    """The instruction a D3DSIO number (with its control bits) means in ``profile``: token 66
    is tex in ps_1_1-1_3 and texld/texldp/texldb from ps_1_4 on, 64 texcoord or texcrd.
    None where the profile has no such instruction."""
    for op, info in INSTRUCTIONS.items():
        if info.token == token and info.available(profile) and (
                info.token_controls == controls or info.compares or
                info.opcode not in TEXTURE_LOOKUPS):
            return op
    return None


def components_read(info: InstructionInfo, src_index: int, dst_mask_components: Iterable[int],
                    coord_count: int = 2) -> tuple[int, ...]:
    """Result-side components of source ``src_index`` that the instruction consumes.

    These are positions *before* the swizzle is applied: callers map them through the
    source swizzle to find which register components are read.  ``coord_count`` is the
    sampler's coordinate count for texture lookups (2 for 2D, 3 for cube/volume).
    """
    spec = info.reads[src_index]
    if spec == "mask":
        return tuple(dst_mask_components)
    if spec == "scalar":
        return (3,)  # the last swizzle component (equal to all of them for a replicate)
    if spec == "coord":
        comps = tuple(range(coord_count))
        if info.lookup in (Lookup.PROJECTED, Lookup.BIASED, Lookup.LOD) and src_index == 0:
            # w: divisor, LOD bias or LOD
            comps = comps + (3,)
        return comps
    if info.opcode is Opcode.NRM:
        return tuple(sorted(set((0, 1, 2)) | set(dst_mask_components)))
    return tuple("xyzw".index(ch) for ch in spec)


@lru_cache(maxsize=4096)  # a pure function of small values, asked for every source checked
def swizzled_reads(opcode: Opcode, src_index: int, mask_bits: int,
                   swizzle: tuple[int, ...], coord_count: int = 2) -> tuple[int, ...]:
    """Register components source ``src_index`` reads, sorted: ``components_read`` of the
    destination mask ``mask_bits`` (bit i: component i) taken through the source's swizzle
    (its four components)."""
    mask = tuple(c for c in range(4) if mask_bits >> c & 1)
    positions = components_read(INSTRUCTIONS[opcode], src_index, mask, coord_count)
    return tuple(sorted({swizzle[p] for p in positions}))


def undefined_after(ins: Any) -> tuple[tuple[Any, int], ...]:
    """(register, component) pairs ``ins`` leaves undefined, beyond what it writes: the
    ``clobbers_srcs`` registers whole, and ``undefined_dst`` components outside its mask.
    ``ins`` is an ``Instruction`` and the registers ``Register``s (``nodes`` imports this
    module, so they are not named here)."""
    info = INSTRUCTIONS[ins.opcode]
    if not info.clobbers_srcs and not info.undefined_dst:
        return ()  # nearly every instruction (the validator asks for each)
    out = [(ins.srcs[i].register, c) for i in info.clobbers_srcs if i < len(ins.srcs)
           for c in range(4)]
    if ins.dst is not None:
        out += [(ins.dst.register, "xyzw".index(ch)) for ch in info.undefined_dst
                if "xyzw".index(ch) not in ins.dst.mask.components]
    return tuple(out)
