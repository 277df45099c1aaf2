"""Register-file sizes per profile, and the bytecode's register-type numbers: the one copy of
these facts, read by the validator, the interpreter, the passes and the GLSL emitter.

Sizes are from the "Registers - <profile>" pages of the D3D9 assembly reference
(learn.microsoft.com/windows/win32/direct3dhlsl/dx9-graphics-reference-asm-vs-registers-vs-1-1
… -ps-registers-ps-3-0; the SM2 ones also in sm2-reference.md §2.1, §3.1, §7).  For vs_2_x and
ps_2_x the temporaries are the caps minimum (12); a device or fxc preset may have more
(``profiles.Caps2x.temps``), and p0 exists only where the caps give predication.
"""
from __future__ import annotations

from .nodes import Profile, RegisterFile

R = RegisterFile
P = Profile

_PS_1_X = {R.TEMP: 2, R.INPUT: 2, R.CONST: 8, R.TEXCOORD: 4}
_VS_2 = {
    # c#: MaxVertexShaderConst is at least 256; 256 is what every vs_2_0 device offers.
    R.TEMP: 12, R.INPUT: 16, R.CONST: 256, R.ADDR: 1, R.CONST_BOOL: 16, R.CONST_INT: 16,
    R.LOOP: 1, R.LABEL: 16, R.POSITION_OUT: 1, R.COLOR_OUT: 2, R.TEXCOORD_OUT: 8,
    R.FOG_OUT: 1, R.POINT_SIZE_OUT: 1,
}
_PS_2 = {R.TEMP: 12, R.INPUT: 2, R.CONST: 32, R.TEXCOORD: 8, R.SAMPLER: 16,
         R.RENDER_TARGET: 4, R.DEPTH_OUT: 1}

# How many registers of each file the profile has (unnumbered registers count 1).
REGISTER_COUNTS: dict[Profile, dict[RegisterFile, int]] = {
    # c#: at least 96 (MaxVertexShaderConst); a0 has only .x in vs_1_1
    P.VS_1_1: {R.TEMP: 12, R.INPUT: 16, R.CONST: 96, R.ADDR: 1, R.POSITION_OUT: 1,
               R.COLOR_OUT: 2, R.TEXCOORD_OUT: 8, R.FOG_OUT: 1, R.POINT_SIZE_OUT: 1},
    P.VS_2_0: dict(_VS_2),
    P.VS_2_X: {**_VS_2, R.PREDICATE: 1},
    # vs_3_0: o0-o11 replace oPos/oD#/oT#/oFog/oPts; 4 vertex-texture samplers; 2048 labels
    P.VS_3_0: {R.TEMP: 32, R.INPUT: 16, R.CONST: 256, R.ADDR: 1, R.CONST_BOOL: 16,
               R.CONST_INT: 16, R.LOOP: 1, R.LABEL: 2048, R.PREDICATE: 1, R.SAMPLER: 4,
               R.OUTPUT: 12},
    P.PS_1_1: dict(_PS_1_X),
    P.PS_1_2: dict(_PS_1_X),
    P.PS_1_3: dict(_PS_1_X),
    # ps_1_4: six texture stages, r0-r5; v# are readable in phase 2 only
    P.PS_1_4: {R.TEMP: 6, R.INPUT: 2, R.CONST: 8, R.TEXCOORD: 6},
    P.PS_2_0: dict(_PS_2),
    P.PS_2_X: {**_PS_2, R.CONST_BOOL: 16, R.CONST_INT: 16, R.PREDICATE: 1, R.LABEL: 16},
    # ps_3_0: ten v# (dcl'd with usages), 224 c#, the misc registers vPos and vFace; no t#
    P.PS_3_0: {R.TEMP: 32, R.INPUT: 10, R.CONST: 224, R.CONST_BOOL: 16, R.CONST_INT: 16,
               R.PREDICATE: 1, R.SAMPLER: 16, R.LOOP: 1, R.LABEL: 2048, R.POSITION_IN: 1,
               R.FACE_IN: 1, R.RENDER_TARGET: 4, R.DEPTH_OUT: 1},
}


def register_count(profile: str, file: RegisterFile) -> int:
    """How many ``file`` registers ``profile`` has (0 if it has none)."""
    return REGISTER_COUNTS[Profile(str(profile))].get(file, 0)


# D3DSHADER_PARAM_REGISTER_TYPE (d3d9types.h): the register-type number each file is written
# with in bytecode, and the fixed register number of the unnumbered ones.  Two files share a
# number where the stages tell them apart: a0 and t# are both 3 (D3DSPR_ADDR in a vertex shader,
# D3DSPR_TEXTURE in a pixel shader), oT# and o# both 6 (D3DSPR_TEXCRDOUT, D3DSPR_OUTPUT).
REGISTER_TYPE: dict[RegisterFile, tuple[int, int | None]] = {
    R.TEMP: (0, None), R.INPUT: (1, None), R.CONST: (2, None), R.ADDR: (3, None),
    R.TEXCOORD: (3, None), R.POSITION_OUT: (4, 0), R.FOG_OUT: (4, 1),
    R.POINT_SIZE_OUT: (4, 2), R.COLOR_OUT: (5, None), R.TEXCOORD_OUT: (6, None),
    R.OUTPUT: (6, None), R.CONST_INT: (7, None), R.RENDER_TARGET: (8, None),
    R.DEPTH_OUT: (9, 0), R.SAMPLER: (10, None), R.CONST_BOOL: (14, None), R.LOOP: (15, 0),
    R.POSITION_IN: (17, 0), R.FACE_IN: (17, 1), R.LABEL: (18, None), R.PREDICATE: (19, None),
}
# c# above 2047 are written as D3DSPR_CONST2..4 (11-13) and _pp temporaries of some drivers
# as D3DSPR_TEMPFLOAT16 (16); assembly never names those, so no file has them.
