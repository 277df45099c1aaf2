"""What a program touches, and the GLSL name of every DX9 register (the naming table).

The emitter declares only what this scan finds: constants read (def'd ones are baked into
the code, not declared), samplers actually sampled, inputs actually read, outputs written.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..ir import (
    INSTRUCTIONS,
    REGISTER_COUNTS,
    Opcode,
    Profile,
    Program,
    Register,
    RegisterFiles,
    Roles,
    SamplerType,
    Usage,
    swizzled_reads,
)

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook
# A relatively addressed constant file is declared as long as the profile's (any index can be
# reached through a0/aL).
CONSTANT_FILE_SIZE = {str(p): n[R.CONST] for p, n in REGISTER_COUNTS.items()}
# vs_3_0's vertex samplers take texture units / bindings 16-19, after the 16 pixel ones
VERTEX_SAMPLER_BASE = 16
INT_BOOL_FILE_SIZE = REGISTER_COUNTS[Profile.VS_2_0][R.CONST_INT]


@dataclass
class Resources:
    temps: set[int] = field(default_factory=set)
    inputs: dict[Register, set[int]] = field(default_factory=dict)  # register -> components
    constants: set[int] = field(default_factory=set)  # c# read directly
    relative: bool = False
    ints: set[int] = field(default_factory=set)
    bools: set[int] = field(default_factory=set)
    samplers: dict[int, SamplerType] = field(default_factory=dict)
    outputs: dict[Register, set[int]] = field(default_factory=dict)
    uses_a0: bool = False
    uses_aL: bool = False
    uses_p0: bool = False  # the predicate register (setp, (p0) writes, if/callnz/breakp p0)
    uses_position: bool = False  # ps_3_0 vPos
    uses_face: bool = False  # ps_3_0 vFace
    relative_inputs: bool = False  # v[aL + n] (ps_3_0) / v[a0.x + n] (vs_3_0)
    relative_outputs: bool = False  # vs_3_0 o[a0.x + n]
    derivatives: bool = False  # dsx/dsy, or a lookup whose LOD comes from the quad
    # ps_1_1-1_3: the t# registers texture instructions write (sm1.extend_resources)
    texture_registers: set[int] = field(default_factory=set)
    # (texture stage, 'bump_matrix' | 'luminance'): texture-stage state the code reads
    stage_state: set[tuple[int, str]] = field(default_factory=set)


def scan(program: Program, sampler_types: dict[int, SamplerType]) -> Resources:
    res = Resources()
    profile = program.profile
    for ins in program.instructions:
        info = INSTRUCTIONS[ins.opcode]
        mask_bits = ins.dst.mask.bits if ins.dst is not None else 0b1111
        if ins.predicate is not None:
            res.uses_p0 = True
        if ins.dst is not None:
            reg = ins.dst.register
            if ins.dst.relative is not None:
                res.relative_outputs = True
                _note_address(res, ins.dst.relative.register)
            if reg.file is R.TEMP:
                res.temps.add(reg.index)
            elif reg.file is R.ADDR:
                res.uses_a0 = True
            elif reg.file is R.PREDICATE:
                res.uses_p0 = True
            elif reg.file.is_output and ins.dst.relative is None:
                res.outputs.setdefault(reg, set()).update(ins.dst.mask.components)
        if ins.opcode in DERIVATIVE_OPCODES:
            res.derivatives = True
        roles = info.roles_in(profile)
        for i, (src, role) in enumerate(zip(ins.srcs, roles)):
            reg = src.register
            if role is Roles.SAMPLER:
                res.samplers[reg.index] = sampler_types.get(reg.index, SamplerType.TWO_D)
                continue
            if role in _UNREAD_ROLES:
                continue  # sincos constants and sgn scratch registers are never read
            if role is Roles.LOOP:
                res.uses_aL = True
                continue
            if src.relative is not None:
                _note_address(res, src.relative.register)
                if reg.file is R.INPUT:
                    res.relative_inputs = True
            rows = info.matrix_rows if role is Roles.MATRIX else 1
            coord_count = 2
            if role is Roles.COORD and len(ins.srcs) > 1:  # ps_1_4 texld has no sampler
                coord_count = sampler_types.get(ins.srcs[1].register.index,
                                                SamplerType.TWO_D).coordinate_count
            comps = set(swizzled_reads(ins.opcode, i, mask_bits, src.swizzle.components,
                                       coord_count))
            if role in _VALUE_ROLES and not comps:
                comps = {0, 1, 2, 3}
            for k in range(rows):
                _note_read(res, reg if k == 0 else Register(reg.file, reg.index + k),
                           src.relative is not None, comps)
    return res


# instructions whose value depends on the neighbours in the 2x2 quad: GLSL needs dFdx/dFdy or
# an implicit-LOD lookup in a fragment shader for them (ES 1.00 has neither without extensions)
DERIVATIVE_OPCODES = frozenset({Opcode.DSX, Opcode.DSY})
# sincos constants and sgn scratch registers are never read; labels are no registers
_UNREAD_ROLES = frozenset({Roles.LABEL, Roles.SINCOS_CONST, Roles.SCRATCH})
_VALUE_ROLES = frozenset({Roles.MATRIX, Roles.COORD, Roles.KILL, Roles.VALUE, Roles.SCALAR})


def _note_address(res: Resources, reg: Register) -> None:
    if reg.file is R.LOOP:
        res.uses_aL = True
    else:
        res.uses_a0 = True


def _note_read(res: Resources, reg: Register, relative: bool, comps: set[int]) -> None:
    f = reg.file
    if f is R.TEMP:
        res.temps.add(reg.index)
    elif f is R.CONST:
        if relative:
            res.relative = True
        else:
            res.constants.add(reg.index)
    elif f is R.CONST_INT:
        res.ints.add(reg.index)
    elif f is R.CONST_BOOL:
        res.bools.add(reg.index)
    elif f in (R.INPUT, R.TEXCOORD):
        if not relative:
            res.inputs.setdefault(reg, set()).update(comps)
    elif f is R.PREDICATE:
        res.uses_p0 = True
    elif f is R.POSITION_IN:
        res.uses_position = True
    elif f is R.FACE_IN:
        res.uses_face = True


# --- the naming table -----------------------------------------------------------------------

def stage_prefix(profile: Profile | str) -> str:
    return "vs" if Profile(str(profile)).is_vertex else "ps"


def constant_array_name(profile: Profile | str, file: str) -> str:
    return f"{stage_prefix(profile)}_{file}"


def sampler_name(index: int, vertex: bool = False) -> str:
    """``ps_s#``; vs_3_0's vertex samplers (D3DVERTEXTEXTURESAMPLER0-3) are ``vs_s#``."""
    return f"{'vs' if vertex else 'ps'}_s{index}"


