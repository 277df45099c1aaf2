"""Round trip on valid random programs: print_program → parse gives the same Program.

The programs come from the public strategy ``ps2asm.testing.strategies.programs``, so
whatever shape of program the engines are tested with is also a shape the printer and the
parser agree on.
"""
from __future__ import annotations

import pytest
from hypothesis import given

import ps2asm
from ps2asm.ir import print_program
from ps2asm.testing.strategies import programs


@pytest.mark.parametrize("profile", ["vs_2_0", "ps_2_0"])
def test_print_then_parse_is_the_identity(profile):
    @given(programs(profile, max_instructions=12))
    def check(program):
        text = print_program(program)
        parsed = ps2asm.parse(text, "<printed>", validate=False).program
        assert parsed == program, text
        assert print_program(parsed) == text

    check()
