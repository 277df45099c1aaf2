"""The SM1 validator: every case of cases_sm1.py passes (good) or fails with its rule at its
marker (bad), the SM1 rules have cases, and diagnostics are located and named."""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.validate import RULES

from .cases import strip_marker
from .cases_sm1 import SM1_CASES, SM1_RULES

IDS = [f"{rule}-{k}" for k, (rule, _, _) in enumerate(SM1_CASES)]


def test_every_sm1_rule_has_a_case():
    assert set(SM1_RULES) <= {rule for rule, _, _ in SM1_CASES}
    assert set(SM1_RULES) <= set(RULES)
    assert {rule for rule, _, _ in SM1_CASES} <= set(RULES)


@pytest.mark.parametrize("rule,good,bad", SM1_CASES, ids=IDS)
def test_good_sm1_program_passes(rule, good, bad):
    assert ps2asm.parse(good, f"{rule}-good").info is not None


@pytest.mark.parametrize("rule,good,bad", SM1_CASES, ids=IDS)
def test_bad_sm1_program_names_its_rule_where_the_marker_is(rule, good, bad):
    text, at = strip_marker(bad)
    shader = ps2asm.parse(text, f"{rule}-bad", validate=False)
    with pytest.raises(ps2asm.ShaderError) as err:
        shader.validated()
    hits = [d for d in err.value.diagnostics if d.rule == rule]
    assert hits, f"no {rule} diagnostic in:\n{err.value}"
    assert at in [d.span.start for d in hits if d.span is not None], str(err.value)
    rendered = str(err.value)
    assert f"{rule}-bad:" in rendered and f"[{rule}]" in rendered and "^" in rendered


def test_a_diagnostic_reads_file_line_column_caret_and_rule():
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse("ps_1_3\nmov r0, v0\n+mov r0.rgb, v1\n", "pair.psh")
    assert str(err.value).splitlines() == [
        "pair.psh:3:2: error: a co-issued pair writes .rgb in one instruction and .a in the "
        "other [coissue]",
        "    +mov r0.rgb, v1",
        "     ^~~",
    ]


def test_sm2_profiles_keep_their_rules():
    # the SM1 forms stay refused in SM2 by the parser, as before
    for text, rule in [("ps_2_0\nadd r0.rgb, r0, r1\n+add r0.a, r0, v1\n", "coissue"),
                       ("ps_2_0\nmov r2, 1 - r0\n", "foreign-modifier"),
                       ("ps_2_0\nmov_x2 r0, r1\n", "foreign-modifier"),
                       ("ps_2_0\nmov r0, r1_bx2\n", "foreign-modifier")]:
        with pytest.raises(ps2asm.ShaderError) as err:
            ps2asm.parse(text, validate=False)
        assert [d.rule for d in err.value.diagnostics] == [rule], text


def test_ps_1_4_phase_budgets_are_per_phase():
    # "ps_1_4": 6 texture + 8 arithmetic instructions in each phase
    half = ["texld r0, t0"] * 6 + ["mov r1, r0"] * 8
    text = "ps_1_4\n" + "\n".join(half + ["phase"] + half) + "\n"
    info = ps2asm.parse(text).info
    assert (info.texture_slots, info.arithmetic_slots) == (12, 16)


def test_a_coissued_pair_costs_one_slot():
    # "ps_1_x": "arithmetic instructions can be paired ... in a single slot"
    pairs = []
    for _ in range(8):
        pairs += ["mov r0.rgb, v0", "+mov r0.a, v1"]
    assert ps2asm.parse("ps_1_1\n" + "\n".join(pairs) + "\n").info.arithmetic_slots == 8


def test_vs_1_1_counts_its_128_slots():
    # "Instructions - vs_1_1": 128 slots; exp costs 10 there
    ok = "vs_1_1\n" + "exp r0, v0.x\n" * 12 + "mov r0, v0\n" * 8
    assert ps2asm.parse(ok).info.arithmetic_slots == 128
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(ok + "mov r1, v0\n")
    assert [d.rule for d in err.value.diagnostics] == ["slot-limit"]
