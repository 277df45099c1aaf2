"""The public program strategy: every draw validates (both profiles, all options), survives
printing and re-parsing, and its inputs fit the program."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ps2asm
from ps2asm import UsageError
from ps2asm.ir import INSTRUCTIONS, Opcode, Profile, RegisterFile, print_program
from ps2asm.testing import strategies
from ps2asm.validate import validate


@given(strategies.programs("ps_2_0", max_instructions=12))
def test_ps_draws_validate(program):
    info = validate(program)
    assert info.arithmetic_slots <= 64 and info.texture_slots <= 32
    assert info.dependent_read_depth <= 3


@given(strategies.programs("vs_2_0", max_instructions=12))
def test_vs_draws_validate(program):
    info = validate(program)
    assert info.outputs_written[ps2asm.ir.Register(RegisterFile.POSITION_OUT)].is_full


@given(st.sampled_from(["ps_2_0", "vs_2_0"]).flatmap(
    lambda p: strategies.programs(p, max_instructions=6, allow_texture=False, allow_flow=False)))
def test_straight_line_arithmetic_only(program):
    validate(program)
    kinds = {ins.info.kind.value for ins in program.instructions}
    assert kinds <= {"arithmetic"}
    assert not program.declarations or all(d.register.file is not RegisterFile.SAMPLER
                                           for d in program.declarations)


EXACT = {Opcode.MOV, Opcode.ADD, Opcode.MUL, Opcode.MAD, Opcode.MIN, Opcode.MAX, Opcode.ABS}


@given(strategies.programs("ps_2_0", ops=EXACT))
def test_ops_restricts_the_body(program):
    validate(program)
    assert {ins.opcode for ins in program.instructions} <= EXACT


@given(strategies.programs("vs_2_0", max_instructions=8))
def test_draws_round_trip_through_text(program):
    text = print_program(program)
    shader = ps2asm.parse(text)
    assert shader.program == program


@given(st.sampled_from(["ps_2_0", "vs_2_0"]).flatmap(
    lambda p: strategies.programs(p, max_instructions=6).flatmap(
        lambda prog: strategies.program_inputs(prog, lanes=3).map(lambda d: (prog, d)))))
def test_inputs_fit_the_program(drawn):
    program, args = drawn
    assert set(args) == {"inputs", "constants", "textures"}
    for dcl in program.declarations:
        name = str(dcl.register)
        if dcl.register.file is RegisterFile.SAMPLER:
            tex = args["textures"][name]
            assert tex.dtype == np.float32 and tex.shape[-1] == 4
            assert tex.min() >= 0 and tex.max() <= 1
        else:
            arr = args["inputs"][name]
            assert arr.shape == (3, 4) and arr.dtype == np.float32
            assert np.all(np.abs(arr) <= 2)
    for n in range(10):
        assert len(args["constants"][f"c{n}"]) == 4


def test_body_opcodes_cover_the_profiles():
    for profile in Profile:
        ops = set(strategies.body_opcodes(profile))
        want = {op for op, info in INSTRUCTIONS.items()
                if info.available(profile) and info.kind.value != "flow"}
        assert ops == want


@pytest.mark.parametrize("kwargs,argument", [
    ({"profile": "ps_9_9"}, "profile"),
    ({"max_instructions": -1}, "max_instructions"),
    ({"ops": ["fma"]}, "ops"),
])
def test_bad_arguments_are_usage_errors(kwargs, argument):
    with pytest.raises(UsageError) as err:
        strategies.programs(**kwargs)
    assert err.value.argument == argument


def test_lazy_reexport():
    import ps2asm.testing as testing
    assert testing.programs is strategies.programs
