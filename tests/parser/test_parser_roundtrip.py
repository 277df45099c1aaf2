"""parse → print_program → parse gives an equal Program, and printing is a fixed point.

Program equality ignores spans and compares def values by their float32 bits (NaN equals
NaN, -0 differs from +0), so this checks every field the IR keeps.
"""
from __future__ import annotations

from pathlib import Path

import pytest
from _parser_cases import EDGE_CASES, wine_assemble

import ps2asm
from ps2asm.ir import print_program

SHADERS = sorted(p for p in (Path(__file__).resolve().parents[2] / "shaders").glob("*")
                 if p.suffix in (".psh", ".vsh"))


def round_trip(text: str, name: str = "<case>"):
    first = ps2asm.parse(text, name, validate=False).program
    printed = print_program(first)
    second = ps2asm.parse(printed, "<printed>", validate=False).program
    assert second == first, f"round trip changed the program:\n{printed}"
    assert print_program(second) == printed
    return first, printed


def test_the_shipped_shaders_exist():
    assert {p.name for p in SHADERS} >= {"hologram.psh", "hologram.vsh"}


@pytest.mark.parametrize("path", SHADERS, ids=lambda p: p.name)
def test_shipped_shaders(path):
    program, _ = round_trip(path.read_text(), str(path))
    assert program.statements


@pytest.mark.parametrize("case", wine_assemble(supported=True), ids=lambda c: c["id"])
def test_wine_cases(case):
    round_trip(case["text"], case["id"])


@pytest.mark.parametrize("name", sorted(EDGE_CASES))
def test_edge_cases(name):
    round_trip(EDGE_CASES[name], name)


def test_canonical_spellings():
    _, printed = round_trip("PS.2.0\nDCL_2D S0\nTEXLD_SAT_PP R0, T0, S0\nMOV OC0, R0.RGBA\n"
                            "mov odepth, r0.B\n")
    assert printed == ("ps_2_0\ndcl_2d s0\ntexld_pp_sat r0, t0, s0\nmov oC0, r0\n"
                       "mov oDepth, r0.z\n")
    _, printed = round_trip("vs_2_0\nmov OPOS, C[A0.X + 2]\nmov OFOG, r0.x\nmov OPTS, r0.x\n"
                            "mov OD1, r0\nmov OT3, c2[AL]\ndcl_TEXCOORD0 v1\n")
    assert printed == ("vs_2_0\nmov oPos, c2[a0.x]\nmov oFog, r0.x\nmov oPts, r0.x\n"
                       "mov oD1, r0\nmov oT3, c2[aL]\ndcl_texcoord v1\n")


def test_special_values_print_and_read_back():
    _, printed = round_trip("ps_2_0\ndef c0, nan, inf, -inf, -0\ndef c1, 1e-45, -.5, 1.0f, "
                            "3.4028235e38\n")
    assert printed.splitlines()[1:] == ["def c0, nan, inf, -inf, -0",
                                        "def c1, 1e-45, -0.5, 1, 3.4028235e38"]


def test_the_round_trip_corpus_uses_every_opcode():
    # every opcode of the profiles the parser reads (the others come with their front end)
    from ps2asm.ir import ENGINE_SUPPORT, INSTRUCTIONS
    texts = list(EDGE_CASES.values()) + [c["text"] for c in wine_assemble(supported=True)]
    seen = {ins.opcode for t in texts for ins in ps2asm.parse(t, validate=False).program
            .instructions}
    assert seen == {op for op, info in INSTRUCTIONS.items()
                    if any(info.available(p) for p in ENGINE_SUPPORT["parser"])}
