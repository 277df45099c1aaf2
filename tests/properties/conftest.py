"""Shared by the agreement properties: GL availability, shaders, and a tally of what ran.

The tally (examples and lanes per property, lanes that sat on a discontinuity) is written to
``gl_agreement.json`` in pytest's base temporary directory and printed at the end.
"""
from __future__ import annotations

import json
from collections import defaultdict

import pytest

_TALLY: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))



@pytest.fixture(scope="session")
def tally():
    """``tally(property, lanes=..., ambiguous=...)`` counts one example of a property; a
    count named ``max_...`` keeps the largest value instead of the sum."""
    def record(name: str, **counts: int) -> None:
        _TALLY[name]["examples"] += 1
        for key, value in counts.items():
            if key.startswith("max_"):
                _TALLY[name][key] = max(_TALLY[name][key], int(value))
            else:
                _TALLY[name][key] += int(value)
    return record


def pytest_sessionfinish(session, exitstatus):
    if not _TALLY:
        return
    try:
        base = session.config._tmp_path_factory.getbasetemp()
    except AttributeError:
        return
    path = base / "gl_agreement.json"
    path.write_text(json.dumps({k: dict(v) for k, v in _TALLY.items()}, indent=2,
                               sort_keys=True))
    session.config._gl_agreement_path = path


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not _TALLY:
        return
    terminalreporter.section("GL agreement tally")
    total = {"examples": 0, "lanes": 0}
    for name, counts in sorted(_TALLY.items()):
        rest = ", ".join(f"{k}={v}" for k, v in sorted(counts.items())
                         if k not in ("examples", "lanes"))
        terminalreporter.write_line(f"GL agreement: {counts['examples']} examples, "
                                    f"{counts.get('lanes', 0)} lanes: {name}"
                                    + (f" [{rest}]" if rest else ""))
        for key in total:
            total[key] += counts.get(key, 0)
    terminalreporter.write_line(f"GL agreement total: {total['examples']} examples, "
                                f"{total['lanes']} lanes")
    path = getattr(config, "_gl_agreement_path", None)
    if path:
        terminalreporter.write_line(f"written to {path}")
