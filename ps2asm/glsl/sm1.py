"""Shader model 1 in the GLSL back end: what differs from SM2 above the single instruction.

* ps_1_x writes its colour in ``r0`` (there is no oC0): the emitter copies r0 to colour
  output 0 after the last instruction.
* ps_1_1-1_3 ``t#`` is two things: the texture coordinate set # (the varying ``v_t#``, read
  only by the texture instructions of stage #, and by texkill) and the register that stage's
  texture instruction writes (the global ``t#``, read by arithmetic and by later stages).
  In ps_1_4 t# is the coordinate only (texld / texcrd read it) and results go to r#.
* ``v0``/``v1`` are colours: clamped to [0, 1] when read (ps_1_x "Registers").
* Texture-stage state (D3DTSS_BUMPENVMAT00..11, D3DTSS_BUMPENVLSCALE / LOFFSET,
  D3DTTFF_PROJECTED) is not a shader constant: uniforms ``ps_bumpenv#`` (vec4 m00, m01,
  m10, m11), ``ps_luminance#`` (vec2 scale, offset) and ``ps_projected#`` (float, 1.0 where
  ps_1_1-1_3 tex / texbem divide the coordinate by its w) for each stage # that uses them,
  listed in the interface (``Interface.stage_state``).
* Co-issued pairs (``+``): both halves read their sources before either writes, the rule
  Wine's ``cnd_test`` coissue case shows (docs/shader-models.md): where the second half reads
  a register the first writes, the emitter snapshots it before the first half.
* The source modifiers and result shifts are spelled by ``apply_modifier`` and
  ``shift_scale``; ``operands.InstructionContext`` applies them to every source and write.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..diagnostics import UsageError
from ..ir import (
    INSTRUCTIONS,
    Instruction,
    Kind,
    Opcode,
    Profile,
    Program,
    Register,
    RegisterFile,
    SamplerType,
)
from ..ir.nodes import SourceModifier
from .resources import Resources

P = Profile
PIXEL_SM1 = frozenset({P.PS_1_1, P.PS_1_2, P.PS_1_3, P.PS_1_4})
SM1 = PIXEL_SM1 | {P.VS_1_1}
# the models whose texture instructions write t# (ps_1_4 writes r#)
TEXTURE_REGISTER_MODELS = frozenset({P.PS_1_1, P.PS_1_2, P.PS_1_3})

# ps_1_1-1_3 texture instructions that read texture coordinate set m of their stage m
# (texreg2* read only the earlier stage's register, texkill its own operand's set)
_READS_OWN_COORDINATE = frozenset({
    Opcode.TEX, Opcode.TEXCOORD, Opcode.TEXBEM, Opcode.TEXBEML, Opcode.TEXM3X2PAD,
    Opcode.TEXM3X2TEX, Opcode.TEXM3X2DEPTH, Opcode.TEXM3X3PAD, Opcode.TEXM3X3TEX,
    Opcode.TEXM3X3SPEC, Opcode.TEXM3X3VSPEC, Opcode.TEXM3X3, Opcode.TEXDP3, Opcode.TEXDP3TEX})
# ... and those that sample stage m's texture
SAMPLES_STAGE = frozenset({
    Opcode.TEX, Opcode.TEXBEM, Opcode.TEXBEML, Opcode.TEXREG2AR, Opcode.TEXREG2GB,
    Opcode.TEXREG2RGB, Opcode.TEXM3X2TEX, Opcode.TEXM3X3TEX, Opcode.TEXM3X3SPEC,
    Opcode.TEXM3X3VSPEC, Opcode.TEXDP3TEX, Opcode.TEXLD})
WRITES_DEPTH = frozenset({Opcode.TEXM3X2DEPTH, Opcode.TEXDEPTH})
USES_BUMP_MATRIX = frozenset({Opcode.TEXBEM, Opcode.TEXBEML, Opcode.BEM})
USES_PROJECTION = frozenset({Opcode.TEX, Opcode.TEXBEM, Opcode.TEXBEML})  # ps_1_1-1_3

COLOR_OUTPUT = Register(RegisterFile.RENDER_TARGET, 0)
DEPTH_OUTPUT = Register(RegisterFile.DEPTH_OUT, 0)


def is_pixel_sm1(profile: Profile | str) -> bool:
    return Profile(str(profile)) in PIXEL_SM1


def is_sm1(profile: Profile | str) -> bool:
    return Profile(str(profile)) in SM1


def writes_texture_registers(profile: Profile | str) -> bool:
    return Profile(str(profile)) in TEXTURE_REGISTER_MODELS


def bump_matrix_uniform(stage: int) -> str:
    return f"ps_bumpenv{stage}"


def luminance_uniform(stage: int) -> str:
    return f"ps_luminance{stage}"


def projected_uniform(stage: int) -> str:
    return f"ps_projected{stage}"


def stage_sampler_types(kinds: Mapping[int, str]) -> dict[int, SamplerType]:
    """{stage: '2d' | 'cube' | 'volume'} as sampler types; a UsageError names a bad one."""
    out = {}
    for stage, kind in kinds.items():
        try:
            out[int(stage)] = SamplerType(str(kind))
        except ValueError:
            raise UsageError("stage_samplers", f"stage {stage}: expected 2d, cube or volume, "
                             f"not {kind!r}") from None
    return out


def extend_resources(program: Program, res: Resources,
                     sampler_types: Mapping[int, SamplerType] | None = None) -> None:
    """Add what an SM1 pixel program touches beyond its operands (``resources.scan``): the
    colour output r0, the coordinate sets and samplers its texture stages use implicitly,
    the t# registers, the depth output and the texture-stage state."""
    profile = program.profile
    if not is_pixel_sm1(profile):
        return
    res.temps.add(0)
    res.outputs.setdefault(COLOR_OUTPUT, set()).update((0, 1, 2, 3))
    legacy = writes_texture_registers(profile)
    if legacy:
        # operand reads of t# are reads of the registers, not of the coordinate sets
        for reg in [r for r in res.inputs if r.file is RegisterFile.TEXCOORD]:
            del res.inputs[reg]
    for ins in program.instructions:
        op = ins.opcode
        if INSTRUCTIONS[op].kind is not Kind.TEXTURE and op is not Opcode.BEM:
            continue
        stage = ins.dst.register.index if ins.dst is not None else None
        if op is Opcode.TEXKILL:
            reg = ins.srcs[0].register
            if reg.file is RegisterFile.TEXCOORD:
                res.inputs.setdefault(reg, set()).update((0, 1, 2))
            elif reg.file is RegisterFile.TEMP:
                res.temps.add(reg.index)
            continue
        assert stage is not None  # every other texture instruction has a destination
        if legacy:
            res.texture_registers.add(stage)
            if op in _READS_OWN_COORDINATE:
                res.inputs.setdefault(Register(RegisterFile.TEXCOORD, stage),
                                      set()).update((0, 1, 2, 3))
            if op is Opcode.TEXM3X3VSPEC:  # the eye ray is in the w of all three sets
                for k in (stage - 2, stage - 1):
                    res.inputs.setdefault(Register(RegisterFile.TEXCOORD, k), set()).add(3)
            for src in ins.srcs:
                if src.register.file is RegisterFile.TEXCOORD:
                    res.texture_registers.add(src.register.index)
        if op in SAMPLES_STAGE:
            # no dcl in SM1: the kind the host names for the stage, else 2D
            res.samplers[stage] = (sampler_types or {}).get(stage, SamplerType.TWO_D)
        if op in WRITES_DEPTH:
            res.outputs.setdefault(DEPTH_OUTPUT, set()).add(0)
        if op in USES_BUMP_MATRIX:
            res.stage_state.add((stage, "bump_matrix"))
        if op is Opcode.TEXBEML:
            res.stage_state.add((stage, "luminance"))
        if legacy and op in USES_PROJECTION:
            res.stage_state.add((stage, "projected"))


