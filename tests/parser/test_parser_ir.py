"""What the parser builds: IR nodes written out by hand from sm2-reference.md §1."""
from __future__ import annotations

import math

import pytest

import ps2asm
from ps2asm.ir import (
    IDENTITY,
    Declaration,
    Definition,
    DefinitionKind,
    Dst,
    Instruction,
    Opcode,
    Profile,
    Register,
    RegisterFile,
    RelativeAddress,
    SamplerType,
    Src,
    Swizzle,
    Usage,
    WriteMask,
    float32_bits,
)

R = RegisterFile


def program(text: str):
    return ps2asm.parse(text, validate=False).program


def only(text: str):
    (stmt,) = program(text).statements
    return stmt


@pytest.mark.parametrize("version, profile", [
    ("vs_2_0", Profile.VS_2_0), ("ps_2_0", Profile.PS_2_0), ("ps.2.0", Profile.PS_2_0),
    ("VS.2.0", Profile.VS_2_0), ("Ps_2_0", Profile.PS_2_0)])
def test_version_spellings(version, profile):
    assert program(f"// header\n\n{version}\n").profile is profile


@pytest.mark.parametrize("word, register", [
    ("r0", Register(R.TEMP, 0)), ("R11", Register(R.TEMP, 11)), ("v9", Register(R.INPUT, 9)),
    ("c255", Register(R.CONST, 255)), ("t7", Register(R.TEXCOORD, 7)),
    ("oPos", Register(R.POSITION_OUT)), ("OPOS", Register(R.POSITION_OUT)),
    ("oFog", Register(R.FOG_OUT)), ("oPts", Register(R.POINT_SIZE_OUT)),
    ("oD1", Register(R.COLOR_OUT, 1)), ("oT7", Register(R.TEXCOORD_OUT, 7)),
    ("oC3", Register(R.RENDER_TARGET, 3)), ("oDepth", Register(R.DEPTH_OUT)),
    ("odepth", Register(R.DEPTH_OUT)), ("a0", Register(R.ADDR, 0))])
def test_register_names(word, register):
    ins = only(f"vs_2_0\nmov {word}, r1\n")
    assert ins.dst == Dst(register)


@pytest.mark.parametrize("word, register", [
    ("s15", Register(R.SAMPLER, 15)), ("i3", Register(R.CONST_INT, 3)),
    ("b15", Register(R.CONST_BOOL, 15)), ("aL", Register(R.LOOP)), ("AL", Register(R.LOOP)),
    ("l2047", Register(R.LABEL, 2047))])
def test_source_register_names(word, register):
    # Parsing does not check roles: any register may stand in a source slot.
    assert only(f"vs_2_0\nmov r0, {word}\n").srcs == (Src(register),)


def test_instruction_fields_and_destination_from_the_table():
    ins = only("ps_2_0\nmad_sat_pp r1.xw, -r2.wzyx, c3.y, t0\n")
    assert ins == Instruction(
        Opcode.MAD, Dst(Register(R.TEMP, 1), WriteMask(0b1001)),
        (Src(Register(R.TEMP, 2), Swizzle((3, 2, 1, 0)), negate=True),
         Src(Register(R.CONST, 3), Swizzle((1, 1, 1, 1))), Src(Register(R.TEXCOORD, 0))),
        saturate=True, partial=True)
    # texkill and if have no destination: their operand is a source.
    assert only("ps_2_0\ntexkill t0\n") == Instruction(Opcode.TEXKILL, None,
                                                       (Src(Register(R.TEXCOORD, 0)),))
    assert only("vs_2_0\nif !b3\n") == Instruction(Opcode.IF, None,
                                                   (Src(Register(R.CONST_BOOL, 3), negate=True),))
    assert only("vs_2_0\nendloop\n") == Instruction(Opcode.ENDLOOP)


def test_modifier_order_does_not_matter_and_centroid_is_kept():
    a = only("ps_2_0\ntexld_pp_centroid r0, t0, s0\n")
    b = only("ps_2_0\ntexld_centroid_pp r0, t0, s0\n")
    assert a == b and a.partial and a.centroid and not a.saturate


@pytest.mark.parametrize("letters, components", [
    ("x", (0, 0, 0, 0)), ("xy", (0, 1, 1, 1)), ("wzx", (3, 2, 0, 0)), ("abgr", (3, 2, 1, 0)),
    ("xygb", (0, 1, 1, 2)), ("RGBA", (0, 1, 2, 3))])
def test_swizzles_expand_to_four_components(letters, components):
    assert only(f"vs_2_0\nmov r0, r1.{letters}\n").srcs[0].swizzle.components == components


@pytest.mark.parametrize("letters, bits", [("x", 1), ("yw", 0b1010), ("rgb", 7), ("xyb", 7),
                                           ("ra", 0b1001), ("xyzw", 15)])
def test_write_masks(letters, bits):
    assert only(f"vs_2_0\nmov r0.{letters}, r1\n").dst.mask == WriteMask(bits)


