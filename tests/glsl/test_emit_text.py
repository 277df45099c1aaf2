"""The emitted GLSL text for specific instructions, leaving-out, the interface, and the
errors a target that cannot express something gives."""
from __future__ import annotations

import json

import pytest

import ps2asm
from ps2asm.glsl import TARGETS, emit, validate_glsl
from ps2asm.glsl.rules import RULES
from ps2asm.ir import Opcode

PS_HEAD = "ps_2_0\n"


def body_line(module, asm_fragment: str) -> list[str]:
    """The GLSL lines whose trailing comment names the given asm text."""
    return [ln for ln in module.source.splitlines() if f": {asm_fragment}" in ln]


def test_every_opcode_has_a_glsl_rule():
    # every opcode of the profiles the GLSL back end translates (ir.profiles.ENGINE_SUPPORT)
    from ps2asm.ir import ENGINE_SUPPORT, INSTRUCTIONS
    needed = {op for op, info in INSTRUCTIONS.items()
              if any(info.available(p) for p in ENGINE_SUPPORT["glsl"])}
    assert needed <= set(RULES) <= set(Opcode)


def test_mask_and_swizzle_assign_through_the_mask():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\nmov r0, t0\nadd r0.xz, t0.yzxw, -t0\nmov oC0, r0\n")
    m = emit(sh, "glsl330")
    (line,) = body_line(m, "add r0.xz, t0.yzxw, -t0")
    code = line.split("//")[0].strip()
    assert code == "r0.xz = ((v_t0.yzxw + (-v_t0))).xz;"


def test_replicate_swizzle_and_scalar_op():
    sh = ps2asm.parse(PS_HEAD + "def c0, 2, 0, 0, 0\ndcl t0\nrcp r0.yw, t0.z\n"
                      "mov r0.xz, c0.x\nmov oC0, r0\n", lenient=True)
    m = emit(sh, "glsl450")
    lines = body_line(m, "rcp r0.yw, t0.z")
    assert any("= v_t0.z;" in ln for ln in lines)  # the scalar source component
    assert any("(1.0 / q0)" in ln for ln in lines)  # IEEE profile: plain division
    assert any(ln.split("//")[0].strip() == "r0.yw = (vec4(q2)).yw;" for ln in lines)


def test_dot_products_are_written_out_left_to_right():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\ndcl t1\nmov r1, t1\ndp4 r0, t0, r1\nmov oC0, r0\n")
    m = emit(sh, "glsl450")
    text = "\n".join(body_line(m, "dp4 r0, t0, r1"))
    assert "((((q0.x * q1.x) + (q0.y * q1.y)) + (q0.z * q1.z)) + (q0.w * q1.w))" in text
    assert "dot(" not in m.source


def test_glsl450_marks_registers_and_intermediates_precise():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\nmad r0, t0, t0, t0\nmov oC0, r0\n")
    m450, m330 = emit(sh, "glsl450"), emit(sh, "glsl330")
    assert "precise vec4 r0;" in m450.source
    assert "precise" not in m330.source


def test_leaving_out_constants_and_samplers():
    sh = ps2asm.parse(PS_HEAD + "dcl t0.xy\ndcl t1\ndcl_2d s0\ndcl_2d s1\n"
                      "texld r0, t0, s1\nmul r0, r0, c5\nmov oC0, r0\n")
    m = emit(sh, "glsl330")
    assert "uniform vec4 ps_c[6];" in m.source
    assert "ps_s1" in m.source and "ps_s0" not in m.source  # dcl'd but never sampled
    assert "v_t1" not in m.source  # declared input never read
    assert [s.register for s in m.interface.samplers] == ["s1"]
    assert m.interface.constants[0].used == (5,)


def test_defd_constants_are_baked_not_declared():
    sh = ps2asm.parse(PS_HEAD + "def c3, 1, 0.5, -0, 2\ndcl t0\nmul r0, t0, c3\nmov oC0, r0\n")
    m = emit(sh, "glsl330")
    assert "ps_c" not in m.source
    assert "vec4(1.0, 0.5, -0.0, 2.0)" in m.source
    data = json.loads(m.interface.to_json())
    assert data["baked"] == [{"register": "c3", "values": [1.0, 0.5, -0.0, 2.0]}]


