"""The IR: what every phase after parsing reads.  Imports neither lark nor numpy."""
from .nodes import (COMPONENTS, FULL_MASK, IDENTITY, Comment, Declaration, Definition,
                    DefinitionKind, Dst, Instruction, Profile, Program, Register, RegisterFile, RelativeAddress,
                    SamplerType, Src, Statement, Swizzle, Usage, WriteMask, float32_bits,
                    float32_from_bits, format_float32, to_float32)
from .opcodes import (FLOW_OPENERS, INSTRUCTIONS, LIT_POWER_LIMIT, MACROS, PROFILES,
                      TEXTURE_LOOKUPS, InstructionInfo, Kind, Lookup, Opcode, Result, Role, Trait,
                      components_read, undefined_after)
from .registers import REGISTER_COUNTS, register_count
from .printer import format_instruction, format_src, format_statement, print_program

__all__ = [n for n in dir() if not n.startswith("_")]
