"""Wine's assembler vectors (tests/conformance/wine_asm/cases.json) for vs_2_0 / ps_2_0.

* every ``must_fail`` case is rejected by parsing or validation with located diagnostics
  (no exceptions to list: all of them are refused);
* ``assemble`` cases are syntax tests run with validation skipped: most are fragments
  without the required output, so only one of them is a complete, valid shader; the ones
  Wine or sm2-reference.md mark invalid fail validation with the rule that says why.
"""
from __future__ import annotations

import json

import pytest

import ps2asm

PROFILES = ("vs_2_0", "ps_2_0")


def _cases(conformance, kind):
    data = json.loads((conformance / "wine_asm" / "cases.json").read_text())
    return [c for c in data[kind] if c["profile"] in PROFILES]


@pytest.fixture(scope="module")
def assemble(conformance):
    return {c["id"]: c for c in _cases(conformance, "assemble")}


def test_must_fail_cases_are_rejected(conformance):
    cases = _cases(conformance, "must_fail")
    assert len(cases) == 13  # README: vs_2_0 7 + ps_2_0 6
    for case in cases:
        with pytest.raises(ps2asm.ShaderError) as err:
            ps2asm.parse(case["text"], case["id"])
        diags = err.value.diagnostics
        assert diags, case["id"]
        assert all(d.span is not None for d in diags), case["id"]


def _rules(text: str, **kw) -> set[str]:
    try:
        ps2asm.parse(text, **kw)
    except ps2asm.ShaderError as err:
        return {d.rule for d in err.diagnostics}
    return set()


def test_assemble_cases_parse(assemble):
    assert len(assemble) == 41  # README: vs_2_0 30 + ps_2_0 11
    for case in assemble.values():
        ps2asm.parse(case["text"], case["id"], validate=False)


def test_how_many_assemble_cases_validate(assemble):
    valid = sorted(i for i, c in assemble.items() if not _rules(c["text"]))
    # The only complete shader: it writes oC0 (and oC1 after it) from constants.
    # Every other case lacks oPos/oC0 or reads unwritten/undeclared registers.
    assert valid == ["ps_2_0-7"]


@pytest.mark.parametrize("case_id,rules", [
    ("vs_2_0-11", {"constant-read-port"}),  # Wine: "would not pass runtime validation"
    ("vs_2_0-9", {"address-swizzle"}),  # c0[a0]: full-swizzle index (§1.6: treat as error)
    ("vs_2_0-10", {"address-swizzle"}),  # c0[a0.xyww]
    ("vs_2_0-29", {"label-range"}),  # l2047: vs_2_0 labels are l0-l15
    ("vs_2_0-16", {"write-mask"}),  # crs cannot write .w (§5.4)
    ("vs_2_0-18", {"register-type", "replicate-swizzle", "write-mask"}),  # sincos r0, r1, r2, r3
    ("vs_2_0-19", {"replicate-swizzle"}),  # pow r0, r1, r2
    ("vs_2_0-3", {"uninitialized-address"}),  # a0 never written by mova
    ("ps_2_0-4", {"undeclared-register"}),  # t0 without dcl
    ("ps_2_0-8", {"missing-output"}),  # oDepth alone: oC0 must be written
])
def test_invalid_assemble_cases_fail_validation(assemble, case_id, rules):
    assert rules <= _rules(assemble[case_id]["text"])


def test_lenient_relaxes_only_the_wine_extensions(assemble):
    # c0[a0] is accepted by lenient; the unwritten a0 and the missing oPos still fail.
    assert _rules(assemble["vs_2_0-9"]["text"], lenient=True) == \
        {"uninitialized-address", "missing-output"}