def test_nan_and_inf_definitions_use_bit_casts_where_available():
    sh = ps2asm.from_program(ps2asm.parse(PS_HEAD + "def c0, 1, 2, 3, 4\ndcl t0\n"
                                          "mul r0, t0, c0\nmov oC0, r0\n").program)
    prog = sh.program
    from dataclasses import replace

    from ps2asm.ir import Definition
    d = prog.definitions[0]
    nan_def = Definition(d.kind, d.register, (float("nan"), float("inf"), -float("inf"), 0.0))
    sh2 = ps2asm.from_program(replace(prog, statements=(nan_def,) + prog.statements[1:]))
    assert "uintBitsToFloat(0x7fc00000u)" in emit(sh2, "glsl330").source
    assert "uintBitsToFloat(0xff800000u)" in emit(sh2, "glsl330").source
    assert "(0.0/0.0)" in emit(sh2, "glsl110").source


VS_REL = """vs_2_0
dcl_position v0
def c2, 7, 7, 7, 7
mova a0.x, v0.x
mov r0, c0[a0.x]
add r0, r0, c3[a0.x]
mov oPos, r0
"""


def test_relative_addressing_reads_the_whole_file_through_a_guarded_fetch():
    m = emit(ps2asm.parse(VS_REL), "glsl330")
    assert "uniform vec4 vs_c[256];" in m.source
    assert "d3d_c_rel(a0.x)" in m.source and "d3d_c_rel(a0.x + 3)" in m.source
    assert "if (i == 2) return vec4(7.0, 7.0, 7.0, 7.0);" in m.source  # def'd rows win
    assert "if (i < 0 || i >= 256) return vec4(0.0);" in m.source
    assert "a0.x = d3d_mova(" in m.source
    assert m.interface.constants[0].relative


def test_vertex_flow_control_and_subroutines():
    src = """vs_2_0
dcl_position v0
defi i0, 3, 1, 2, 0
defb b1, true
mov r0, v0
loop aL, i0
add r0, r0, c0[aL]
endloop
rep i1
add r0, r0, c1
endrep
if !b1
mov r0, c2
else
mul r0, r0, c2
endif
callnz l0, b0
mov oPos, r0
ret
label l0
add r0, r0, c3
ret
"""
    sh = ps2asm.parse(src)
    m = emit(sh, "glsl330")
    s = m.source
    assert "aL = ivec4(3, 1, 2, 0).y;" in s
    assert "loop" in s and "< ivec4(3, 1, 2, 0).x;" in s
    assert "aL += ivec4(3, 1, 2, 0).z;" in s
    assert "< vs_i[1].x;" in s and "uniform ivec4 vs_i[2];" in s
    assert "if (!true) {" in s and "} else {" in s
    assert "if (vs_b[0]) {  // l0" in s  # subroutines are inlined at their calls
    assert "r0 = (r0 + vs_c[3]);  // asm line 21: add r0, r0, c3" in s
    es = emit(sh, "es100").source
    assert "< 255;" in es and "break;" in es  # ES 1.00: constant loop bounds
    for target in TARGETS:
        assert validate_glsl(emit(sh, target)) == []


def test_texture_instruction_forms_per_target():
    src = PS_HEAD + ("dcl t0\ndcl_2d s0\ndcl_cube s1\ntexld r0, t0, s0\ntexldp r1, t0, s1\n"
                     "texldb r2, t0, s0\nadd r0, r0, r1\nadd r0, r0, r2\ntexkill t0\n"
                     "mov oC0, r0\n")
    sh = ps2asm.parse(src)
    s330 = emit(sh, "glsl330").source
    assert "texture(ps_s0, q0.xy)" in s330
    assert "vec3((q0.x / q0.w), (q0.y / q0.w), (q0.z / q0.w))" in s330  # texldp divides first
    assert "texture(ps_s0, q0.xy, q0.w)" in s330  # texldb's bias
    assert "if (q0.x < 0.0 || q0.y < 0.0 || q0.z < 0.0 || q0.w < 0.0) discard;" in s330
    s110 = emit(sh, "glsl110").source
    assert "texture2D(ps_s0" in s110 and "textureCube(ps_s1" in s110
    assert "gl_FragColor = o_C0;" in s110


def test_line_map_points_at_asm_lines():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\n\nmul r0, t0, t0\nmov oC0, r0\n", "x.psh")
    m = emit(sh, "glsl330")
    lines = m.source.splitlines()
    for glsl_line, asm_line in m.line_map.items():
        assert f"// asm line {asm_line}:" in lines[glsl_line - 1]
    assert set(m.line_map.values()) == {4, 5}
    assert m.span_of(next(k for k, v in m.line_map.items() if v == 4)).line == 4


