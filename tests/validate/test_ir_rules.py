"""Rules the parser never lets through (it refuses the text first), checked on programs
built in code; and diagnostics for span-less programs."""
from __future__ import annotations

import pytest

from ps2asm import ShaderError, UsageError
from ps2asm.ir import (
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Opcode,
    Profile,
    Program,
    Register,
    RegisterFile,
    Src,
)
from ps2asm.validate import validate

R = RegisterFile
C0, R0 = Register(R.CONST, 0), Register(R.TEMP, 0)
OC0 = Instruction(Opcode.MOV, Dst(Register(R.RENDER_TARGET, 0)), (Src(C0),))


def _rules(program) -> list[str]:
    with pytest.raises(ShaderError) as err:
        validate(program)
    return [d.rule for d in err.value.diagnostics]


def test_valid_program_in_code():
    info = validate(Program(Profile.PS_2_0, (OC0,)))
    assert info.arithmetic_slots == 1 and info.constants_read == {0}


def test_operand_count():
    add = Instruction(Opcode.ADD, Dst(R0), (Src(C0),))
    assert _rules(Program(Profile.PS_2_0, (add, OC0))) == ["operand-count"]


def test_missing_destination_is_operand_count():
    mov = Instruction(Opcode.MOV, None, (Src(C0),))
    assert _rules(Program(Profile.PS_2_0, (mov, OC0))) == ["operand-count"]


@pytest.mark.parametrize("kind,values", [
    (DefinitionKind.INT, (1.5, 1, 1, 0)),  # a float in defi (Wine failure-46)
    (DefinitionKind.INT, (1, 2, 3)),
    (DefinitionKind.BOOL, (1,)),  # an int is not a boolean
])
def test_definition_values(kind, values):
    reg = Register(R.CONST_INT if kind is DefinitionKind.INT else R.CONST_BOOL, 0)
    pos = Instruction(Opcode.MOV, Dst(Register(R.POSITION_OUT)), (Src(C0),))
    program = Program(Profile.VS_2_0, (Definition(kind, reg, values), pos))
    assert _rules(program) == ["definition-values"]


def test_spanless_diagnostic_names_the_statement():
    bad = Instruction(Opcode.RCP, Dst(R0), (Src(C0),))
    with pytest.raises(ShaderError) as err:
        validate(Program(Profile.PS_2_0, (bad, OC0)))
    (diag,) = err.value.diagnostics
    assert diag.rule == "replicate-swizzle" and diag.span is None
    assert "(in `rcp r0, c0`)" in diag.message
    assert diag.render().startswith("<input>: error: ")


def test_not_a_program_is_usage_error():
    with pytest.raises(UsageError):
        validate("ps_2_0\nmov oC0, c0\n")
