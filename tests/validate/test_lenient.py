"""lenient=True: the rules of LENIENT_RULES become warnings; every other rule still fails."""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.diagnostics import Severity
from ps2asm.validate import LENIENT_RULES

from .cases import CASES, ps, strip_marker

LENIENT_CASES = [(rule, bad) for rule, _, bad in CASES if rule in LENIENT_RULES]


def test_every_lenient_rule_has_a_case():
    assert {rule for rule, _ in LENIENT_CASES} == set(LENIENT_RULES)


@pytest.mark.parametrize("rule,bad", LENIENT_CASES, ids=[r for r, _ in LENIENT_CASES])
def test_lenient_turns_rule_into_warning(rule, bad):
    text, at = strip_marker(bad)
    with pytest.raises(ps2asm.ShaderError):
        ps2asm.parse(text)
    shader = ps2asm.parse(text, lenient=True)
    warnings = shader.info.warnings
    assert {w.rule for w in warnings} == {rule}  # (label-range: at the call and the label)
    assert all(w.severity is Severity.WARNING for w in warnings)
    assert warnings[0].span.start == at
    assert shader.info.lenient


@pytest.mark.parametrize("rule,good,bad", [c for c in CASES if c[0] not in LENIENT_RULES][:12],
                         ids=[c[0] for c in CASES if c[0] not in LENIENT_RULES][:12])
def test_lenient_keeps_other_rules(rule, good, bad):
    text, _ = strip_marker(bad)
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(text, lenient=True)
    assert rule in [d.rule for d in err.value.diagnostics]
    assert all(d.severity is Severity.ERROR for d in err.value.diagnostics)


def test_strict_program_has_no_warnings():
    assert ps2asm.parse(ps("mov r0, c0"), lenient=True).info.warnings == ()


def test_shipped_shaders_validate_strictly(root):
    for path in sorted((root / "shaders").glob("*.[pv]sh")):
        shader = ps2asm.load(path)
        assert shader.info.warnings == (), path.name
