"""The IR: what every phase after parsing reads.  Imports neither lark nor numpy."""
from .nodes import (COMPONENTS, FULL_MASK, IDENTITY, MODIFIER_ALIASES, SHIFT_SUFFIXES, Comment,
                    Comparison, Declaration, Definition, DefinitionKind, Dst, Instruction,
                    Predicate, Profile, Program, Register, RegisterFile, RelativeAddress,
                    SamplerType, SourceModifier, Src, Statement, Swizzle, Usage, WriteMask,
                    float32_bits, float32_from_bits, format_float32, to_float32)
from .opcodes import (COMPARISON_STEMS, FLOW_OPENERS, INSTRUCTIONS, LIT_POWER_LIMIT, MACROS,
                      PROFILES, STATEMENT_TOKENS, TEXTURE_LOOKUPS, InstructionInfo, Kind, Lookup,
                      Opcode, Result, Role, Trait, components_read, opcode_for_token,
                      undefined_after)
from .registers import REGISTER_COUNTS, REGISTER_TYPE, register_count
from .profiles import (CAPS_PRESETS, ENGINE_SUPPORT, LIMITS, Caps2x, ProfileLimits, caps_preset,
                       profile_limits, require, supports, unsupported_message)
from .printer import format_instruction, format_src, format_statement, print_program

__all__ = [n for n in dir() if not n.startswith("_")]
