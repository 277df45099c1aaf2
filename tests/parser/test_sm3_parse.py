"""vs_2_x, ps_2_x, vs_3_0, ps_3_0 in the front end: Wine's assembler vectors (text -> DWORDs)
parse into the IR, the instruction sequence matches the opcode numbers of the expected
bytecode, and the printer writes them back (parse(print(p)) == p)."""
from __future__ import annotations

import pytest
from _parser_cases import wine_cases

import ps2asm
from ps2asm.ir import (
    STATEMENT_TOKENS,
    Comparison,
    Declaration,
    Definition,
    Instruction,
    Opcode,
    Profile,
    RegisterFile,
    SourceModifier,
    print_program,
)
from ps2asm.parser.parse import slot_instruction_cap

SM3_PROFILES = ("vs_2_x", "ps_2_x", "vs_3_0", "ps_3_0")
CASES = [c for c in wine_cases()["assemble"] if c["profile"] in SM3_PROFILES]
PREDICATED = 0x10000000  # D3DSHADER_INSTRUCTION_PREDICATED, bit 28 of the instruction token


def test_the_vectors_are_there():
    counts = {p: sum(c["profile"] == p for c in CASES) for p in SM3_PROFILES}
    assert counts == {"vs_2_x": 7, "ps_2_x": 17, "vs_3_0": 16, "ps_3_0": 15}


def bytecode_statements(dwords: list[str]) -> list[tuple[int, int, bool]]:
    """(opcode number, control bits 16-23, predicated) of each instruction token of a SM2+
    token stream: the length of each is in bits 24-27 (D3DSI_INSTLENGTH), comments skip
    their bits 16-30 (D3DSI_COMMENTSIZE)."""
    tokens = [int(d, 16) for d in dwords]
    out, i = [], 1  # after the version token
    while i < len(tokens):
        token = tokens[i]
        number = token & 0xFFFF
        if number == 0xFFFF:
            break
        if number == 0xFFFE:
            i += 1 + (token >> 16 & 0x7FFF)
            continue
        out.append((number, token >> 16 & 0xFF, bool(token & PREDICATED)))
        i += 1 + (token >> 24 & 0x0F)
    return out


def ir_statements(program) -> list[tuple[int, int, bool]]:
    out = []
    for stmt in program.statements:
        if isinstance(stmt, Declaration):
            out.append((STATEMENT_TOKENS["dcl"], None, False))
        elif isinstance(stmt, Definition):
            out.append((STATEMENT_TOKENS[stmt.kind.value], None, False))
        else:
            assert isinstance(stmt, Instruction)
            controls = stmt.comparison.token if stmt.comparison is not None else \
                stmt.info.token_controls
            out.append((stmt.info.token, controls, stmt.predicate is not None))
    return out


@pytest.mark.parametrize("case", CASES, ids=lambda c: c["id"])
def test_vector_parses_to_the_expected_opcode_sequence(case):
    shader = ps2asm.parse(case["text"], validate=False)
    assert shader.profile.value == case["profile"]
    assert int(case["dwords"][0], 16) == shader.profile.version_token
    want = bytecode_statements(case["dwords"])
    got = ir_statements(shader.program)
    # dcl/def control bits hold the usage or nothing the IR statement kind decides; compare
    # them for instructions only
    assert [(n, p) for n, _, p in got] == [(n, p) for n, _, p in want]
    for (_, controls, _), (_, wanted, _) in zip(got, want):
        if controls is not None:
            assert controls == wanted


@pytest.mark.parametrize("case", CASES, ids=lambda c: c["id"])
def test_vector_prints_back(case):
    program = ps2asm.parse(case["text"], validate=False).program
    assert ps2asm.parse(print_program(program), validate=False).program == program


def only_instruction(text: str) -> Instruction:
    (ins,) = ps2asm.parse(text, validate=False).program.instructions
    return ins


