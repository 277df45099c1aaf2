"""Hostile SM3/2_x inputs: every one ends in time with a located diagnostic (exit 1) or a
clean result (exit 0), never a traceback or an internal error."""
from __future__ import annotations

import pytest

from .conftest import assert_handled, run_cli

HOSTILE = {
    "deep if_comp nesting": "ps_3_0\n" + "if_lt c0.x, c1.x\n" * 3000 + "endif\n" * 3000 +
                            "mov oC0, c0\n",
    "unclosed loops": "vs_3_0\ndefi i0, 1, 0, 1, 0\n" + "loop aL, i0\n" * 500,
    "stray closers": "ps_3_0\n" + "endloop\nelse\nendif\nbreakp p0.x\n" * 200,
    "predicate soup": "ps_3_0\n(p0) (p0) add r0, r0, r0\n(!!p0) mov r0, c0\n((p0)) mov r0, c0\n",
    "predicate on a dcl": "ps_3_0\n(p0) dcl_2d s0\n(p0) def c0, 1, 1, 1, 1\n",
    "relative on everything": "vs_3_0\nmov o[aL + a0.x], v[a0.x + aL]\nmov r0[aL], p0[aL]\n"
                              "mov o99999999[aL], c[aL + 99999999999]\n",
    "abs everywhere": "vs_3_0\nmov r0_abs_abs, r1_abs_abs\nmov r0, s0_abs\nmov r0, p0_abs\n",
    "comparison spellings": "vs_3_0\nif_xx r0.x, r1.x\nsetp_gt_lt p0, r0, r1\nif_gt\n"
                            "break_eq r0\nsetp_ge\nifc r0.x, r1.x\nbreakc r0.x, r1.x\n",
    "vPos and vFace abuse": "ps_3_0\ndcl_texcoord0 vPos\ndcl_2d vFace\nmov vFace, r0\n"
                            "mov oC0, vPos[aL]\n",
    "huge labels and calls": "ps_3_0\ncall l99999999\ncallnz l4294967296, !p0.x\nlabel l-1\n",
    "sincos shapes": "vs_3_0\nsincos r0.xy, r1.x, c0, c1\nsincos r0\nsincos\n",
    "texldd missing operands": "ps_3_0\ndcl_2d s0\ntexldd r0, v0, s0\ntexldd r0\n",
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_sm3_text_is_handled(name, tmp_path):
    path = tmp_path / "hostile.asm"
    path.write_text(HOSTILE[name])
    for command in (["check", path], ["check", "--caps", "ps_2_b", path], ["fmt", path]):
        outcome = run_cli(command, timeout=60)
        assert_handled(outcome)


@pytest.mark.parametrize("profile", ["vs_2_x", "ps_2_x"])
def test_hostile_2x_text_with_every_caps_preset(profile, tmp_path):
    path = tmp_path / "hostile.asm"
    path.write_text(f"{profile}\n" + "".join(HOSTILE.values()).replace("ps_3_0\n", "")
                    .replace("vs_3_0\n", ""))
    for caps in ("ps_2_a", "ps_2_b", "vs_2_a", "ps_2_x", "vs_2_x", "ps_2_max", "bogus"):
        outcome = run_cli(["check", "--caps", caps, path], timeout=60)
        # an unknown preset is argparse's usage error (exit 2); a preset of the other stage
        # is a located usage error (exit 1)
        assert_handled(outcome, expect=(2,) if caps == "bogus" else (0, 1))
