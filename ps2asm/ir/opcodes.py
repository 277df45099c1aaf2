"""The instruction table: the one source of instruction facts.

The validator (operand roles, slots, masks, modifiers), the interpreter (which kernel, which
components a source feeds, which results need no rounding), the folder and the range facts
(what folds, what is left undefined), the GLSL emitter and ``ps2asm ops`` all read this
table; nothing else keeps a second copy.  Facts come from ``sm2-reference.md`` §5–§6 (slot
counts from the D3D9 instruction tables).

The semantics of each kind (interpreter kernels, GLSL rules, range transfer, exact replay,
program strategies) are registries keyed by opcode elsewhere; ``tests/ir/test_registries.py``
checks that each covers every opcode this table says it must.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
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
    BOOL = "bool"
    INT = "int"
    LABEL = "label"
    LOOP = "loop"  # the aL operand of loop
    KILL = "kill"  # texkill's operand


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


class Trait(StrEnum):
    """Yes/no facts about an instruction (a small frozen set per row)."""

    SMALL_INTEGER_RESULT = "small_integer_result"  # every result is -1, 0 or 1 (slt, sge, sgn)
    NO_FOLD = "no_fold"  # never replaced by ``mov d, c#`` (a0 rounding, undefined components)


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

    @property
    def mnemonic(self) -> str:
        return self.opcode.value

    def available(self, profile) -> bool:
        return self.slots(profile) is not None

    def slots(self, profile) -> int | None:
        """Slot cost in ``profile``; None where the profile lacks the instruction."""
        return dict(self.profile_slots).get(str(profile))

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


PROFILES = ("vs_2_0", "ps_2_0")  # the profiles the table has columns for


def _i(opcode, kind, vs, ps, dst, roles, reads, result, traits=(), **kw) -> InstructionInfo:
    slots = tuple((name, n) for name, n in zip(PROFILES, (vs, ps)) if n is not None)
    return InstructionInfo(opcode, kind, slots, dst, tuple(roles), tuple(reads), result,
                           traits=frozenset(traits), **kw)


A, T, F = Kind.ARITHMETIC, Kind.TEXTURE, Kind.FLOW
V, S = Role.VALUE, Role.SCALAR
VEC, REP, SPEC, NONE = Result.VECTOR, Result.REPLICATE, Result.SPECIAL, Result.NONE
SMALL_INT = Trait.SMALL_INTEGER_RESULT

_TABLE = [
    _i(Opcode.NOP, A, 1, 1, False, [], [], NONE, doc="no operation (costs a slot)"),
    _i(Opcode.MOV, A, 1, 1, True, [V], ["mask"], VEC, selects=(0,), doc="d = s"),
    _i(Opcode.MOVA, A, 1, None, True, [V], ["mask"], VEC, saturate_ok=False,
       traits=[Trait.NO_FOLD], doc="a0.c = round-to-nearest(s.c)"),
    _i(Opcode.ADD, A, 1, 1, True, [V, V], ["mask", "mask"], VEC, doc="d = s0 + s1"),
    _i(Opcode.SUB, A, 1, 1, True, [V, V], ["mask", "mask"], VEC, doc="d = s0 - s1"),
    _i(Opcode.MUL, A, 1, 1, True, [V, V], ["mask", "mask"], VEC, doc="d = s0 * s1"),
    _i(Opcode.MAD, A, 1, 1, True, [V, V, V], ["mask"] * 3, VEC, doc="d = s0 * s1 + s2"),
    _i(Opcode.ABS, A, 1, 1, True, [V], ["mask"], VEC, selects=(0,), doc="d = |s|"),
    _i(Opcode.DP3, A, 1, 1, True, [V, V], ["xyz", "xyz"], REP, doc="d = s0.xyz . s1.xyz"),
    _i(Opcode.DP4, A, 1, 1, True, [V, V], ["xyzw", "xyzw"], REP, doc="d = s0 . s1"),
    _i(Opcode.DP2ADD, A, None, 2, True, [V, V, S], ["xy", "xy", "scalar"], REP,
       doc="d = s0.x*s1.x + s0.y*s1.y + s2"),
    _i(Opcode.MIN, A, 1, 1, True, [V, V], ["mask", "mask"], VEC, selects=(0, 1),
       doc="d = s0 < s1 ? s0 : s1"),
    _i(Opcode.MAX, A, 1, 1, True, [V, V], ["mask", "mask"], VEC, selects=(0, 1),
       doc="d = s0 >= s1 ? s0 : s1"),
    _i(Opcode.SLT, A, 1, None, True, [V, V], ["mask", "mask"], VEC, traits=[SMALL_INT],
       doc="d = s0 < s1 ? 1 : 0"),
    _i(Opcode.SGE, A, 1, None, True, [V, V], ["mask", "mask"], VEC, traits=[SMALL_INT],
       doc="d = s0 >= s1 ? 1 : 0"),
    _i(Opcode.SGN, A, 3, None, True, [V, Role.SCRATCH, Role.SCRATCH], ["mask", "", ""], VEC,
       clobbers_srcs=(1, 2), traits=[SMALL_INT, Trait.NO_FOLD],
       doc="d = sign(s0); s1, s2 are scratch temporaries"),
    _i(Opcode.CMP, A, None, 1, True, [V, V, V], ["mask"] * 3, VEC, selects=(1, 2),
       doc="d = s0 >= 0 ? s1 : s2"),
    _i(Opcode.FRC, A, 1, 1, True, [V], ["mask"], VEC, saturate_ok=False, doc="d = s - floor(s)"),
    _i(Opcode.LRP, A, 2, 2, True, [V, V, V], ["mask"] * 3, VEC, doc="d = s2 + s0 * (s1 - s2)"),
    _i(Opcode.RCP, A, 1, 1, True, [S], ["scalar"], REP, doc="d = 1 / s"),
    _i(Opcode.RSQ, A, 1, 1, True, [S], ["scalar"], REP, doc="d = 1 / sqrt(|s|)"),
    _i(Opcode.EXP, A, 1, 1, True, [S], ["scalar"], REP, doc="d = 2^s"),
    _i(Opcode.EXPP, A, 1, None, True, [S], ["scalar"], REP, doc="d = 2^s, 10-bit precision"),
    _i(Opcode.LOG, A, 1, 1, True, [S], ["scalar"], REP, doc="d = log2(|s|)"),
    _i(Opcode.LOGP, A, 1, None, True, [S], ["scalar"], REP, doc="d = log2(|s|), 10-bit precision"),
    _i(Opcode.POW, A, 3, 3, True, [S, S], ["scalar", "scalar"], REP, dst_temp_only=True,
       dst_not_src=(1,), doc="d = |s0|^s1"),
    _i(Opcode.NRM, A, 3, 3, True, [V], ["xyz"], SPEC, dst_temp_only=True, dst_not_src=(0,),
       doc="d = s / |s.xyz| (all four components scaled)"),
    _i(Opcode.CRS, A, 2, 2, True, [V, V], ["xyz", "xyz"], SPEC, no_swizzle=(0, 1),
       dst_temp_only=True, dst_masks=("x", "y", "z", "xy", "xz", "yz", "xyz"), dst_not_src=(0, 1),
       doc="d.xyz = s0 x s1"),
    _i(Opcode.DST, A, 1, None, True, [V, V], ["yz", "yw"], SPEC,
       doc="d = (1, s0.y*s1.y, s0.z, s1.w)"),
    _i(Opcode.LIT, A, 3, None, True, [V], ["xyw"], SPEC,
       doc=f"d = (1, max(s.x, 0), s.x > 0 and s.y > 0 ? s.y^p : 0, 1), p = s.w clamped to "
           f"+-{LIT_POWER_LIMIT}"),
    _i(Opcode.SINCOS, A, 8, 8, True, [S, Role.SINCOS_CONST, Role.SINCOS_CONST],
       ["scalar", "", ""], SPEC, saturate_ok=False, dst_temp_only=True,
       dst_masks=("x", "y", "xy"), undefined_dst="xyz", traits=[Trait.NO_FOLD],
       doc="d.x = cos(s0), d.y = sin(s0)"),
    _i(Opcode.M4X4, A, 4, 4, True, [V, Role.MATRIX], ["xyzw", "xyzw"], SPEC,
       dst_masks=("xyzw", "xyz"), dst_not_src=(0,), matrix_rows=4, matrix_width=4,
       doc="d.c = dp4(s0, s1[c])"),
    _i(Opcode.M4X3, A, 3, 3, True, [V, Role.MATRIX], ["xyzw", "xyzw"], SPEC, dst_masks=("xyz",),
       dst_not_src=(0,), matrix_rows=3, matrix_width=4, doc="d.xyz = dp4(s0, s1[c])"),
    _i(Opcode.M3X4, A, 4, 4, True, [V, Role.MATRIX], ["xyz", "xyz"], SPEC,
       dst_masks=("xyzw", "xyz"), dst_not_src=(0,), matrix_rows=4, matrix_width=3,
       doc="d.c = dp3(s0, s1[c])"),
    _i(Opcode.M3X3, A, 3, 3, True, [V, Role.MATRIX], ["xyz", "xyz"], SPEC, dst_masks=("xyz",),
       dst_not_src=(0,), matrix_rows=3, matrix_width=3, doc="d.xyz = dp3(s0, s1[c])"),
    _i(Opcode.M3X2, A, 2, 2, True, [V, Role.MATRIX], ["xyz", "xyz"], SPEC, dst_masks=("xy",),
       dst_not_src=(0,), matrix_rows=2, matrix_width=3, doc="d.xy = dp3(s0, s1[c])"),
    _i(Opcode.TEXLD, T, None, 1, True, [Role.COORD, Role.SAMPLER], ["coord", ""], SPEC,
       lookup=Lookup.PLAIN, saturate_ok=False, dst_temp_only=True, dst_masks=("xyzw",),
       doc="d = sample(s1, s0)"),
    _i(Opcode.TEXLDP, T, None, 1, True, [Role.COORD, Role.SAMPLER], ["coord", ""], SPEC,
       lookup=Lookup.PROJECTED, saturate_ok=False, dst_temp_only=True, dst_masks=("xyzw",),
       doc="d = sample(s1, s0 / s0.w)"),
    _i(Opcode.TEXLDB, T, None, 1, True, [Role.COORD, Role.SAMPLER], ["coord", ""], SPEC,
       lookup=Lookup.BIASED, saturate_ok=False, dst_temp_only=True, dst_masks=("xyzw",),
       doc="d = sample(s1, s0) with LOD bias s0.w"),
    _i(Opcode.TEXKILL, T, None, 1, False, [Role.KILL], ["xyzw"], NONE, saturate_ok=False,
       doc="discard the pixel if any component < 0"),
    _i(Opcode.IF, F, 3, None, False, [Role.BOOL], [""], NONE, saturate_ok=False,
       doc="if b# (or !b#)"),
    _i(Opcode.ELSE, F, 1, None, False, [], [], NONE, saturate_ok=False, doc="else branch of if"),
    _i(Opcode.ENDIF, F, 1, None, False, [], [], NONE, saturate_ok=False, doc="end of if"),
    _i(Opcode.REP, F, 3, None, False, [Role.INT], [""], NONE, saturate_ok=False,
       doc="repeat i#.x times"),
    _i(Opcode.ENDREP, F, 2, None, False, [], [], NONE, saturate_ok=False, doc="end of rep"),
    _i(Opcode.LOOP, F, 3, None, False, [Role.LOOP, Role.INT], ["", ""], NONE, saturate_ok=False,
       doc="aL = i#.y; repeat i#.x times; aL += i#.z"),
    _i(Opcode.ENDLOOP, F, 2, None, False, [], [], NONE, saturate_ok=False,
       doc="end of loop"),
    _i(Opcode.CALL, F, 2, None, False, [Role.LABEL], [""], NONE, saturate_ok=False,
       doc="call subroutine l#"),
    _i(Opcode.CALLNZ, F, 3, None, False, [Role.LABEL, Role.BOOL], ["", ""], NONE,
       saturate_ok=False, doc="call subroutine l# if b# (or !b#)"),
    _i(Opcode.LABEL, F, 0, None, False, [Role.LABEL], [""], NONE, saturate_ok=False,
       doc="start of subroutine l#"),
    _i(Opcode.RET, F, 1, None, False, [], [], NONE, saturate_ok=False,
       doc="end of main program or subroutine"),
]

INSTRUCTIONS: dict[Opcode, InstructionInfo] = {info.opcode: info for info in _TABLE}
assert set(INSTRUCTIONS) == set(Opcode), "every opcode needs a table row"

MACROS = frozenset(op for op, info in INSTRUCTIONS.items() if info.matrix_rows)
FLOW_OPENERS = {Opcode.IF: Opcode.ENDIF, Opcode.REP: Opcode.ENDREP, Opcode.LOOP: Opcode.ENDLOOP}
TEXTURE_LOOKUPS = frozenset(op for op, info in INSTRUCTIONS.items()
                            if info.lookup is not Lookup.NONE)

# Instructions that only the other profile's generations have: the parser knows them so
# that it can say "not in shader model 2.0" rather than "syntax error".
FOREIGN_MNEMONICS = frozenset({
    "tex", "texcoord", "texcrd", "texbem", "texbeml", "texreg2ar", "texreg2gb", "texreg2rgb",
    "texm3x2pad", "texm3x2tex", "texm3x3pad", "texm3x3tex", "texm3x3spec", "texm3x3vspec",
    "texm3x3", "texm3x2depth", "texdp3", "texdp3tex", "texdepth", "bem", "cnd", "phase",
    "texldl", "texldd", "dsx", "dsy", "setp", "break", "breakc", "breakp", "ifc", "if_gt",
    "if_lt", "if_ge", "if_le", "if_eq", "if_ne", "break_gt", "break_lt", "break_ge",
    "break_le", "break_eq", "break_ne",
})


def components_read(info: InstructionInfo, src_index: int, dst_mask_components,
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
        if info.lookup in (Lookup.PROJECTED, Lookup.BIASED):  # w: divisor or LOD bias
            comps = comps + (3,)
        return comps
    if info.opcode is Opcode.NRM:
        return tuple(sorted(set((0, 1, 2)) | set(dst_mask_components)))
    return tuple("xyzw".index(ch) for ch in spec)


def undefined_after(ins: Any) -> tuple[tuple[Any, int], ...]:
    """(register, component) pairs ``ins`` leaves undefined, beyond what it writes: the
    ``clobbers_srcs`` registers whole, and ``undefined_dst`` components outside its mask.
    ``ins`` is an ``Instruction`` and the registers ``Register``s (``nodes`` imports this
    module, so they are not named here)."""
    info = INSTRUCTIONS[ins.opcode]
    out = [(ins.srcs[i].register, c) for i in info.clobbers_srcs if i < len(ins.srcs)
           for c in range(4)]
    if ins.dst is not None:
        out += [(ins.dst.register, "xyzw".index(ch)) for ch in info.undefined_dst
                if "xyzw".index(ch) not in ins.dst.mask.components]
    return tuple(out)
