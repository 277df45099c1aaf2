"""The SM1 rule table (vs_1_1, ps_1_1-ps_1_4): for each rule the SM1 validator checks, a
program that passes and one that breaks it, ``@`` marking where the diagnostic starts (see
cases.py).  The expectations come from the D3D9 assembly reference pages named beside each
case (learn.microsoft.com, windows/win32/direct3dhlsl), not from the validator.
"""
from __future__ import annotations


def v11(*lines: str) -> str:
    return "\n".join(("vs_1_1",) + lines) + "\n"


def p11(*lines: str) -> str:
    return "\n".join(("ps_1_1",) + lines) + "\n"


def p13(*lines: str) -> str:
    return "\n".join(("ps_1_3",) + lines) + "\n"


def p14(*lines: str) -> str:
    return "\n".join(("ps_1_4",) + lines) + "\n"


# the rules only the SM1 validator has (the others are shared with SM2's table, cases.py)
SM1_RULES = ("constant-range", "result-shift", "coissue", "texture-register", "texture-order",
             "phase", "cnd-condition")

SM1_CASES = [
    # rules only SM1 has
    # "def - ps": ps_1_x constants in [-1, 1]
    ("constant-range", p11("def c0, 1, -1, 0.5, 0", "mov r0, c0"),
     p11("@def c0, 1.5, 0, 0, 0", "mov r0, c0")),
    # "Instruction Modifiers (ps_1_x)": _d4 is ps_1_4 only; _x4 is in every ps_1_x
    ("result-shift", p11("mov_x4 r0, v0"), p11("@mov_d4 r0, v0")),
    # "ps_1_x": an rgb and an alpha instruction share a slot
    ("coissue", p11("mov r0.rgb, v0", "+mov r0.a, v1"), p11("mov r0.rgb, v0", "+@mov r0.rgb, v1")),
    # texreg2ar - ps: "tex t(n); texreg2ar t(m), t(n) where m > n"
    ("texture-register", p11("tex t0", "texreg2ar t1, t0", "mov r0, t1"),
     p11("tex t0", "texreg2ar t1, t0", "mov @t0, v0")),
    ("texture-order", p11("tex t0", "mov r0, t0"), p11("mov r0, v0", "@tex t0")),
    # phase - ps: one transition; bem - ps: phase 1 only
    ("phase", p14("texld r0, t0", "phase", "mov r0, r0"),
     p14("texld r0, t0", "phase", "mov r0, r0", "@phase")),
    # cnd - ps: "src0 ... must be r0.a" in 1_1 to 1_3
    ("cnd-condition", p11("mov r0.a, v0", "cnd r0, r0.a, v0, v1"),
     p11("mov r0, v0", "cnd r0, @r1.a, v0, v1")),
    # shared rules, SM1 forms
    ("instruction-profile", p13("cmp r0, v0, v1, c0"), p11("@cmp r0, v0, v1, c0")),
    ("register-index", p14("mov r0, r5"), p13("mov r0, @r5")),  # r0-r5 in 1_4, r0-r1 before
    ("register-index", p13("tex t3"), p13("tex @t5")),
    ("register-type", p13("add r0, r1, r0"), p13("add @oC0, r0, r1")),
    ("register-type", v11("mov r0, c0"), v11("mov r0, @s0")),
    ("source-modifier", p14("texld r0, t0", "mov r1, r0_x2"), v11("mov r2, @r1_x2")),
    ("source-modifier", p14("phase", "texld r5, r2_dz"), p14("phase", "texld r5, @-r2_dz")),
    ("source-modifier", p13("mov r0, 1 - v0"), v11("mov r2, @r1_abs")),
    ("address-swizzle", v11("mov r0, c0[a0.x]"), v11("mov r0, @c0[a0]")),
    ("address-write", v11("mov a0.x, c0.x"), v11("mov @a0, c0")),
    ("relative-addressing", v11("mov r0, c[a0.x + 2]"), p11("mov r0, @c[a0.x + 2]")),
    # "Destination Register Write Mask (ps_1_x)": .rgb, .a or all in 1_1-1_3
    ("write-mask", p14("mov r0.xy, v0"), p11("mov @r0.xy, v0")),
    ("write-mask", p14("bem r1.rg, c0, r0", "phase", "mov r0, r1"),
     p14("bem @r1, c0, r0", "phase", "mov r0, r1")),
    # "Source Register Selectors (ps_1_x)": .a (and .b) replicate before 1_4
    ("ps-swizzle", p11("mov r0, v0.a"), p11("mov r0, @v0.g")),
    ("replicate-swizzle", v11("rcp r0, v0.x"), v11("rcp r0, @v0")),
    # texld - ps_1_4: an r# source is a phase-2 dependent read
    ("dependent-read", p14("texld r0, t0", "phase", "texld r1, r0"),
     p14("texld r1, @r0", "phase", "mov r0, r1")),
    ("slot-limit", p11(*["mov r0, v0"] * 8), p11(*["mov r0, v0"] * 8, "@mov r0, v0")),
    ("slot-limit", p14(*["texld r0, t0"] * 6), p14(*["texld r0, t0"] * 6, "@texld r0, t0")),
    ("declaration", v11("dcl_position v0", "mov r0, v0"), p11("@dcl t0", "mov r0, v0")),
    ("duplicate-declaration", v11("dcl_position v0", "dcl_normal v1"),
     v11("dcl_position v0", "@dcl_normal v0")),
    ("definition-profile", v11("def c0, 1, 2, 3, 4"), v11("@defi i0, 1, 2, 3, 4")),
    ("saturate", p11("mov_sat r0, v0"), v11("@mov_sat r0, v0")),
    ("partial-precision", p11("mov r0, v0"), p11("@mov_pp r0, v0")),
    ("destination-temp", p14("phase", "texdepth r5"), p14("phase", "texdepth @r4")),
    ("statement-order", p11("def c0, 1, 1, 1, 1", "mov r0, c0"),
     p11("mov r0, v0", "@def c0, 1, 1, 1, 1")),
]
