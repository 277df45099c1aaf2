"""Whatever the text, parsing raises ShaderError or nothing: never a raw Python exception.

Inputs: random bytes, random text over the assembly's own alphabet, and random character-
and token-level mutations of valid shaders (the shipped ones, Wine's, the edge cases).  Each
input goes through ``parse(validate=False)`` and, when that succeeds, ``validate=True`` too.
"""
from __future__ import annotations

import re
from pathlib import Path

from _parser_cases import EDGE_CASES, wine_assemble
from hypothesis import given
from hypothesis import strategies as st

import ps2asm

SHADERS = [p.read_text() for p in sorted((Path(__file__).resolve().parents[2] / "shaders")
                                         .glob("*.[pv]sh"))]
CORPUS = SHADERS + list(EDGE_CASES.values()) + [c["text"] for c in wine_assemble(True)]
TOKEN = re.compile(r"\s+|//[^\n]*|[A-Za-z_][A-Za-z0-9_]*|\d+\.?\d*(e[-+]?\d+)?f?|\.[a-z]*|.",
                   re.I | re.S)
SNIPPETS = ["r0", "c[", "a0.x", "aL", "+", "-", "!", ",", ".xyzw", ".", "[", "]", "(p0)", "1 -",
            "_sat", "_pp", "_x2", "dcl_2d", "def", "defi", "defb", "true", "nan", "-inf",
            "1e-6", "1.0f", "\n", "\r\n", "/*", "*/", "//", ";", "#line 1", "ps_2_0", "vs.2.0",
            "ps_1_4", "texld", "m4x4", "oPos", "oC0", "v[", "c4[2]", "\\", "\t", "\x00", "é",
            "9" * 30, "4294967296"]
ALPHABET = list("vpsrctoiblPOSDCTaLdx_2013.,[]+-!#;/*()\n \t\r") + ["\x00", "\u00e9"]


def check(text: str) -> None:
    try:
        ps2asm.parse(text, "<fuzz>", validate=False)
    except ps2asm.ShaderError as exc:
        assert exc.diagnostics and all(d.message for d in exc.diagnostics)
        str(exc)  # rendering must not fail either
        return
    try:
        ps2asm.parse(text, "<fuzz>", validate=True)
    except ps2asm.ShaderError as exc:
        str(exc)


@given(st.binary(max_size=200))
def test_random_bytes(data):
    check(data.decode("latin-1"))
    check(data.decode("utf-8", errors="replace"))


@given(st.sampled_from(["", "ps_2_0\n", "vs_2_0\n"]),
       st.text(alphabet=st.sampled_from(ALPHABET), max_size=120))
def test_random_text_over_the_alphabet(prefix, text):
    check(prefix + text)


@given(st.sampled_from(CORPUS), st.lists(st.tuples(st.sampled_from(["delete", "insert",
                                                                   "replace"]),
                                                  st.floats(0, 1), st.integers(1, 8),
                                                  st.sampled_from(SNIPPETS)),
                                        min_size=1, max_size=4))
def test_character_mutations_of_valid_shaders(text, edits):
    for kind, where, length, snippet in edits:
        at = int(where * len(text))
        if kind == "delete":
            text = text[:at] + text[at + length:]
        elif kind == "insert":
            text = text[:at] + snippet + text[at:]
        else:
            text = text[:at] + snippet + text[at + len(snippet):]
    check(text)


@given(st.sampled_from(CORPUS), st.lists(st.tuples(st.sampled_from(["drop", "repeat", "swap",
                                                                   "insert"]),
                                                  st.floats(0, 1), st.sampled_from(SNIPPETS)),
                                        min_size=1, max_size=4))
def test_token_mutations_of_valid_shaders(text, edits):
    tokens = [m.group(0) for m in TOKEN.finditer(text)]
    for kind, where, snippet in edits:
        if not tokens:
            break
        i = int(where * (len(tokens) - 1))
        if kind == "drop":
            del tokens[i]
        elif kind == "repeat":
            tokens.insert(i, tokens[i])
        elif kind == "swap" and i + 1 < len(tokens):
            tokens[i], tokens[i + 1] = tokens[i + 1], tokens[i]
        else:
            tokens.insert(i, snippet)
    check("".join(tokens))


def test_huge_numbers_are_diagnostics_not_hangs():
    for text in ["vs_2_0\ndef c0, 1e999999999, 0, 0, 0\n", "vs_2_0\ndefi i0, " + "9" * 5000 +
                 ", 0, 0, 0\n", "vs_2_0\nmov r0, c[" + "9" * 5000 + "]\n",
                 "vs_2_0\nmov r" + "9" * 5000 + ", c0\n",
                 "vs_2_0\ndef c0, 16777217." + "0" * 5000 + "1, 0, 0, 0\n"]:
        check(text)
