"""The printer writes the other shader models' fields as the D3D9 reference spells them
("Source Register Modifiers", "Instruction Modifiers (ps_1_x)", "setp_comp", "if_comp",
"Predication", "dcl_usage (sm3)"), on hand-built IR; SM2 programs still round-trip."""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.ir import (
    IDENTITY,
    Comparison,
    Declaration,
    Dst,
    Instruction,
    Opcode,
    Predicate,
    Profile,
    Program,
    Register,
    RegisterFile,
    SamplerType,
    SourceModifier,
    Src,
    Swizzle,
    Usage,
    WriteMask,
    format_instruction,
    format_statement,
    print_program,
)

R, M = RegisterFile, SourceModifier
r0, r1, r2 = (Register(R.TEMP, n) for n in range(3))
t0, t1 = Register(R.TEXCOORD, 0), Register(R.TEXCOORD, 1)
p0 = Register(R.PREDICATE, 0)


def src(reg, swz="", neg=False, mod=M.NONE):
    return Src(reg, Swizzle.parse(swz) if swz else IDENTITY, neg, modifier=mod)


@pytest.mark.parametrize("operand, text", [
    (src(r0, mod=M.BIAS), "r0_bias"), (src(r0, neg=True, mod=M.BIAS), "-r0_bias"),
    (src(r1, "w", mod=M.SIGNED_SCALE), "r1_bx2.w"), (src(r0, mod=M.COMPLEMENT), "1 - r0"),
    (src(r0, "a", mod=M.COMPLEMENT), "1 - r0.w"), (src(t0, mod=M.X2), "t0_x2"),
    (src(t1, mod=M.DZ), "t1_dz"), (src(t1, mod=M.DW), "t1_dw"),
    (src(Register(R.CONST, 4), "y", neg=True, mod=M.ABS), "-c4_abs.y"),
    (src(p0, "x", neg=True), "!p0.x"), (src(Register(R.FACE_IN)), "vFace"),
    (src(Register(R.POSITION_IN), "xy"), "vPos.xy"),
])
def test_source_modifiers(operand, text):
    ins = Instruction(Opcode.MOV, Dst(r2), (operand,))
    assert format_instruction(ins) == f"mov r2, {text}"


def test_srcmod_tokens_are_d3dspsm_numbers():
    # D3DSHADER_PARAM_SRCMOD_TYPE: NONE 0, NEG 1, BIAS 2, BIASNEG 3, SIGN 4, SIGNNEG 5, COMP 6,
    # X2 7, X2NEG 8, DZ 9, DW 10, ABS 11, ABSNEG 12 (NOT 13)
    got = [M.NONE.token(), M.NONE.token(True), M.BIAS.token(), M.BIAS.token(True),
           M.SIGNED_SCALE.token(), M.SIGNED_SCALE.token(True), M.COMPLEMENT.token(),
           M.X2.token(), M.X2.token(True), M.DZ.token(), M.DW.token(), M.ABS.token(),
           M.ABS.token(True)]
    assert got == list(range(13))
    with pytest.raises(ValueError, match="cannot be negated"):
        M.COMPLEMENT.token(True)


@pytest.mark.parametrize("shift, suffix", [(1, "_x2"), (2, "_x4"), (3, "_x8"), (-1, "_d2"),
                                           (-2, "_d4"), (-3, "_d8")])
def test_result_shifts(shift, suffix):
    ins = Instruction(Opcode.ADD, Dst(r0), (src(r0), src(t0)), saturate=True, shift=shift)
    assert format_instruction(ins) == f"add{suffix}_sat r0, r0, t0"


