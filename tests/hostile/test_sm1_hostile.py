"""Hostile SM1 input: each is handled (exit 0 or 1, a located diagnostic, never a traceback)."""
from __future__ import annotations

import pytest

import ps2asm

CASES = {
    "many-shifts": "ps_1_4\nmov_x2_x4_x8_d2 r0, r1\n",
    "complement-of-bracket": "ps_1_3\nmov r0, 1 - c[a0.x]\n",
    "complement-number": "ps_1_3\nmov r0, 99999999999999999999 - r1\n",
    "coissue-first": "ps_1_1\n+mov r0.a, v0\n",
    "coissue-chain": "ps_1_1\nmov r0.rgb, v0\n+mov r0.a, v0\n+mov r0.a, v0\n",
    "coissue-texture": "ps_1_1\ntex t0\n+tex t1\n",
    "coissue-bad-line": "ps_1_1\n+\n",
    "suffix-on-destination": "ps_1_4\nmov r0_bx2, r1\n",
    "suffix-on-address": "vs_1_1\nmov r0, c[a0_bx2.x]\n",
    "suffix-twice": "ps_1_4\nmov r0, r1_bx2_bias\n",
    "phase-twice": "ps_1_4\nphase\nphase\nphase\n",
    "phase-in-1_1": "ps_1_1\nphase\n",
    "texld-no-operand": "ps_1_4\ntexld r0\n",
    "texld-sampler": "ps_1_4\ntexld r0, t0, s0\n",
    "texm-on-r": "ps_1_3\ntexm3x3pad r0, r1\n",
    "huge-register": "ps_1_3\ntex t99999999\n",
    "relative-t": "ps_1_3\nmov r0, t[a0.x]\n",
    "dz-vs": "vs_1_1\nmov r0, v0_dz\n",
    "def-nan": "ps_1_1\ndef c0, nan, inf, -inf, 0\nmov r0, c0\n",
    "dcl-ps": "ps_1_4\ndcl_2d s0\ndcl t0\n",
    "long-ps_1_1": "ps_1_1\n" + "+mov r0.a, v0\n" * 5000,
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_sm1_input_gets_located_diagnostics(name):
    try:
        ps2asm.parse(CASES[name], f"{name}.psh")
    except ps2asm.ShaderError as err:
        assert err.diagnostics and all(d.span is not None for d in err.diagnostics)


def test_the_cli_handles_them_all(tmp_path, cli):
    paths = []
    for name, text in sorted(CASES.items()):
        paths.append(tmp_path / f"{name}.psh")
        paths[-1].write_text(text)
    outcome = cli(["check", *paths], timeout=120)  # conftest's run_cli
    # what conftest's assert_handled checks: exit 1, no traceback, no internal error
    assert outcome.returncode == 1, outcome.stderr[-2000:]
    assert "Traceback" not in outcome.stderr and "internal error" not in outcome.stderr
    assert outcome.stderr.count("error:") >= len(CASES) - 1
