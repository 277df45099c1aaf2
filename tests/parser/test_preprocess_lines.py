"""Several instructions on one line (parser/parse.py ``statement_ranges``).

Microsoft's D3D9 conformance sources write ``mov r0.x, t0.x  mov r0.y, t0.y mov r0.z, t0.z``
(the line quoted in issue 10).  A line is cut before an instruction word that follows a
complete operand; the reference for each case is the same program written one statement
per line.
"""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.parser.parse import statement_ranges


def pieces(line: str) -> list[str]:
    return [line[a:b].strip() for a, b in statement_ranges(line, 0, len(line))]


@pytest.mark.parametrize("line, expected", [
    ("mov r0.x, t0.x  mov r0.y, t0.y mov r0.z, t0.z",
     ["mov r0.x, t0.x", "mov r0.y, t0.y", "mov r0.z, t0.z"]),
    ("nop mov r0, r1", ["nop", "mov r0, r1"]),
    ("else endif", ["else", "endif"]),
    ("if b0 mov r0, c0 endif", ["if b0", "mov r0, c0", "endif"]),
    ("def c0, 1, 2.0f, -3, 0x3f800000 mov r0, c0", ["def c0, 1, 2.0f, -3, 0x3f800000",
                                                   "mov r0, c0"]),
    ("dcl_2d s0 dcl t0.xy texld r0, t0, s0", ["dcl_2d s0", "dcl t0.xy", "texld r0, t0, s0"]),
    ("add r0.rgb, r0, r1 +mov r0.a, t0", ["add r0.rgb, r0, r1", "+mov r0.a, t0"]),
    ("mov r0, c0[a0.x + 12] (p0) add r0, r1, r2", ["mov r0, c0[a0.x + 12]",
                                                  "(p0) add r0, r1, r2"]),
    ("mov r2, 1 - r0 texkill r0", ["mov r2, 1 - r0", "texkill r0"]),
    ("MOV R0, -C0.X ADD_SAT R1, R0, C1", ["MOV R0, -C0.X", "ADD_SAT R1, R0, C1"]),
    ("mov r0, r1 r2", ["mov r0, r1 r2"]),  # no instruction word: not cut (a syntax error)
    ("mov r0, r1", ["mov r0, r1"]),
])
def test_lines_are_cut_before_each_instruction(line, expected):
    assert pieces(line) == expected


MICROSOFT_STYLE = """ps_2_0
dcl t0.xyz
dcl t1
def c0, 0.5, 0.25, 0, 1
mov r0.x, t0.x  mov r0.y, t0.y mov r0.z, t0.z
mov r0.w, c0.w  add r1, t1, c0 // two on a line, then a comment
mul r0, r0, r1 mov oC0, r0
"""
ONE_PER_LINE = """ps_2_0
dcl t0.xyz
dcl t1
def c0, 0.5, 0.25, 0, 1
mov r0.x, t0.x
mov r0.y, t0.y
mov r0.z, t0.z
mov r0.w, c0.w
add r1, t1, c0
mul r0, r0, r1
mov oC0, r0
"""


def test_microsoft_style_lines_give_the_one_per_line_program():
    several = ps2asm.parse(MICROSOFT_STYLE)
    single = ps2asm.parse(ONE_PER_LINE)
    assert several.program.statements == single.program.statements
    assert several.info.arithmetic_slots == single.info.arithmetic_slots == 7
    # each statement's span is its own piece of the line
    spans = [MICROSOFT_STYLE[s.span.start:s.span.end] for s in several.program.statements]
    assert spans[3:6] == ["mov r0.x, t0.x", "mov r0.y, t0.y", "mov r0.z, t0.z"]


def test_comment_on_a_shared_line_is_kept_by_fmt():
    text = ps2asm.parse(MICROSOFT_STYLE).text()
    assert "\nadd r1, t1, c0  // two on a line, then a comment\n" in text


def test_an_error_in_the_second_instruction_is_located_there():
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse("ps_2_0\nmov r0.x, t0.x  mov r0.y, q0.y mov oC0, r0\n", "ms.psh")
    (diag,) = info.value.diagnostics
    assert diag.render().splitlines()[0] == "ms.psh:2:27: error: unknown register 'q0' " \
                                            "[unknown-register]"


def test_the_version_line_still_stands_alone():
    with pytest.raises(ps2asm.ShaderError):
        ps2asm.parse("ps_2_0 mov oC0, c0\n")


def test_shader_model_1_lines_with_co_issue_and_phase():
    several = ps2asm.parse("ps.1.1\ntex t0 tex t1\nmul r0.rgb, t0, v0 +mov r0.a, t1\n")
    single = ps2asm.parse("ps.1.1\ntex t0\ntex t1\nmul r0.rgb, t0, v0\n+mov r0.a, t1\n")
    assert several.program.statements == single.program.statements
    assert several.program.statements[-1].coissue
    phased = ps2asm.parse("ps.1.4\ntexld r0, t0 phase texld r1, t1 mov r0, r1\n",
                          validate=False)
    assert [s.opcode.value for s in phased.program.statements] == [
        "texld", "phase", "texld", "mov"]
