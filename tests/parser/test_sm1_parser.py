"""SM1 statements in the IR: what each SM1 form parses to (fields checked against the forms
the D3D9 reference describes), and the located diagnostics of SM1 text the parser refuses."""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.ir import Opcode, Register, RegisterFile, Swizzle, print_program
from ps2asm.ir.nodes import SourceModifier

R = RegisterFile
M = SourceModifier


def first(text: str):
    return ps2asm.parse(text, validate=False).program.instructions[0]


@pytest.mark.parametrize("suffix,shift", [("x2", 1), ("x4", 2), ("x8", 3), ("d2", -1),
                                          ("d4", -2), ("d8", -3)])
def test_result_shifts(suffix, shift):
    # "Instruction Modifiers (ps_1_x)": _x2 multiplies by 2 ... _d8 divides by 8
    ins = first(f"ps_1_4\nadd_{suffix}_sat r0, r1, r2\n")
    assert (ins.shift, ins.saturate) == (shift, True)
    assert first(f"ps_1_4\nadd_sat_{suffix} r0, r1, r2\n").shift == shift  # any order


@pytest.mark.parametrize("written,modifier,negate", [
    ("r1_bias", M.BIAS, False), ("-r1_bias", M.BIAS, True), ("r1_bx2", M.SIGNED_SCALE, False),
    ("-r1_bx2", M.SIGNED_SCALE, True), ("r1_x2", M.X2, False), ("R1_BX2", M.SIGNED_SCALE, False),
    ("1 - r1", M.COMPLEMENT, False), ("r1_dz", M.DZ, False), ("r1_db", M.DZ, False),
    ("r1_dw", M.DW, False), ("r1_da", M.DW, False),
])
def test_source_modifiers(written, modifier, negate):
    # "Source Register Modifiers (ps_1_x)"; _db/_da are ps_1_4's other spellings of _dz/_dw
    src = first(f"ps_1_4\nmov r0, {written}\n").srcs[0]
    assert (src.register, src.modifier, src.negate) == (Register(R.TEMP, 1), modifier, negate)


def test_a_modifier_comes_before_the_swizzle():
    src = first("ps_1_3\nmov_x4_sat r0.a, -r1_bx2.a\n").srcs[0]
    assert (src.modifier, src.negate, src.swizzle) == (M.SIGNED_SCALE, True, Swizzle.parse("a"))


def test_coissue_and_phase():
    prog = ps2asm.parse("ps_1_4\ntexld r0, t0\nphase\nadd r0.rgb, r1, r2\n+add r0.a, r1, r2\n",
                        validate=False).program
    ops = [(i.opcode, i.coissue) for i in prog.instructions]
    assert ops == [(Opcode.TEXLD, False), (Opcode.PHASE, False), (Opcode.ADD, False),
                   (Opcode.ADD, True)]
    assert print_program(prog).splitlines()[-1] == "+add r0.w, r1, r2"  # canonical xyzw


def test_texture_instructions_take_their_sm1_operands():
    tex = first("ps_1_1\ntex t2\n")
    assert (tex.opcode, tex.dst.register, tex.srcs) == (Opcode.TEX, Register(R.TEXCOORD, 2), ())
    texld = first("ps_1_4\ntexld r1, t4\n")  # ps_1_4: no sampler operand
    assert [s.register for s in texld.srcs] == [Register(R.TEXCOORD, 4)]
    spec = first("ps_1_3\ntexm3x3spec t3, t0, c0\n")
    assert [s.register.file for s in spec.srcs] == [R.TEXCOORD, R.CONST]


def test_vs_1_1_forms():
    prog = ps2asm.parse("vs.1.1\ndcl_normal12 v15\nmov a0.x, c7.x\nmov oD0, c[a0.x + 3]\n"
                        "mov oFog, c0.x\nmov oPts, c0.x\nexpp r0, v15.x\n",
                        validate=False).program
    dcl = prog.statements[0]
    assert (dcl.usage.value, dcl.usage_index, dcl.register) == ("normal", 12,
                                                                Register(R.INPUT, 15))
    mov_a0, mov_od0 = prog.instructions[:2]
    assert mov_a0.dst.register == Register(R.ADDR, 0) and mov_a0.opcode is Opcode.MOV
    assert mov_od0.srcs[0].register == Register(R.CONST, 3)
    assert mov_od0.srcs[0].relative.register == Register(R.ADDR, 0)
    assert prog.profile.value == "vs_1_1"


@pytest.mark.parametrize("text,rule,column", [
    ("ps_1_3\nmov_x2_d2 r0, r1\n", "duplicate-modifier", 7),  # one shift
    ("ps_1_3\nmov r0, 2 - r1\n", "source-modifier", 9),  # the complement is 1 - r
    ("ps_1_3\nmov r0, 1 - r1_bx2\n", "source-modifier", 9),  # one modifier per source
    ("ps_1_3\nmov r0, r1_foo\n", "unknown-register", 9),
    ("vs_1_1\nmova a0.x, c0\n", "foreign-instruction", 1),  # vs_2_0's instruction
    ("vs_1_1\nmov_x2 r0, c0\n", "foreign-modifier", 4),  # shifts are ps_1_x only
    ("vs_1_1\nadd r0.rgb, r0, r1\n+add r0.a, r0, r2\n", "coissue", 1),
    ("ps_2_0\ntexcoord t0\n", "foreign-instruction", 1),
])
def test_refused_sm1_text_is_located(text, rule, column):
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(text, "f.psh", validate=False)
    (diag,) = err.value.diagnostics
    assert diag.rule == rule
    assert diag.span.column == column, str(err.value)


def test_an_instruction_of_another_version_is_the_validators():
    # cmp exists in ps_1_2 on: in ps_1_1 the parser reads it and the validator refuses it
    shader = ps2asm.parse("ps_1_1\ncmp r0, v0, v1, c0\n", validate=False)
    with pytest.raises(ps2asm.ShaderError) as err:
        shader.validated()
    assert [d.rule for d in err.value.diagnostics] == ["instruction-profile"]


def test_printing_reads_back():
    text = ("ps_1_3\ndef c0, 1, -1, 0.5, 0\ntex t0\ntexm3x2pad t1, t0\ntexm3x2tex t2, t0\n"
            "mul_x2_sat r0.xyz, 1 - t2, c0_bx2\n+mov_d2 r0.w, -t0_bias.w\n")
    prog = ps2asm.parse(text).program
    printed = print_program(prog)
    assert printed == text
    assert ps2asm.parse(printed).program == prog
