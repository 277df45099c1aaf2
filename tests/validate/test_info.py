"""ProgramInfo: every field, for one ps and one vs program whose facts are counted by hand
from the slot table of sm2-reference.md §6.1."""
from __future__ import annotations

import ps2asm
from ps2asm.ir import Register, RegisterFile, SamplerType, WriteMask

R = RegisterFile

PS = """ps_2_0
def c5, 1, 2, 3, 4
def c5, 0, 0, 0, 0
dcl t0.xy
dcl v0
dcl_2d s0
dcl_cube s3
texld r0, t0, s0
m4x3 r1.xyz, r0, c0
mul r1.w, v0.x, c7.y
texld r2, r1, s3
texld r3, r2, s0
texkill r3
mov oC0, r3
"""

VS = """vs_2_0
defi i2, 3, 0, 1, 0
defb b1, true
dcl_position v0
mova a0.x, v0.x
m4x4 oPos, v0, c0
loop aL, i2
add r0, c10[aL], c10[aL]
endloop
if b1
mov oT0.xy, c4
else
mov oT0.xy, c5
endif
mov oD0, c6[a0.x]
mov oFog, c9.x
call l0
ret
label l0
mov oT0.z, c8
ret
"""


def test_ps_info():
    info = ps2asm.parse(PS).info
    # texld, texld, texld, texkill: 4 texture slots; m4x3 3 + mul 1 + mov 1 arithmetic
    assert (info.arithmetic_slots, info.texture_slots, info.total_slots) == (5, 4, 9)
    assert info.instruction_count == 7
    assert info.temps == {0, 1, 2, 3}
    assert set(info.inputs) == {Register(R.TEXCOORD, 0), Register(R.INPUT, 0)}
    assert info.inputs[Register(R.TEXCOORD, 0)].dst.mask == WriteMask.parse("xy")
    assert info.samplers == {0: SamplerType.TWO_D, 3: SamplerType.CUBE}
    assert info.constants_read == {0, 1, 2, 7}  # the three m4x3 rows and c7
    assert not info.relative_constants
    assert info.outputs_written == {Register(R.RENDER_TARGET, 0): WriteMask()}
    assert list(info.definitions) == [Register(R.CONST, 5)]
    assert info.definitions[Register(R.CONST, 5)].values == (0, 0, 0, 0)  # last def wins
    # t0 lookup: order 0; through r1 (from r0): 1st order; through r2: 2nd order
    assert info.dependent_read_depth == 2
    assert info.max_constant_index == 7
    assert info.labels == {} and info.warnings == ()


def test_vs_info():
    info = ps2asm.parse(VS).info
    # mova 1, m4x4 4, loop 3, add 1, endloop 2, if 3, mov 1, else 1, mov 1, endif 1,
    # mov 1, mov 1, call 2, ret 1, label 0, mov 1, ret 1
    assert (info.arithmetic_slots, info.texture_slots) == (25, 0)
    assert info.instruction_count == 17
    assert info.temps == {0}
    assert set(info.inputs) == {Register(R.INPUT, 0)}
    assert info.samplers == {}
    assert info.constants_read == {0, 1, 2, 3, 4, 5, 8, 9}
    assert info.relative_constants
    assert info.int_constants_read == {2} and info.bool_constants_read == {1}
    assert info.outputs_written == {
        Register(R.POSITION_OUT): WriteMask(), Register(R.TEXCOORD_OUT, 0): WriteMask.parse("xyz"),
        Register(R.COLOR_OUT, 0): WriteMask(), Register(R.FOG_OUT): WriteMask()}
    assert set(info.definitions) == {Register(R.CONST_INT, 2), Register(R.CONST_BOOL, 1)}
    assert info.labels == {0: 17}  # statement index of `label l0`
    assert info.dependent_read_depth == 0


def test_hologram_vertex_shader_info(root):
    info = ps2asm.load(root / "shaders" / "hologram.vsh").info
    # m4x4 4 + mov, sub, dp3, rsq, mul, dp3, mad
    assert info.arithmetic_slots == 11
    assert info.constants_read == {0, 1, 2, 3, 4, 5}
    assert info.outputs_written[Register(R.TEXCOORD_OUT, 1)] == WriteMask.parse("x")
