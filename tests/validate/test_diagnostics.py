"""All violations are reported, in source order, and render as the user sees them."""
from __future__ import annotations

import pytest

import ps2asm

from .cases import CASES, strip_marker

THREE_FAULTS = """ps_2_0
rcp r0, c0
add r1, c0, c1
mov oC0, r2
"""


def test_three_faults_give_three_diagnostics():
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(THREE_FAULTS, "three.psh")
    diags = err.value.diagnostics
    assert [(d.rule, d.span.line, d.span.column) for d in diags] == [
        ("replicate-swizzle", 2, 9), ("constant-read-port", 3, 13), ("uninitialized-temp", 4, 10)]


def test_faults_in_both_branches_and_subroutine_are_all_reported():
    text = """vs_2_0
defb b0, true
mov oPos, c0
if b0
rcp r0.x, c0
else
mov r1, r2
endif
call l0
ret
label l0
mov oT0, r3
ret
"""
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(text)
    assert [d.rule for d in err.value.diagnostics] == [
        "replicate-swizzle", "uninitialized-temp", "uninitialized-temp"]


SNAPSHOT_RULES = ("statement-order", "undeclared-register", "texture-coordinate-count",
                  "ps-swizzle", "constant-read-port", "source-modifier", "output-saturate",
                  "uninitialized-temp", "uninitialized-address", "dependent-read",
                  "flow-straddle", "label-undefined", "missing-output", "depth-write")


def test_rendered_diagnostics_snapshot(snapshot):
    bad = {rule: text for rule, _, text in CASES}
    parts = []
    for rule in SNAPSHOT_RULES:
        text, _ = strip_marker(bad[rule])
        with pytest.raises(ps2asm.ShaderError) as err:
            ps2asm.parse(text, f"{rule}.asm")
        parts.append(str(err.value))
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(THREE_FAULTS, "three.psh")
    parts.append(str(err.value))
    snapshot("validation_diagnostics", "\n\n".join(parts) + "\n")
