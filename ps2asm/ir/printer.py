"""Canonical assembly text: lower-case mnemonics, documented register spellings, shortest
swizzles, one statement per line.  ``parse(print_program(p)).program == p`` for every p.

Fields of the other shader models print as the reference writes them: ``+`` before a
co-issued instruction, ``(!p0.x)`` before a predicated one, ``if_gt``, ``add_x2_sat``,
``r0_bx2``, ``1 - r0``, ``-r0_abs``.

The program's comments are written as they were, each before the statement it preceded (a
blank line kept in front of it where there was one) or after the statement it trailed."""
from __future__ import annotations

from .nodes import (
    SHIFT_SUFFIXES,
    Comment,
    Declaration,
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Predicate,
    Program,
    RegisterFile,
    SourceModifier,
    Src,
    Statement,
    Swizzle,
    WriteMask,
    format_float32,
)
from .opcodes import COMPARISON_STEMS

_NOT_SIGN = (RegisterFile.CONST_BOOL, RegisterFile.PREDICATE)  # negated with '!'
# read for every source printed (module constants: no EnumType lookup hook on Python 3.11)
_COMPLEMENT, _NO_MODIFIER = SourceModifier.COMPLEMENT, SourceModifier.NONE


def format_src(src: Src) -> str:
    reg = src.register
    file = reg.file
    if src.relative is not None:
        base = f"{file:s}{reg.index}[{src.relative.text()}]"
    else:  # str(reg), without its method calls (the GLSL back end prints every instruction)
        base = str.__str__(file) if file in _UNNUMBERED else f"{file:s}{reg.index}"
    modifier = src.modifier
    if modifier is _COMPLEMENT:
        return f"1 - {base}{_swizzle_suffix(src.swizzle)}"
    if modifier is not _NO_MODIFIER:
        base += f"_{modifier:s}"
    if src.negate:
        base = ("!" if file in _NOT_SIGN else "-") + base
    return base + _swizzle_suffix(src.swizzle)


def format_dst(dst: Dst) -> str:
    reg = dst.register
    file = reg.file
    mask = dst.mask
    suffix = _MASK_SUFFIX[mask.bits] if 0 <= mask.bits < 16 else str(mask)
    if dst.relative is not None:
        return f"{file:s}{reg.index}[{dst.relative.text()}]{suffix}"
    if file in _UNNUMBERED:
        return str.__str__(file) + suffix
    return f"{file:s}{reg.index}{suffix}"


def _swizzle_suffix(swizzle: Swizzle) -> str:
    """``str(swizzle)`` (``.xy``, or '' for the identity), kept per pattern."""
    suffix = _SWIZZLE_SUFFIX.get(swizzle.components)
    if suffix is None:
        suffix = _SWIZZLE_SUFFIX[swizzle.components] = str(swizzle)
    return suffix


_UNNUMBERED = frozenset(f for f in RegisterFile if not f.numbered)
_MASK_SUFFIX = tuple(str(WriteMask(bits)) for bits in range(16))
_SWIZZLE_SUFFIX: dict[tuple[int, ...], str] = {}


def format_predicate(pred: Predicate) -> str:
    return f"({'!' if pred.negate else ''}{pred.register}{pred.swizzle})"


def mnemonic_text(ins: Instruction) -> str:
    """``if_gt`` for IFC with a comparison, else the opcode's spelling."""
    if ins.comparison is not None and ins.opcode in COMPARISON_STEMS:
        return f"{COMPARISON_STEMS[ins.opcode]}_{ins.comparison.value}"
    return str.__str__(ins.opcode)  # the value (an Opcode is its str), without Enum's descriptor


def format_instruction(ins: Instruction) -> str:
    mods = (f"_{SHIFT_SUFFIXES[ins.shift]}" if ins.shift else "") + \
        ("_pp" if ins.partial else "") + ("_centroid" if ins.centroid else "") + \
        ("_sat" if ins.saturate else "")
    ops = [format_dst(ins.dst)] if ins.dst is not None else []
    ops += [format_src(s) for s in ins.srcs]
    head = mnemonic_text(ins) + mods
    if ins.coissue or ins.predicate is not None:
        head = ("+" if ins.coissue else "") + \
            (format_predicate(ins.predicate) + " " if ins.predicate is not None else "") + head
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


def format_statement(stmt: Statement) -> str:
    if isinstance(stmt, Instruction):
        return format_instruction(stmt)
    if isinstance(stmt, Declaration):
        return format_declaration(stmt)
    return format_definition(stmt)


def print_program(program: Program) -> str:
    leading: dict[int, list[Comment]] = {}
    trailing: dict[int, list[Comment]] = {}
    end = len(program.statements)
    for comment in program.comments:
        # a comment whose statement a pass removed goes to the end
        anchor = comment.anchor if -1 <= comment.anchor < end else end
        (trailing if comment.trailing and anchor < end else leading) \
            .setdefault(anchor, []).append(comment)
    lines: list[str] = []

    def emit(anchor: int, text: str | None) -> None:
        for comment in leading.get(anchor, ()):
            if comment.blank_line_before and lines:
                lines.append("")
            lines.append(comment.text)
        if text is not None:
            after = trailing.get(anchor, ())
            lines.append("  ".join([text, " ".join(c.text for c in after)]) if after else text)

    emit(-1, program.profile.value)
    for index, stmt in enumerate(program.statements):
        emit(index, format_statement(stmt))
    emit(end, None)
    return "\n".join(lines) + "\n"