def test_sm3_fields_reach_the_ir():
    ins = only_instruction("vs_2_x\n(!p0.y) add r2, r2, r3\n")
    assert ins.predicate is not None and ins.predicate.negate
    assert ins.predicate.register.file is RegisterFile.PREDICATE
    assert ins.predicate.swizzle.components == (1, 1, 1, 1)
    ins = only_instruction("ps_2_x\nsetp_le p0.xy, r0, c1\n")
    assert (ins.opcode, ins.comparison, ins.dst.register.file) == \
        (Opcode.SETP, Comparison.LE, RegisterFile.PREDICATE)
    ins = only_instruction("vs_3_0\nmov r2, -r1_abs.x\n")
    assert ins.srcs[0].modifier is SourceModifier.ABS and ins.srcs[0].negate
    ins = only_instruction("vs_3_0\nmov o[a0.x + 3].xy, r0\n")
    assert ins.dst.register.index == 3 and ins.dst.relative is not None
    ins = only_instruction("ps_3_0\nmov r0, v[aL + 2]\n")
    assert ins.srcs[0].register.index == 2 and ins.srcs[0].relative.register.file is \
        RegisterFile.LOOP
    ins = only_instruction("vs_3_0\nsincos r0.xy, r1.x\n")
    assert len(ins.srcs) == 1  # shader model 3's one-source form
    ins = only_instruction("vs_2_x\nsincos r0.xy, r1.x, c0, c1\n")
    assert len(ins.srcs) == 3
    ins = only_instruction("ps_3_0\nif_ne vFace, c0.x\n")
    assert ins.opcode is Opcode.IFC and ins.srcs[0].register.file is RegisterFile.FACE_IN


def test_the_printer_writes_sm3_text():
    text = ("vs_3_0\ndcl_position o0\ndcl_texcoord3 o1.xy\ndcl_2d s0\nsetp_ge p0, r0, r1\n"
            "(!p0.x) mov o0, r0_abs\nmov o1[aL].xy, -r1_abs\nbreak_lt r0.x, r1.y\n"
            "texldl r0, v0, s0\n")
    program = ps2asm.parse(text, validate=False).program
    printed = print_program(program)
    assert "(!p0.x) mov o0, r0_abs" in printed and "mov o1[aL].xy, -r1_abs" in printed
    assert "setp_ge p0, r0, r1" in printed and "break_lt r0.x, r1.y" in printed
    assert ps2asm.parse(printed, validate=False).program == program


@pytest.mark.parametrize("text,rule", [
    ("ps_3_0\n(r0) add r0, r1, r2\n", "predication"),
    ("ps_3_0\n(-p0) add r0, r1, r2\n", "predication"),
    ("vs_3_0\nmov r0_abs, r1\n", "destination"),
    ("vs_3_0\nifc r0.x, r1.x\n", "unknown-instruction"),
    ("vs_3_0\nsetp p0, r0, r1\n", "unknown-instruction"),
    ("vs_3_0\nadd r0, -p0, r1\n", "negate"),
    ("vs_3_0\nmov r0, r[a0.x]\n", "relative-address"),
    ("vs_2_0\nif_gt r0.x, r1.x\n", "foreign-instruction"),  # SM2 keeps refusing by name
    ("vs_2_0\nmov r0, r1_abs\n", "foreign-modifier"),
    ("ps_2_0\nmov r0, vFace\n", "foreign-register"),
])
def test_bad_sm3_syntax_is_located_and_named(text, rule):
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(text, validate=False)
    (diag,) = info.value.diagnostics
    assert diag.rule == rule
    assert diag.span is not None and diag.span.line == 2


def test_sm3_messages_name_the_program_profile():
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse("ps_3_0\nadd_x4 r0, r0, r1\n", validate=False)
    assert "ps_3_0" in info.value.diagnostics[0].message
    assert "vs_2_0" not in info.value.diagnostics[0].message


def test_line_caps_follow_the_profile_limits():
    # D3DCAPS9.MaxVertex/PixelShader30InstructionSlots: 512 guaranteed, up to 32768
    assert slot_instruction_cap(Profile.PS_3_0) == slot_instruction_cap(Profile.VS_3_0) == 32768
    # 2_x: four times the widest caps' slots (ps 512, vs 256); SM2 unchanged
    assert slot_instruction_cap(Profile.PS_2_X) == 4 * 512
    assert slot_instruction_cap(Profile.VS_2_X) == 4 * 256
    assert slot_instruction_cap(Profile.PS_2_0) == 1024


def test_a_long_fxc_listing_loads():
    # the size of a large fxc ps_3_0 listing: 3,200 arithmetic lines (SM2's cap is 1,024)
    body = "\n".join(f"mad r{k % 30}, r{(k + 1) % 30}, c{k % 200}, r{(k + 2) % 30}"
                     for k in range(3200))
    text = "ps_3_0\n" + body + "\nmov oC0, r0\n"
    shader = ps2asm.parse(text, validate=False)
    assert len(shader.program.instructions) == 3201
