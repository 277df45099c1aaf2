"""Every Wine visual case (tests/conformance/wine_visual) on both engines.

Each check of test_wine_visual.py (SM2), test_wine_visual_sm1.py and test_wine_visual_sm3.py
runs again, its own assertion against Wine's expected colour (or a non-broken alternative)
included, with every ``Shader.run`` made twice: on engine="numpy" and on engine="jit".  The
two results must be the same bits (NaN payloads aside: test_jit.same_bits), and the check
goes on with the JIT's result, so Wine's colour is compared with what the JIT gave.  Where
the JIT declines a run (today: SM1, per-lane flow control, formats other than fp32) the
decline must be recorded with its reason; as the JIT learns those, the same checks cover
them with no change here.  Kernels are kept in the user's cache unless PS2ASM_CACHE_DIR says
otherwise (the programs are fixed, so a second test run loads instead of compiling).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
import test_wine_visual as sm2
import test_wine_visual_sm1 as sm1
import test_wine_visual_sm3 as sm3
from test_jit import check_run

import ps2asm
from ps2asm.interp.jit import JIT_ENGINE

pytest.importorskip("numba")

_run = ps2asm.Shader.run


@pytest.fixture
def both_engines(monkeypatch: pytest.MonkeyPatch,
                 jit_tally: Callable[[str, ps2asm.RunResult], None]
                 ) -> list[ps2asm.RunResult]:
    """Every Shader.run of the test on both engines, compared; the JIT's results, in order."""
    runs: list[ps2asm.RunResult] = []

    def run(self: ps2asm.Shader, *args: Any, **kw: Any) -> ps2asm.RunResult:
        a = _run(self, *args, engine="numpy", **kw)
        b = _run(self, *args, engine="jit", **kw)
        check_run(a, b)
        jit_tally(f"Wine visual cases, {self.profile}", b)
        runs.append(b)
        return b

    monkeypatch.setattr(ps2asm.Shader, "run", run)
    return runs


def _ids(checks: list[tuple[Any, ...]]) -> list[str]:
    return [f"{c[0]['id']}#{c[1]}@{c[2]}" for c in checks]


@pytest.mark.parametrize("case,probe_index,profile,want,label", sm2.CHECKS,
                         ids=_ids(sm2.CHECKS))
def test_wine_sm2_probe_on_both_engines(both_engines: list[ps2asm.RunResult],
                                        case: dict[str, Any], probe_index: int, profile: str,
                                        want: int, label: str) -> None:
    sm2.test_wine_visual_probe(case, probe_index, profile, want, label)
    assert both_engines   # the check ran its shaders through Shader.run
    if profile in ("ieee", "d3d9"):
        # fp32 SM2 with no flow control: the JIT takes every run that has a compiled step
        for res in both_engines:
            assert res.engine == JIT_ENGINE or res.extra["jit_declined"].startswith(
                "no instruction"), res.extra


@pytest.mark.parametrize("case,probe_index,profile", sm1.CHECKS, ids=_ids(sm1.CHECKS))
def test_wine_sm1_probe_on_both_engines(both_engines: list[ps2asm.RunResult],
                                        case: dict[str, Any], probe_index: int,
                                        profile: str) -> None:
    sm1.test_wine_visual_sm1_probe(case, probe_index, profile)   # may skip, with its reason
    assert both_engines or case["ps"] is None and case["vs"] is None


@pytest.mark.parametrize("case,probe_index,profile", sm3.CHECKS, ids=_ids(sm3.CHECKS))
def test_wine_sm3_probe_on_both_engines(both_engines: list[ps2asm.RunResult],
                                        case: dict[str, Any], probe_index: int,
                                        profile: str) -> None:
    sm3.test_wine_visual_sm3_probe(case, probe_index, profile)
    assert both_engines


def test_every_wine_check_is_covered() -> None:
    # the three files' checks, all of them (none of theirs is left out here)
    assert len(sm2.CHECKS) >= 38 and len(sm1.CHECKS) > 0 and len(sm3.CHECKS) > 0
    assert {c[0]["id"] for c in sm3.CHECKS} == {c["id"] for c in sm3.CASES} - set(sm3.SKIPPED)
