"""Bit fields of Direct3D 9 shader bytecode: the one place their positions are written.

Sources (learn.microsoft.com, windows-hardware/drivers/display and d3d9types.h): "Instruction
Token", "Destination Parameter Token", "Source Parameter Token", "Comment Token", "Version
Token", D3DSHADER_PARAM_REGISTER_TYPE, D3DSHADER_PARAM_SRCMOD_TYPE, D3DSHADER_COMPARISON;
every field checked against Wine's assembler vectors (tests/conformance/wine_asm).
"""
from __future__ import annotations

from ..ir import Profile, Register, RegisterFile
from ..ir.registers import REGISTER_TYPE

R = RegisterFile

# instruction token
OPCODE_MASK = 0xFFFF
CONTROLS_SHIFT, CONTROLS_MASK = 16, 0xFF  # texld project/bias, comparison (bits 16-23)
LENGTH_SHIFT, LENGTH_MASK = 24, 0xF  # DWORDs that follow (shader model 2 and later)
PREDICATED_BIT = 1 << 28
COISSUE_BIT = 1 << 30
INSTRUCTION_BITS = (OPCODE_MASK | CONTROLS_MASK << CONTROLS_SHIFT | LENGTH_MASK << LENGTH_SHIFT
                    | PREDICATED_BIT | COISSUE_BIT)  # bits 29 and 31 are reserved
PHASE_TOKEN = 0x0000FFFD
END_TOKEN = 0x0000FFFF
COMMENT_OPCODE = 0xFFFE
COMMENT_SIZE_SHIFT, COMMENT_SIZE_MASK = 16, 0x7FFF  # bits 16-30

# parameter tokens (destination and source)
PARAM_BIT = 1 << 31  # always set
NUMBER_MASK = 0x7FF  # bits 0-10
TYPE_LOW_SHIFT, TYPE_HIGH_SHIFT = 28, 11  # type bits 0-2 at 28-30, bits 3-4 at 11-12
RELATIVE_BIT = 1 << 13
MASK_SHIFT = 16  # write mask bits 16-19
RESULT_SHIFT = 20  # result modifier bits 20-23
SATURATE, PARTIAL, CENTROID = 1, 2, 4
DST_SHIFT_SHIFT = 24  # ps_1_x result shift bits 24-27 (4-bit two's complement)
SWIZZLE_SHIFT = 16  # bits 16-23, two bits per component
SRCMOD_SHIFT = 24  # bits 24-27

# dcl's first parameter: usage bits 0-4, usage index bits 16-19, sampler type bits 27-30
USAGE_MASK = 0x1F
USAGE_INDEX_SHIFT, USAGE_INDEX_MASK = 16, 0xF
SAMPLER_TYPE_SHIFT, SAMPLER_TYPE_MASK = 27, 0xF
SAMPLER_TYPES = {"2d": 2, "cube": 3, "volume": 4}  # D3DSAMPLER_TEXTURE_TYPE
# D3DDECLUSAGE numbers, in the order of ir.Usage's members
USAGE_NUMBERS = ("position", "blendweight", "blendindices", "normal", "psize", "texcoord",
                 "tangent", "binormal", "tessfactor", "positiont", "color", "fog", "depth",
                 "sample")


def register_type(register: Register) -> tuple[int, int]:
    """(D3DSPR type, register number) of ``register``."""
    kind, fixed = REGISTER_TYPE[register.file]
    return kind, register.index if fixed is None else fixed


def register_bits(register: Register) -> int:
    kind, number = register_type(register)
    if not 0 <= number <= NUMBER_MASK:
        raise ValueError(f"register number {number} does not fit 11 bits")
    return (PARAM_BIT | (kind & 7) << TYPE_LOW_SHIFT | (kind >> 3 & 3) << TYPE_HIGH_SHIFT
            | number)


def token_register_type(token: int) -> int:
    return (token >> TYPE_LOW_SHIFT & 7) | (token >> TYPE_HIGH_SHIFT & 3) << 3


def register_of(kind: int, number: int, profile: Profile) -> Register | None:
    """The register a (type, number) pair names in ``profile``; None if it names none."""
    if kind == 3:
        return Register(R.TEXCOORD if profile.is_pixel else R.ADDR, number)
    if kind == 6:
        return Register(R.OUTPUT if profile is Profile.VS_3_0 else R.TEXCOORD_OUT, number)
    for file, (file_kind, fixed) in REGISTER_TYPE.items():
        if file_kind != kind or file in (R.ADDR, R.TEXCOORD, R.OUTPUT, R.TEXCOORD_OUT):
            continue
        if fixed is None:
            return Register(file, number)
        if fixed == number:
            return Register(file, 0)
    return None