# the modifiers that change a value (_dz / _dw divide coordinates, sm1_rules)
VALUE_MODIFIERS = frozenset({SourceModifier.BIAS, SourceModifier.SIGNED_SCALE,
                             SourceModifier.COMPLEMENT, SourceModifier.X2})


_NO_MODIFIER = SourceModifier.NONE


def apply_modifier(expr: str, modifier: SourceModifier) -> str:
    """A ps_1_x source modifier on a vec4 (or float) expression, before any negation
    ("Source Register Modifiers (ps_1_x)"): every form is exact in float32 for register
    values (a subtraction of 0.5 or 1 and a doubling), so the text needs no rounding."""
    if modifier is _NO_MODIFIER:  # every SM2/SM3 source (a module constant: no enum hook)
        return expr
    m = SourceModifier
    if modifier is m.BIAS:
        return f"({expr} - 0.5)"
    if modifier is m.SIGNED_SCALE:
        return f"(2.0 * ({expr} - 0.5))"
    if modifier is m.COMPLEMENT:
        return f"(1.0 - {expr})"
    if modifier is m.X2:
        return f"(2.0 * {expr})"
    if modifier is m.ABS:
        return f"abs({expr})"
    # _dz / _dw are projective divides of texld / texcrd coordinates (sm1_rules)
    return expr


def shift_scale(shift: int) -> str | None:
    """The factor of a result shift (_x2 _x4 _x8 _d2 _d4 _d8), None for none."""
    if not shift:
        return None
    return {1: "2.0", 2: "4.0", 3: "8.0", -1: "0.5", -2: "0.25", -3: "0.125"}[shift]


def constant_clamp_helper(limit: str) -> str:
    """``d3d_cclamp``: a ps_1_x constant clamped to [-limit, limit] as it is read (written
    out, not clamp(): a NaN stays NaN, as numpy's clip leaves it)."""
    return ("vec4 d3d_cclamp(vec4 c) {\n"
            f"    return vec4(c.x < -{limit} ? -{limit} : (c.x > {limit} ? {limit} : c.x),\n"
            f"                c.y < -{limit} ? -{limit} : (c.y > {limit} ? {limit} : c.y),\n"
            f"                c.z < -{limit} ? -{limit} : (c.z > {limit} ? {limit} : c.z),\n"
            f"                c.w < -{limit} ? -{limit} : (c.w > {limit} ? {limit} : c.w));\n"
            "}\n")


def coissue_snapshots(instructions: Sequence[Instruction]) -> dict[int, tuple[Register, ...]]:
    """For each co-issued second half (by position), the registers it reads that the first
    half writes: they must be read as they were before the pair."""
    out: dict[int, tuple[Register, ...]] = {}
    for k in range(1, len(instructions)):
        second, first = instructions[k], instructions[k - 1]
        if not second.coissue or first.dst is None:
            continue
        written = first.dst.register
        if any(src.register == written for src in second.srcs):
            out[k] = (written,)
    return out
