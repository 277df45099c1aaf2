"""Inputs shared by the parser tests: the Wine vectors and the hand-written edge cases."""
from __future__ import annotations

import json
from pathlib import Path

CONFORMANCE = Path(__file__).resolve().parents[1] / "conformance"
WINE_CASES = CONFORMANCE / "wine_asm" / "cases.json"
# the profiles the parser reads (ir.profiles.ENGINE_SUPPORT["parser"])
SUPPORTED = ("vs_1_1", "vs_2_0", "ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4", "ps_2_0", "vs_2_x",
             "ps_2_x", "vs_3_0", "ps_3_0")
# cases of those profiles that need a C preprocessor (#line, #define) first
NEEDS_PREPROCESSOR = frozenset({"preproc-1", "preproc-2"})


def wine_cases() -> dict:
    # Missing data fails loudly through the `conformance` fixture; collection must not crash.
    if not WINE_CASES.is_file():
        return {"assemble": [], "must_fail": []}
    return json.loads(WINE_CASES.read_text())


def wine_assemble(supported: bool) -> list[dict]:
    return [c for c in wine_cases()["assemble"] if (c["profile"] in SUPPORTED) == supported
            and c["id"] not in NEEDS_PREPROCESSOR]


# Each shows a corner of the syntax; all must parse (validate=False) and round-trip.
EDGE_CASES = {
    "special-defs": "ps_2_0\ndef c0, nan, inf, -inf, -0\ndef c1, -0.0, 0., .5, -.87078515625\n"
                    "def c2, 1.0f, 1e-6, -1.5500992e-006f, 3.4028235e38\n"
                    "def c3, 1e-45, 1.17549435e-38, 16777217, 0.1\n",
    "rgba-letters": "ps_2_0\nmov r0.rgb, c0.bgra\nmov r1.ra, r0.xygb\nmov r2.xyb, c1.a\n",
    "relative": "vs_2_0\nmov r0, c[a0.x + 12]\nmov r1, c2[aL]\nmov r2, c[2 + a0.x + 12]\n"
                "mov r3, c4[2]\nmov r4, -c0[a0.w+5].x\nmov r5, c0[a0]\nmov r6, c0[a0.xyww]\n"
                "mov r7, c[aL + 3]\nmov r8, c[ 2 + 10 + 12 ]\n",
    "modifiers": "ps_2_0\ndcl_pp t0.xy\ndcl_centroid t1\ndcl_2d s0\ndcl_cube s1\ndcl_volume s2\n"
                 "texld_centroid r0, t0, s0\ntexld_pp_centroid r1, t1, s1\nadd_pp_sat r2, r0, r1\n"
                 "add_sat_pp r3, r0, -r1\nmul_sat r4, r0, r1\nmov_pp r5, r4\n",
    "vs-declarations": "vs_2_0\ndcl v0\ndcl_position v0\ndcl_texcoord1 v2\ndcl_normal12 v15\n"
                       "dcl_blendweight v3.xy\ndcl_color1 v4\ndcl_positiont v5\n",
    "flow": "vs_2_0\ndefi i0, - 1, 1, 10, 0\ndefb b0, true\ndefb b1, FALSE\nrep i0\nendrep\n"
            "loop aL, i0\nmov r0, c0[aL]\nendloop\nif !b0\nelse\nendif\ncallnz l0, !b0\n"
            "call l2047\nret\nlabel l0\nret\n",
    "every-opcode-vs": "vs_2_0\nnop\nmova a0.y, c0.z\nsub r0, r1, r2\nabs r0, r1\n"
                       "dp4 oPos, v0, c0\n"
                       "slt r0, r1, r2\nsge r0, r1, r2\nsgn r0, r1, r2, r3\nexpp r0, r1.x\n"
                       "logp r0, r1.y\nlit r0, r1\ndst r0, r1, r2\nsincos r0.xy, r1.x, c1, c2\n"
                       "m4x4 oPos, v0, c0\nm4x3 r0.xyz, v0, c0\nm3x4 r0, v0, c0\n"
                       "m3x3 r0.xyz, v0, c0\nm3x2 r0.xy, v0, c0\nmov oFog, r0.x\nmov oPts, r0.x\n"
                       "mov oD0, r0\nmov oT7.xy, r0\n",
    "every-opcode-ps": "ps_2_0\ndp2add r0, r1, r2, r3.x\ncmp r0, r1, r2, r3\nlrp r0, r1, r2, r3\n"
                       "frc r0, r1\nrcp r0, r1.w\nrsq r0, r1.x\nexp r0, r1.x\nlog r0, r1.x\n"
                       "pow r0, r1.x, r2.y\nnrm r0, r1\ncrs r0.xyz, r1, r2\nmin r0, r1, r2\n"
                       "max r0, r1, r2\ndp3 r0, r1, r2\nmad r0, r1, r2, r3\ntexldp r0, t0, s0\n"
                       "texldb r0, t0, s0\ntexkill r0\nmov oC3, r0\nmov oDepth, r0.x\n",
    "case-and-comments": "; listing header\r\n/* block\ncomment */ PS.2.0 // version\r\n"
                         "DCL_2D S0 ; c\nTEXLD R0, T0, S0\nMOV OC0, R0 /* inline */\n"
                         "Mov oDepth, r0.X\nDEFB B0, True\n",
    "empty-body": "vs_2_0",
}
