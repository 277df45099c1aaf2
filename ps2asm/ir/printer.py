"""Canonical assembly text: lower-case mnemonics, documented register spellings, shortest
swizzles, one statement per line.  ``parse(print_program(p)).program == p`` for every p."""
from __future__ import annotations

from .nodes import (Declaration, Definition, DefinitionKind, Dst, Instruction, Program,
                    RegisterFile, Src, format_float32)


def format_src(src: Src) -> str:
    reg = src.register
    if src.relative is not None:
        base = f"{reg.file.value}{reg.index}[{src.relative.text()}]"
    else:
        base = str(reg)
    if src.negate:
        base = ("!" if reg.file is RegisterFile.CONST_BOOL else "-") + base
    return f"{base}{src.swizzle}"


def format_dst(dst: Dst) -> str:
    return f"{dst.register}{dst.mask}"


def format_instruction(ins: Instruction) -> str:
    mods = ("_pp" if ins.partial else "") + ("_centroid" if ins.centroid else "") + \
        ("_sat" if ins.saturate else "")
    ops = [format_dst(ins.dst)] if ins.dst is not None else []
    ops += [format_src(s) for s in ins.srcs]
    head = ins.opcode.value + mods
    return f"{head} {', '.join(ops)}" if ops else head


def format_declaration(dcl: Declaration) -> str:
    head = "dcl"
    if dcl.usage is not None:
        head += f"_{dcl.usage.value}" + (str(dcl.usage_index) if dcl.usage_index else "")
    if dcl.sampler_type is not None:
        head += f"_{dcl.sampler_type.value}"
    if dcl.partial:
        head += "_pp"
    if dcl.centroid:
        head += "_centroid"
    return f"{head} {format_dst(dcl.dst)}"


def format_definition(d: Definition) -> str:
    if d.kind is DefinitionKind.FLOAT:
        vals = [format_float32(v) for v in d.values]
    elif d.kind is DefinitionKind.INT:
        vals = [str(int(v)) for v in d.values]
    else:
        vals = ["true" if v else "false" for v in d.values]
    return f"{d.kind.value} {d.register}, {', '.join(vals)}"


def format_statement(stmt) -> str:
    if isinstance(stmt, Instruction):
        return format_instruction(stmt)
    if isinstance(stmt, Declaration):
        return format_declaration(stmt)
    return format_definition(stmt)


def print_program(program: Program) -> str:
    lines = [program.profile.value]
    lines += [format_statement(s) for s in program.statements]
    return "\n".join(lines) + "\n"
