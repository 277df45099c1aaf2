"""The SM3/2_x rule table: for each rule of validate/sm3.py, a program that passes and one that
breaks it (``@`` marks where the diagnostic must start, as in cases.py).  Expectations come
from the D3D9 reference pages named beside each case, not from the validator."""
from __future__ import annotations


def ps3(*lines: str) -> str:
    return "\n".join(("ps_3_0",) + lines + ("mov oC0, c0",)) + "\n"


def vs3(*lines: str) -> str:
    return "\n".join(("vs_3_0", "dcl_position o0") + lines + ("mov o0, c0",)) + "\n"


SM3_CASES: list[tuple[str, str, str]] = [
    # "Registers - ps_3_0": no t#; texture coordinates arrive in v# declared with a usage
    ("register-type", ps3("dcl_texcoord0 v1", "dcl_2d s0", "texld r0, v1, s0"),
     ps3("dcl_2d s0", "texld r0, @t1, s0")),
    # vs_3_0 outputs o0-o11, inputs v0-v15 ("Registers - vs_3_0")
    ("register-index", vs3("dcl_texcoord0 o11", "mov o11, c0"),
     vs3("dcl_texcoord0 o11", "mov @o12, c0")),
    # ps_3_0 indexes v# by aL only ("Registers - ps_3_0", input register, relative addressing)
    ("relative-addressing", ps3("defi i0, 2, 0, 1, 0", "dcl_texcoord0 v0", "dcl_texcoord1 v1",
                                "mov r0, c0", "loop aL, i0", "add r0, r0, v0[aL]", "endloop"),
     ps3("dcl_texcoord0 v0", "mova a0.x, c0", "mov r0, @v0[a0.x]")),
    # aL is valid only inside loop...endloop ("loop - vs / ps")
    ("loop-counter-scope", vs3("defi i0, 2, 0, 1, 0", "loop aL, i0", "mov r0, c0[aL]",
                               "endloop"),
     vs3("mov r0, @c0[aL]")),
    # ps_3_0 v# need a usage dcl ("dcl_usage input register (sm3 - ps asm)")
    ("declaration", ps3("dcl_color0 v0", "mov r0, v0"), ps3("@dcl v0", "mov r0, v0")),
    ("undeclared-register", ps3("dcl vPos.xy", "mov r0, vPos"), ps3("mov r0, @vPos")),
    # every temp component is written before it is read (in program order, see sm3.py)
    ("uninitialized-temp", vs3("mov r0.xy, c0", "mov r0.zw, c1", "add r1, r0, c0"),
     vs3("mov r0.xy, c0", "add r1, @r0, c0")),
    ("duplicate-declaration", vs3("dcl_2d s0"), vs3("dcl_2d s0", "@dcl_cube s0")),
    ("sampler-dimension", vs3("dcl_2d s1"), vs3("@dcl s1")),
    # the 2_x caps: dsx/dsy need D3DPS20CAPS_GRADIENTINSTRUCTIONS (ps_2_b lacks it)
    ("caps", "ps_2_x\ndef c0, 1, 1, 1, 1\nmov r1, c0\ndsx r0, r1\nmov oC0, r0\n",
     "ps_2_x\ndef c0, 1, 1, 1, 1\nmov r1, c0\n(@p0) mov r0, r1\nmov oC0, r0\n"),
    # flow instructions are not predicated ("Predicate register")
    ("predication", ps3("setp_gt p0, c0, c1", "(p0) add r0, c0, c1"),
     ps3("defi i0, 1, 0, 0, 0", "setp_gt p0, c0, c1", "rep i0", "(@p0) break", "endrep")),
    # if_comp nests up to 24 deep in ps_3_0 ("Flow Control Limitations")
    ("flow-depth", ps3(*(["if_lt c0.x, c1.x"] * 24 + ["endif"] * 24)),
     ps3(*(["if_lt c0.x, c1.x"] * 24 + ["@if_lt c0.x, c1.x"] + ["endif"] * 25))),
    # rep/loop nest 4 deep in vs_3_0
    ("loop-nesting", vs3("defi i0, 2, 0, 1, 0", *(["rep i0"] * 4 + ["endrep"] * 4)),
     vs3("defi i0, 2, 0, 1, 0", *(["rep i0"] * 4 + ["@rep i0"] + ["endrep"] * 5))),
    ("flow-balance", vs3("defi i0, 2, 0, 1, 0", "rep i0", "break", "endrep"),
     vs3("@break")),
    ("label-undefined", vs3("call l1", "ret", "label l1", "ret"),
     vs3("call @l2", "ret", "label l1", "ret")),
    ("label-duplicate", vs3("call l1", "ret", "label l1", "ret"),
     vs3("call l1", "ret", "label l1", "ret", "@label l1", "ret")),
    ("label-placement", vs3("call l1", "ret", "label l1", "ret"),
     vs3("call l1", "mov r0, c0", "@label l1", "ret")),
    # p0 takes a replicate swizzle as a source of if/callnz/breakp
    ("replicate-swizzle", ps3("setp_gt p0, c0, c1", "if p0.x", "endif"),
     ps3("setp_gt p0, c0, c1", "if @p0.xy", "endif")),
    # _abs is a 3_0 modifier; not on a sampler
    ("source-modifier", ps3("dcl_2d s0", "add r0, c0_abs, -c1_abs"),
     "vs_2_x\nmov r0, @c0_abs\nmov oPos, r0\n"),
    ("partial-precision", ps3("add_pp r0, c0, c1"), vs3("@add_pp r0, c0, c1")),
    ("saturate", vs3("add_sat r0, c0, c1"), vs3("@frc_sat r0, c0")),
    ("vs-saturate", "vs_2_x\nadd r0, c0, c1\nmov oPos, r0\n",
     "vs_2_x\n@add_sat r0, c0, c1\nmov oPos, r0\n"),
    ("instruction-profile", vs3("dcl_2d s0", "texldl r0, c0, s0"),
     vs3("@dsx r0, c0")),
    ("destination-temp", ps3("dcl_2d s0", "mov r1, c0", "texldl r0, r1, s0"),
     ps3("dcl_2d s0", "mov r1, c0", "texldl @oC1, r1, s0")),
    ("address-write", vs3("mova a0.x, c0.x"), vs3("mov @a0.x, c0.x")),
    ("address-swizzle", vs3("mova a0.x, c0.x", "mov r0, c1[a0.x]"),
     vs3("mova a0, c0", "mov r0, @c1[a0.xy]")),
    ("write-mask", vs3("sincos r0.xy, c0.x"), vs3("sincos @r0.xz, c0.x")),
    ("definition-register", vs3("defi i0, 1, 0, 0, 0"), vs3("@defi c0, 1, 0, 0, 0")),
    ("definition-range", ps3("defi i0, 255, 0, 1, 0"), ps3("@defi i0, 256, 0, 1, 0")),
    ("statement-order", vs3("def c0, 1, 1, 1, 1"), vs3("mov r0, c0", "@def c1, 1, 1, 1, 1")),
    ("centroid", ps3("dcl_texcoord0_centroid v0", "mov r0, v0"), ps3("@add_centroid r0, c0, c1")),
    ("no-swizzle", ps3("dcl_2d s0", "dcl_texcoord0 v0", "texld r0, v0, s0"),
     ps3("dcl_2d s0", "dcl_texcoord0 v0", "texld r0, v0, @s0.x")),
    ("ps-swizzle", "ps_2_x\nmov r0, c0.yxzw\nmov oC0, r0\n",
     "ps_2_x\nmov r0, @c0.yxzw\nmov oC0, r0\n"),
    ("slot-limit", "ps_2_x\n" + "mov r0, c0\n" * 511 + "mov oC0, r0\n",
     "ps_2_x\n" + "mov r0, c0\n" * 512 + "@mov oC0, r0\n"),
]

# Cases whose bad program is checked against other caps than the default (the widest).
CAPS_FOR_BAD = {"caps": "ps_2_b", "ps-swizzle": "ps_2_b", "flow-depth": None}
