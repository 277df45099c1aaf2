"""Every validator rule: one program that passes, one that fails with that rule at the
right place (the span starts where the case's '@' marker is)."""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.validate import LENIENT_RULES, RULES

from .cases import CASES, strip_marker
from .sm3_cases import SM3_CASES

# Rules that text cannot reach because the parser already refuses the form; they are
# tested on programs built in code (test_ir_rules.py).
IR_ONLY = {"operand-count", "definition-values"}


def test_every_rule_has_a_case():
    # the SM3/2_x rules have their cases in sm3_cases.py (test_sm3_rules.py runs them)
    covered = {rule for rule, _, _ in CASES + SM3_CASES}
    assert covered | IR_ONLY == set(RULES), sorted(set(RULES) - covered - IR_ONLY)


def test_lenient_rules_are_rules():
    assert set(LENIENT_RULES) <= set(RULES)
    assert len(set(LENIENT_RULES)) == len(LENIENT_RULES)


@pytest.mark.parametrize("rule,good,bad", CASES, ids=[c[0] for c in CASES])
def test_good_program_passes(rule, good, bad):
    shader = ps2asm.parse(good, f"{rule}-good")
    assert shader.info is not None


@pytest.mark.parametrize("rule,good,bad", CASES, ids=[c[0] for c in CASES])
def test_bad_program_names_rule_at_operand(rule, good, bad):
    text, at = strip_marker(bad)
    shader = ps2asm.parse(text, f"{rule}-bad", validate=False)  # it parses ...
    with pytest.raises(ps2asm.ShaderError) as err:
        shader.validated()  # ... and validation rejects it
    hits = [d for d in err.value.diagnostics if d.rule == rule]
    assert hits, f"no {rule} diagnostic in:\n{err.value}"
    starts = [d.span.start for d in hits if d.span is not None]
    line = text.count("\n", 0, at) + 1
    col = at - (text.rfind("\n", 0, at) + 1) + 1
    assert at in starts, (f"{rule} expected at {line}:{col}, got "
                          f"{[(d.span.line, d.span.column) for d in hits if d.span]}:\n"
                          f"{err.value}")