# Effective indices from sm2-reference.md §1.6 (Wine's native-checked table).
@pytest.mark.parametrize("text, index, relative", [
    ("c0[a0.x]", 0, RelativeAddress(Register(R.ADDR, 0), Swizzle((0,) * 4))),
    ("c1[a0.x + 2]", 3, RelativeAddress(Register(R.ADDR, 0), Swizzle((0,) * 4))),
    ("c[a0.x + 12]", 12, RelativeAddress(Register(R.ADDR, 0), Swizzle((0,) * 4))),
    ("c[2 + a0.y]", 2, RelativeAddress(Register(R.ADDR, 0), Swizzle((1,) * 4))),
    ("c[2 + a0.z + 12]", 14, RelativeAddress(Register(R.ADDR, 0), Swizzle((2,) * 4))),
    ("c4[2]", 6, None), ("c[2 + 10 + 12]", 24, None),
    ("c2[aL]", 2, RelativeAddress(Register(R.LOOP))),
    ("c[ aL + 7 ]", 7, RelativeAddress(Register(R.LOOP))),
    # Wine's assembler keeps a non-replicate swizzle; the validator rejects it.
    ("c0[a0]", 0, RelativeAddress(Register(R.ADDR, 0), IDENTITY)),
    ("c0[a0.xyww]", 0, RelativeAddress(Register(R.ADDR, 0), Swizzle((0, 1, 3, 3)))),
])
def test_relative_addressing_folds_offsets(text, index, relative):
    src = only(f"vs_2_0\nmov r0, {text}\n").srcs[0]
    assert src == Src(Register(R.CONST, index), relative=relative)


def test_negated_swizzled_relative_source():
    src = only("vs_2_0\nmov r0, -c0[a0.w+5].x\n").srcs[0]
    assert src == Src(Register(R.CONST, 5), Swizzle((0,) * 4), negate=True,
                      relative=RelativeAddress(Register(R.ADDR, 0), Swizzle((3,) * 4)))


@pytest.mark.parametrize("suffix, fields", [
    ("", {}), ("_pp", {"partial": True}), ("_centroid", {"centroid": True}),
    ("_pp_centroid", {"partial": True, "centroid": True}),
    ("_2d", {"sampler_type": SamplerType.TWO_D}), ("_cube", {"sampler_type": SamplerType.CUBE}),
    ("_volume", {"sampler_type": SamplerType.VOLUME}),
    ("_texcoord1", {"usage": Usage.TEXCOORD, "usage_index": 1}),
    ("_texcoord", {"usage": Usage.TEXCOORD}), ("_position", {"usage": Usage.POSITION}),
    ("_normal12", {"usage": Usage.NORMAL, "usage_index": 12}),
    ("_POSITIONT", {"usage": Usage.POSITIONT}), ("_blendindices3", {"usage": Usage.BLENDINDICES,
                                                                    "usage_index": 3})])
def test_declaration_forms(suffix, fields):
    dcl = only(f"vs_2_0\ndcl{suffix} v1.xy\n")
    assert dcl == Declaration(Dst(Register(R.INPUT, 1), WriteMask(3)), **fields)


def bits(values):
    return tuple(float32_bits(v) for v in values)


def test_float_definitions_are_float32_with_nan_inf_and_signed_zero():
    d = only("vs_2_0\ndef c7, nan, -inf, -0, 0.1\n")
    assert d.kind is DefinitionKind.FLOAT and d.register == Register(R.CONST, 7)
    # 0.1 rounds to the float32 0x3dcccccd (13421773 / 2**27).
    assert bits(d.values)[1:] == (0xFF800000, 0x80000000, 0x3DCCCCCD)
    assert math.isnan(d.values[0])


@pytest.mark.parametrize("text, value", [
    ("1", 1.0), ("-.5", -0.5), ("0.", 0.0), ("1.0f", 1.0), ("2.F", 2.0), ("1e3", 1000.0),
    ("-1.5500992e-006f", -1.5500991536e-06), ("16777217", 16777216.0), ("1e39", math.inf),
    ("- 2", -2.0)])
def test_float_literal_forms(text, value):
    d = only(f"vs_2_0\ndef c0, {text}, 0, 0, 0\n")
    assert d.values[0] == pytest.approx(value, rel=2 ** -24)


def test_int_and_bool_definitions():
    assert only("vs_2_0\ndefi i1, - 1, -128, 127, 0\n") == Definition(
        DefinitionKind.INT, Register(R.CONST_INT, 1), (-1, -128, 127, 0))
    assert only("vs_2_0\ndefb b2, TRUE\n") == Definition(
        DefinitionKind.BOOL, Register(R.CONST_BOOL, 2), (True,))
    assert only("vs_2_0\ndefb b2, false\n").values == (False,)


def test_spans_locate_every_node():
    text = "ps_2_0\n  add r1.x, -c2.y, t0\n"
    ins = only(text)
    pieces = [text[o.span.start:o.span.end] for o in ins.operands]
    assert pieces == ["r1.x", "-c2.y", "t0"]
    assert text[ins.opcode_span.start:ins.opcode_span.end] == "add"
    assert text[ins.span.start:ins.span.end] == "add r1.x, -c2.y, t0"
    assert (ins.span.line, ins.span.column) == (2, 3)
    dcl = only("ps_2_0\ndcl_2d s0\n")
    assert (dcl.span.line, dcl.span.column, dcl.dst.span.column) == (2, 1, 8)


def test_blank_lines_comments_and_crlf_separate_statements():
    text = ("; 2 ALU\r\nvs_2_0 // version\r\n\r\n/* a\n block */\nmov r0, c0 ; tail\r\n"
            "// only a comment\nadd r0, r0, c1")
    prog = program(text)
    assert [s.opcode for s in prog.statements] == [Opcode.MOV, Opcode.ADD]


def test_statements_parse_without_validation():
    # Out-of-range registers and wrong profiles are the validator's job, not the parser's.
    ins = only("ps_2_0\nmova r999, v77\n")
    assert ins.dst.register == Register(R.TEMP, 999) and ins.opcode is Opcode.MOVA


def test_text_that_is_not_a_string_is_a_usage_error():
    with pytest.raises(ps2asm.UsageError):
        ps2asm.parse(b"ps_2_0\n", validate=False)  # type: ignore[arg-type]