def test_coissue_predicate_and_comparison():
    pair = [Instruction(Opcode.MUL, Dst(r0, WriteMask.parse("xyz")), (src(t0), src(r1))),
            Instruction(Opcode.ADD, Dst(r0, WriteMask.parse("w")), (src(t0), src(r1)),
                        coissue=True)]
    assert [format_instruction(i) for i in pair] == ["mul r0.xyz, t0, r1", "+add r0.w, t0, r1"]
    pred = Instruction(Opcode.ADD, Dst(r0), (src(r0), src(r1)),
                       predicate=Predicate(p0, Swizzle.parse("x"), negate=True))
    assert format_instruction(pred) == "(!p0.x) add r0, r0, r1"
    assert format_instruction(Instruction(Opcode.MOV, Dst(r0), (src(r1),),
                                          predicate=Predicate(p0))) == "(p0) mov r0, r1"
    setp = Instruction(Opcode.SETP, Dst(p0, WriteMask.parse("xy")), (src(r0), src(r1)),
                       comparison=Comparison.GE)
    assert format_instruction(setp) == "setp_ge p0.xy, r0, r1"
    ifc = Instruction(Opcode.IFC, None, (src(r0, "x"), src(r1, "y")), comparison=Comparison.LT)
    assert format_instruction(ifc) == "if_lt r0.x, r1.y"
    brk = Instruction(Opcode.BREAKC, None, (src(r0, "x"), src(r1, "x")),
                      comparison=Comparison.NE)
    assert format_instruction(brk) == "break_ne r0.x, r1.x"
    assert format_instruction(Instruction(Opcode.BREAKP, None, (src(p0, "y", neg=True),))) == \
        "breakp !p0.y"


def test_comparison_tokens():
    # D3DSHADER_COMPARISON: D3DSPC_GT 1, EQ 2, GE 3, LT 4, NE 5, LE 6
    assert {c.value: c.token for c in Comparison} == \
        {"gt": 1, "eq": 2, "ge": 3, "lt": 4, "ne": 5, "le": 6}


def test_sm3_declarations_are_data():
    o1, v3 = Register(R.OUTPUT, 1), Register(R.INPUT, 3)
    cases = [
        (Declaration(Dst(o1, WriteMask.parse("xy")), Usage.TEXCOORD, 0), "dcl_texcoord o1.xy"),
        (Declaration(Dst(Register(R.OUTPUT, 0)), Usage.POSITION), "dcl_position o0"),
        (Declaration(Dst(v3), Usage.COLOR, 1), "dcl_color1 v3"),
        (Declaration(Dst(v3), Usage.TEXCOORD, 2, centroid=True), "dcl_texcoord2_centroid v3"),
        (Declaration(Dst(Register(R.FACE_IN))), "dcl vFace"),
        (Declaration(Dst(Register(R.POSITION_IN), WriteMask.parse("xy"))), "dcl vPos.xy"),
        (Declaration(Dst(Register(R.SAMPLER, 0)), sampler_type=SamplerType.TWO_D), "dcl_2d s0"),
    ]
    assert [format_statement(d) for d, _ in cases] == [t for _, t in cases]


def test_new_fields_stay_out_of_sm2_equality_only_where_they_default():
    a = Instruction(Opcode.ADD, Dst(r0), (src(r0), src(r1)))
    assert a == Instruction(Opcode.ADD, Dst(r0), (src(r0), src(r1)), shift=0, coissue=False)
    assert a != Instruction(Opcode.ADD, Dst(r0), (src(r0), src(r1)), shift=1)
    assert a != Instruction(Opcode.ADD, Dst(r0), (src(r0), src(r1)), coissue=True)
    assert src(r0) != src(r0, mod=M.BIAS)


def test_a_whole_ps_1_4_program_prints():
    prog = Program(Profile.PS_1_4, (
        Instruction(Opcode.TEXLD, Dst(r0), (src(t0),)),
        Instruction(Opcode.TEXCRD, Dst(r1, WriteMask.parse("xyz")), (src(t1, mod=M.DZ),)),
        Instruction(Opcode.PHASE),
        Instruction(Opcode.CND, Dst(r0), (src(r0, "w", mod=M.BIAS), src(r1), src(r0))),
    ))
    assert print_program(prog) == ("ps_1_4\ntexld r0, t0\ntexcrd r1.xyz, t1_dz\nphase\n"
                                   "cnd r0, r0_bias.w, r1, r0\n")


@pytest.mark.parametrize("text", [
    "vs_2_0\ndcl_position v0\nm4x4 oPos, v0, c0\nmov oD0, -c4.yzxw\n",
    "ps_2_0\ndcl t0.xy\ndcl_2d s0\ntexld_pp r0, t0, s0\nmul_sat r0, r0, c1\nmov oC0, r0\n",
])
def test_sm2_still_round_trips(text):
    prog = ps2asm.parse(text).program
    assert print_program(prog) == text
    assert ps2asm.parse(print_program(prog)).program == prog
