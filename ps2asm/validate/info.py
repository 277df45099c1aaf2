"""ProgramInfo: what validation learned about a program, required by every back end.

Back ends never re-check a program; they read this instead (naga's ``ModuleInfo``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..ir import Declaration, Definition, Profile, Register, SamplerType, WriteMask


@dataclass(frozen=True)
class ProgramInfo:
    profile: Profile
    arithmetic_slots: int  # ps: arithmetic slots; vs: all slots (vs has one pool)
    texture_slots: int  # ps only (texld*, texkill)
    instruction_count: int  # executable instructions as written (macros count 1)
    temps: frozenset[int]  # r# indices used anywhere
    inputs: dict[Register, Declaration]  # declared v#/t# (and their masks, usages)
    samplers: dict[int, SamplerType]  # s# index -> declared dimension
    constants_read: frozenset[int]  # c# read directly (incl. every row a macro reads)
    relative_constants: bool  # some c# is relatively addressed: the whole file is live
    int_constants_read: frozenset[int]
    bool_constants_read: frozenset[int]
    outputs_written: dict[Register, WriteMask]  # union of masks written per output register
    definitions: dict[Register, Definition]  # def/defi/defb, last one wins
    dependent_read_depth: int  # ps: highest texture-read order (0 = none dependent)
    labels: dict[int, int] = field(default_factory=dict)  # label# -> statement index
    warnings: tuple = ()  # Diagnostics (severity warning) of rules relaxed by lenient=True
    lenient: bool = False  # validated with lenient=True
    slot_limit: int = 0  # vs_2_x..ps_3_0: the slots checked against (2_x: the caps'; 3_0: 32768)

    @property
    def total_slots(self) -> int:
        return self.arithmetic_slots + self.texture_slots

    @property
    def max_constant_index(self) -> int:
        """Highest c# index read or defined (-1 if none)."""
        idx = set(self.constants_read) | {r.index for r in self.definitions if r.file.value == "c"}
        return max(idx, default=-1)