# SM3 links vs outputs to ps inputs by usage, not register: the GLSL name and location come
# from (usage, index).  texcoord and colour keep SM2's names (v_t#, v_d#) and locations.
def semantic_name(usage: Usage | None, index: int) -> str:
    if usage is None or usage is Usage.TEXCOORD:
        return f"v_t{index}"
    if usage is Usage.COLOR:
        return f"v_d{index}"
    return f"v_{usage.value}{index}"


# glsl450 locations of the other usages: after SM2's 0-10 (t0-t7, colours 8-9, fog 10),
# (first location, how many indices) per usage
_SEMANTIC_LOCATIONS = {
    Usage.FOG: (10, 1), Usage.POSITION: (11, 2), Usage.NORMAL: (13, 2),
    Usage.TANGENT: (15, 1), Usage.BINORMAL: (16, 1), Usage.BLENDWEIGHT: (17, 1),
    Usage.BLENDINDICES: (18, 1), Usage.PSIZE: (19, 1), Usage.DEPTH: (20, 1),
    Usage.SAMPLE: (21, 1), Usage.TESSFACTOR: (22, 1), Usage.POSITIONT: (23, 1),
}


def semantic_location(usage: Usage | None, index: int) -> int | None:
    """The location of a usage-declared varying (None: no room for that index)."""
    if usage is None or usage is Usage.TEXCOORD:
        return index if index < 8 else (24 + index - 8 if index < 16 else None)
    if usage is Usage.COLOR:
        return 8 + index if index < 2 else None
    first, count = _SEMANTIC_LOCATIONS[usage]
    return first + index if index < count else None


def varying_name(reg: Register) -> str:
    """The name both stages use for one link: vs oT#/oD#/oFog and ps t#/v#."""
    f = reg.file
    if f in (R.TEXCOORD, R.TEXCOORD_OUT):
        return f"v_t{reg.index}"
    if f is R.COLOR_OUT:
        return f"v_d{reg.index}"
    if f is R.FOG_OUT:
        return "v_fog"
    raise ValueError(f"{reg} is no varying")


def varying_location(reg: Register) -> int:
    """Locations for targets that need them: t# at #, colours at 8 + #, fog at 10."""
    f = reg.file
    if f in (R.TEXCOORD, R.TEXCOORD_OUT):
        return reg.index
    if f in (R.COLOR_OUT, R.INPUT):
        return 8 + reg.index
    return 10


def register_variable(reg: Register) -> str:
    """The GLSL global that holds a writable register while main runs."""
    f = reg.file
    if f is R.TEMP:
        return f"r{reg.index}"
    if f is R.ADDR:
        return "a0"
    if f is R.PREDICATE:
        return "p0"
    if f is R.OUTPUT:
        return f"o_o{reg.index}"
    if f is R.TEXCOORD:
        return f"t{reg.index}"  # ps_1_1-1_3: the register a texture instruction writes
    names = {R.POSITION_OUT: "o_Pos", R.FOG_OUT: "o_Fog",
             R.POINT_SIZE_OUT: "o_Pts", R.DEPTH_OUT: "o_Depth"}
    if f in names:
        return names[f]
    prefix = {R.COLOR_OUT: "o_D", R.TEXCOORD_OUT: "o_T",
              R.RENDER_TARGET: "o_C"}[f]
    return f"{prefix}{reg.index}"


def input_name(profile: Profile | str, reg: Register, usage: Usage | None = None,
               usage_index: int = 0) -> str:
    prof = Profile(str(profile))
    if prof.is_vertex:
        return f"vs_v{reg.index}"
    if prof.major == 3:
        return semantic_name(usage, usage_index)
    if reg.file is R.INPUT:
        return f"v_d{reg.index}"  # ps v0/v1 are the vs colour outputs oD0/oD1
    return varying_name(reg)
