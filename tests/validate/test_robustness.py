"""Broken programs built in code (random opcode / register / mask / swizzle substitutions
in valid draws) give a ShaderError or a ProgramInfo, never another exception."""
from __future__ import annotations

import dataclasses

from hypothesis import given
from hypothesis import strategies as st

from ps2asm import ShaderError
from ps2asm.ir import Instruction, Opcode, Register, RegisterFile, Swizzle, WriteMask
from ps2asm.testing.strategies import programs
from ps2asm.validate import validate


@st.composite
def mutated(draw):
    program = draw(programs(draw(st.sampled_from(["ps_2_0", "vs_2_0"])), max_instructions=6))
    statements = list(program.statements)
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, len(statements) - 1))
        stmt = statements[k]
        if not isinstance(stmt, Instruction):
            statements.pop(k)
            continue
        what = draw(st.sampled_from(["opcode", "register", "mask", "swizzle", "drop", "move"]))
        if what == "opcode":
            stmt = dataclasses.replace(stmt, opcode=draw(st.sampled_from(list(Opcode))))
        elif what == "register" and stmt.srcs:
            i = draw(st.integers(0, len(stmt.srcs) - 1))
            reg = Register(draw(st.sampled_from(list(RegisterFile))), draw(st.integers(-1, 300)))
            srcs = list(stmt.srcs)
            srcs[i] = dataclasses.replace(srcs[i], register=reg)
            stmt = dataclasses.replace(stmt, srcs=tuple(srcs))
        elif what == "mask" and stmt.dst is not None:
            mask = WriteMask(draw(st.integers(0, 15)))
            stmt = dataclasses.replace(stmt, dst=dataclasses.replace(stmt.dst, mask=mask))
        elif what == "swizzle" and stmt.srcs:
            swz = Swizzle(tuple(draw(st.lists(st.integers(0, 3), min_size=4, max_size=4))))
            stmt = dataclasses.replace(stmt, srcs=(dataclasses.replace(stmt.srcs[0],
                                                                       swizzle=swz),)
                                       + stmt.srcs[1:])
        elif what == "drop":
            statements.pop(k)
            continue
        elif what == "move":
            statements.pop(k)
            statements.insert(draw(st.integers(0, len(statements))), stmt)
            continue
        statements[k] = stmt
    return dataclasses.replace(program, statements=tuple(statements))


@given(mutated(), st.booleans())
def test_broken_programs_raise_shader_error_only(program, lenient):
    try:
        validate(program, lenient=lenient)
    except ShaderError as err:
        assert err.diagnostics
        assert all(d.rule for d in err.diagnostics)
