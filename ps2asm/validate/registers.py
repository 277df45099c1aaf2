"""Register files per profile (sm2-reference.md §2.1, §3.1, §7): counts, which operand slots
may name them, and the per-instruction read-port limits."""
from __future__ import annotations

from ..ir import Profile, RegisterFile, RegisterFiles, Role
from ..ir.registers import REGISTER_COUNTS

R = RegisterFiles  # RegisterFile's members, read per operand without the enum's hook

COUNTS = REGISTER_COUNTS  # sizes live in ir.registers, beside the instruction table
NATIVE_LABEL_COUNT = 2048  # the native assembler encodes l0..l2047

DESTINATIONS: dict[Profile, frozenset[RegisterFile]] = {
    Profile.PS_2_0: frozenset({R.TEMP, R.RENDER_TARGET, R.DEPTH_OUT}),
    Profile.VS_2_0: frozenset({R.TEMP, R.ADDR, R.POSITION_OUT, R.COLOR_OUT, R.TEXCOORD_OUT,
                               R.FOG_OUT, R.POINT_SIZE_OUT}),
}

_VALUES = {Profile.PS_2_0: frozenset({R.TEMP, R.INPUT, R.TEXCOORD, R.CONST}),
           Profile.VS_2_0: frozenset({R.TEMP, R.INPUT, R.CONST})}


def source_files(profile: Profile, role: Role) -> frozenset[RegisterFile]:
    """Register files an operand of this role may name."""
    if role in (Role.VALUE, Role.SCALAR, Role.MATRIX):
        return _VALUES[profile]
    return _ROLE_FILES[role]


_ROLE_FILES = {
    Role.COORD: frozenset({R.TEMP, R.TEXCOORD}),
    Role.KILL: frozenset({R.TEMP, R.TEXCOORD}),
    Role.SAMPLER: frozenset({R.SAMPLER}),
    Role.SINCOS_CONST: frozenset({R.CONST}),
    Role.SCRATCH: frozenset({R.TEMP}),
    Role.BOOL: frozenset({R.CONST_BOOL}),
    Role.INT: frozenset({R.CONST_INT}),
    Role.LABEL: frozenset({R.LABEL}),
    Role.LOOP: frozenset({R.LOOP}),
}


# Inputs that must be declared before they are read.
DECLARED: dict[Profile, frozenset[RegisterFile]] = {
    Profile.PS_2_0: frozenset({R.INPUT, R.TEXCOORD, R.SAMPLER}),
    Profile.VS_2_0: frozenset({R.INPUT}),
}

# Distinct registers of one file that one instruction may read (§2.3, §7).
READ_PORTS: dict[RegisterFile, int] = {R.TEMP: 3}
DEFAULT_READ_PORTS = 1

# Roles whose operands are not value reads (they do not use read ports).
NON_READ_ROLES = frozenset({Role.SCRATCH, Role.SINCOS_CONST, Role.LABEL})

PS_SWIZZLES = frozenset({(0, 1, 2, 3), (1, 2, 0, 3), (2, 0, 1, 3), (3, 2, 1, 0)} |
                        {(c,) * 4 for c in range(4)})


def count(profile: Profile, file: RegisterFile) -> int:
    return COUNTS[profile].get(file, 0)


def describe(profile: Profile, file: RegisterFile) -> str:
    n = count(profile, file)
    if n == 0:
        return f"{profile} has no {file.value}{'#' if file.numbered else ''} register"
    if not file.numbered:
        return f"{file.value}"
    return f"{profile} has {file.value}0-{file.value}{n - 1}"
