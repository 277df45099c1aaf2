"""Conformance against Wine's data (tests/conformance): its assembler vectors (text → exact
DWORDs, dlls/d3dcompiler_43/tests/asm.c) and the token lists of its d3d9 visual tests.

* every vector whose text the front end reads assembles to exactly its DWORDs (vectors in a
  model the parser does not read yet are skipped, by name);
* every vector's DWORDs and every visual token list decode and re-encode to the same DWORDs
  (decoding needs no parser: it works for every model today);
* a decoded program equals the program parsed from the text stored with it.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

import ps2asm
from ps2asm.bytecode import decode, encode_program
from ps2asm.diagnostics import ShaderError
from ps2asm.ir import Dst

DATA = Path(__file__).resolve().parents[1] / "conformance"
WINE_ASM = json.loads((DATA / "wine_asm" / "cases.json").read_text(encoding="utf-8"))
VECTORS = WINE_ASM["assemble"]
VISUAL = [(case["id"], stage, case[stage], case[f"{stage}_tokens"])
          for name in ("cases.json", "cases_sm1_sm3.json")
          for case in json.loads((DATA / "wine_visual" / name).read_text("utf-8"))["cases"]
          for stage in ("vs", "ps") if case[f"{stage}_tokens"]]
# Vectors the IR cannot hold yet, with the reason (each must fail the way named here).
DST_RELATIVE = "relative" in Dst.__dataclass_fields__
NOT_IN_IR = {} if DST_RELATIVE else {
    "vs_3_0-6": "o[a0.x + 12]: relative addressing of a destination (Dst.relative, sm3)"}


def words(hex_words: list[str]) -> list[int]:
    return [int(w, 16) for w in hex_words]


def parsed_or_skip(text: str, name: str) -> ps2asm.Shader:
    try:
        return ps2asm.parse(text, name, validate=False)
    except ShaderError as exc:
        rules = {d.rule for d in exc.diagnostics}
        if rules & {"unsupported-profile", "preprocessor"}:  # models / #directives to come
            pytest.skip(f"the front end does not read this yet: {exc.diagnostics[0].message}")
        raise


def test_the_data_is_all_there():
    assert len(VECTORS) == 184
    assert len(VISUAL) == 57 + 157  # 39 + 109 cases, some with both stages


@pytest.mark.parametrize("vector", VECTORS, ids=[v["id"] for v in VECTORS])
def test_wine_vector_assembles_to_its_dwords(vector):
    shader = parsed_or_skip(vector["text"], vector["id"])
    if vector["id"] in NOT_IN_IR:
        pytest.skip(NOT_IN_IR[vector["id"]])
    got = shader.to_bytecode()
    assert got.hex(" ", 4) == b"".join(w.to_bytes(4, "little") for w in words(
        vector["dwords"])).hex(" ", 4)


@pytest.mark.parametrize("vector", VECTORS, ids=[v["id"] for v in VECTORS])
def test_wine_vector_decodes_and_reencodes(vector):
    tokens = words(vector["dwords"])
    if vector["id"] in NOT_IN_IR:
        with pytest.raises(ShaderError, match="not in the IR yet"):
            decode(tokens, vector["id"])
        return
    decoded = decode(tokens, vector["id"])
    assert decoded.program.profile.value == vector["profile"]
    assert encode_program(decoded.program, decoded.comments) == tokens


@pytest.mark.parametrize("vector", VECTORS, ids=[v["id"] for v in VECTORS])
def test_wine_vector_decodes_to_the_parsed_program(vector):
    shader = parsed_or_skip(vector["text"], vector["id"])
    if vector["id"] in NOT_IN_IR:
        pytest.skip(NOT_IN_IR[vector["id"]])
    assert ps2asm.from_bytecode(words(vector["dwords"]), validate=False).program == \
        shader.program


@pytest.mark.parametrize("case", VISUAL, ids=[f"{c[0]}:{c[1]}" for c in VISUAL])
def test_visual_tokens_decode_and_reencode(case):
    _, _, _, hex_words = case
    tokens = words(hex_words)
    decoded = decode(tokens)
    assert encode_program(decoded.program, decoded.comments) == tokens
    shader = ps2asm.from_bytecode(tokens, validate=False)
    assert ps2asm.from_bytecode(shader.to_bytecode(), validate=False).program == shader.program


@pytest.mark.parametrize("case", VISUAL, ids=[f"{c[0]}:{c[1]}" for c in VISUAL])
def test_visual_text_parses_to_the_decoded_program(case):
    name, stage, text, hex_words = case
    shader = parsed_or_skip(text, f"{name}:{stage}")
    assert ps2asm.from_bytecode(words(hex_words), validate=False).program == shader.program
