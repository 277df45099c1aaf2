"""Register-file sizes per profile (sm2-reference.md §2.1, §3.1, §7): the one copy of these
facts, read by the validator, the interpreter, the passes and the GLSL emitter."""
from __future__ import annotations

from .nodes import Profile, RegisterFile

R = RegisterFile

# How many registers of each file the profile has (unnumbered registers count 1).
REGISTER_COUNTS: dict[Profile, dict[RegisterFile, int]] = {
    Profile.PS_2_0: {
        R.TEMP: 12, R.INPUT: 2, R.CONST: 32, R.TEXCOORD: 8, R.SAMPLER: 16,
        R.RENDER_TARGET: 4, R.DEPTH_OUT: 1,
    },
    Profile.VS_2_0: {
        # c#: MaxVertexShaderConst is at least 256; 256 is what every vs_2_0 device offers.
        R.TEMP: 12, R.INPUT: 16, R.CONST: 256, R.ADDR: 1, R.CONST_BOOL: 16, R.CONST_INT: 16,
        R.LOOP: 1, R.LABEL: 16, R.POSITION_OUT: 1, R.COLOR_OUT: 2, R.TEXCOORD_OUT: 8,
        R.FOG_OUT: 1, R.POINT_SIZE_OUT: 1,
    },
}


def register_count(profile, file: RegisterFile) -> int:
    """How many ``file`` registers ``profile`` has (0 if it has none)."""
    return REGISTER_COUNTS[Profile(str(profile))].get(file, 0)