def test_interface_names_registers():
    sh = ps2asm.parse("vs_2_0\ndcl_position v0\ndcl_texcoord1 v3\nmov oPos, v0\n"
                      "mov oT0.xy, v3\nmov oD0, v3\n")
    m = emit(sh, "glsl450")
    itf = m.interface
    assert itf.stage == "vertex" and itf.version == "#version 450"
    assert [(i.name, i.register, i.location, i.usage, i.usage_index) for i in itf.inputs] == \
        [("vs_v0", "v0", 0, "position", 0), ("vs_v3", "v3", 3, "texcoord", 1)]
    assert {o.register: o.name for o in itf.outputs} == \
        {"oPos": "gl_Position", "oT0": "v_t0", "oD0": "v_d0"}
    assert itf.name_of("oT0") == "v_t0" and itf.register_of("vs_v3") == "v3"
    assert "layout(location = 0) out vec4 v_t0;" in m.source
    assert "layout(location = 8) out vec4 v_d0;" in m.source
    json.loads(itf.to_json())


def test_position_fixup_option():
    sh = ps2asm.parse("vs_2_0\ndcl_position v0\nmov oPos, v0\n")
    m = emit(sh, "glsl330", d3d9_position_fixup=True)
    assert "uniform vec4 posFixup;" in m.source
    assert "gl_Position.xy = gl_Position.xy + posFixup.zw * gl_Position.w;" in m.source
    assert "gl_Position.z = gl_Position.z * 2.0 - gl_Position.w;" in m.source
    assert "posFixup" not in emit(sh, "glsl330").source


def test_emulation_helpers_appear_only_when_asked():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\nmul_pp r0, t0, t0\nmov oC0, r0\n")
    assert "d3d_round" not in emit(sh, "glsl450").source
    s16 = emit(sh, "glsl450", emulate="fp16").source
    assert "packHalf2x16" in s16  # glsl450 has packHalf2x16
    assert "packHalf2x16" not in emit(sh, "glsl330", emulate="fp16").source  # bit trick
    s24 = emit(sh, "glsl450", emulate="fp24").source
    assert "d3d_round_fp24" in s24 and "d3d_mul_fp24" in s24
    # the nv30 profile honours _pp at fp16 while full precision stays fp32
    nv = emit(sh, "glsl450", profile="nv30").source
    assert "d3d_round_fp16" in nv and "d3d_round_fp32" not in nv


def test_targets_that_cannot_express_things_give_located_errors():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\nmul r0, t0, t0\nmov oC0, r0\n", "e.psh")
    with pytest.raises(ps2asm.ShaderError) as err:
        emit(sh, "es100", emulate="fp24")
    assert "cannot emulate fp24" in str(err.value) and "e.psh:3:" in str(err.value)
    vol = ps2asm.parse(PS_HEAD + "dcl t0\ndcl_volume s0\ntexld r0, t0, s0\nmov oC0, r0\n",
                       "v.psh")
    with pytest.raises(ps2asm.ShaderError, match="es100 cannot express volume"):
        emit(vol, "es100")
    depth = ps2asm.parse(PS_HEAD + "dcl t0\nmov oC0, t0\nmov oDepth, t0.x\n")
    with pytest.raises(ps2asm.ShaderError, match="oDepth"):
        emit(depth, "es100")


def test_bad_arguments_are_usage_errors():
    sh = ps2asm.parse(PS_HEAD + "dcl t0\nmov oC0, t0\n")
    with pytest.raises(ps2asm.UsageError, match="target"):
        emit(sh, "glsl999")
    with pytest.raises(ps2asm.UsageError, match="emulate"):
        emit(sh, "glsl330", emulate="fp8")
    with pytest.raises(ps2asm.UsageError, match="shader"):
        emit("not a shader", "glsl330")


def _asm_lines(module, fragment: str) -> list[int]:
    return [int(ln.split("// asm line ")[1].split(":")[0]) for ln in body_line(module, fragment)]


def test_identical_instructions_without_spans_keep_their_own_lines():
    # a pass builds instructions without spans; two identical ones used to share the first's
    # line.  Reference: the same program parsed from its canonical printout, whose spans
    # give each statement its real line.
    from dataclasses import replace

    from ps2asm.ir import print_program
    text = PS_HEAD + "dcl t0\nadd r0, t0, t0\nadd r0, r0, t0\nadd r0, r0, t0\nmov oC0, r0\n"
    parsed = ps2asm.parse(text).program
    spanless = replace(parsed, statements=tuple(replace(s, span=None, opcode_span=None)
                                                if hasattr(s, "opcode_span") else
                                                replace(s, span=None)
                                                for s in parsed.statements))
    assert all(s.span is None for s in spanless.statements)
    printed = ps2asm.parse(print_program(spanless))
    m = emit(ps2asm.from_program(spanless), "glsl330")
    reference = emit(printed, "glsl330")
    assert _asm_lines(m, "add r0, r0, t0") == [4, 5]
    assert _asm_lines(m, "add r0, r0, t0") == _asm_lines(reference, "add r0, r0, t0")
    assert m.line_map == reference.line_map
