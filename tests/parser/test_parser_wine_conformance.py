"""Wine's assembler vectors (tests/conformance/wine_asm): what must parse, what is refused.

Every ``assemble`` case of a profile the parser reads is text the native assembler takes, so
it must parse (validation off: Wine assembles with D3DCOMPILE_SKIP_VALIDATION, and
vs_2_0-9/-10/-11 would not validate; the SM3/2_x ones are checked further in
test_sm3_parse.py).  Every case of another profile must give the unsupported-profile
diagnostic, located on its version line, and nothing else (never a crash or a syntax error).
"""
from __future__ import annotations

import pytest
from _parser_cases import SUPPORTED, wine_assemble, wine_cases

import ps2asm

# Cases whose profile field we read differently: none.  (The preproc-* cases are tagged
# vs_1_1 by their version line; ours is the same reading, so they count as vs_1_1.)
RECLASSIFIED: dict[str, str] = {}
ORDER = ("vs_1_1", "vs_2_0", "vs_2_x", "vs_3_0", "ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4",
         "ps_2_0", "ps_2_x", "ps_3_0")  # the listing order of the refusal message


def test_the_vectors_are_there(conformance):
    data = wine_cases()
    assert (conformance / "wine_asm" / "cases.json").is_file()
    counts = {}
    for case in data["assemble"]:
        counts[case["profile"]] = counts.get(case["profile"], 0) + 1
    # The counts in the data's README: 30 vs_2_0 and 11 ps_2_0 of 184 assemble cases.
    assert (counts["vs_2_0"], counts["ps_2_0"], len(data["assemble"])) == (30, 11, 184)


@pytest.mark.parametrize("case", wine_assemble(supported=True), ids=lambda c: c["id"])
def test_supported_cases_parse(case):
    shader = ps2asm.parse(case["text"], validate=False)
    assert shader.profile.value == case["profile"]
    # One IR statement per non-version source statement (each case is one per line).
    lines = [ln for ln in case["text"].splitlines()[1:]
             if ln.strip() and not ln.lstrip().startswith(("//", ";"))]
    assert len(shader.program.statements) == len(lines)


@pytest.mark.parametrize("case", wine_assemble(supported=False), ids=lambda c: c["id"])
def test_other_profiles_are_refused_by_name(case):
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(case["text"], validate=False)
    (diag,) = info.value.diagnostics
    profile = RECLASSIFIED.get(case["id"], case["profile"])
    assert diag.rule == "unsupported-profile"
    assert diag.message == (f"profile '{profile}' is not supported yet "
                            f"(ps2asm reads {', '.join(p for p in ORDER if p in SUPPORTED)})")
    written = diag.span.source.text[diag.span.start:diag.span.end]  # preprocessed or not
    assert written.lower().replace(".", "_") == profile


# must_fail cases of our profiles that the parser alone already refuses (validation off);
# the rest of the must_fail half belongs to the validator's tests.
PARSER_REFUSES = {
    "failure-2": "coissue", "failure-11": "foreign-modifier", "failure-17": "foreign-modifier",
    "failure-18": "swizzle", "failure-19": "swizzle", "failure-20": "swizzle",
    "failure-21": "write-mask", "failure-34": "relative-address",
    "failure-35": "relative-address", "failure-36": "relative-address",
    "failure-43": "foreign-instruction", "failure-44": "syntax", "failure-46": "number",
}


@pytest.mark.parametrize("case", [c for c in wine_cases()["must_fail"]
                                  if c["id"] in PARSER_REFUSES], ids=lambda c: c["id"])
def test_syntax_failures_are_refused_by_the_parser(case):
    assert case["profile"] in SUPPORTED
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(case["text"], validate=False)
    assert [d.rule for d in info.value.diagnostics] == [PARSER_REFUSES[case["id"]]]
