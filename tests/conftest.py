"""Shared test set-up: Hypothesis profiles, paths to the external data, snapshot files."""
from __future__ import annotations

import os
from collections import Counter, defaultdict
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parent.parent
# External test data, copied into the repository with its provenance (tests/conformance/*/README.md)
CONFORMANCE = Path(__file__).resolve().parent / "conformance"
SNAPSHOTS = Path(__file__).resolve().parent / "snapshots"

# "ci" keeps `make test` inside CI's budget; "thorough" is `make test-thorough`.
settings.register_profile("ci", max_examples=60, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("thorough", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_addoption(parser):
    parser.addoption("--update-snapshots", action="store_true", default=False,
                     help="rewrite tests/snapshots/*.txt instead of comparing")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def conformance() -> Path:
    if not CONFORMANCE.is_dir():
        pytest.fail(f"the conformance data folder is missing: {CONFORMANCE}")
    return CONFORMANCE


@pytest.fixture
def snapshot(request):
    """``snapshot(name, text)``: compare with tests/snapshots/NAME.txt (a mismatch fails).

    Only ``pytest --update-snapshots`` writes the file, so a snapshot never changes by accident.
    """
    update = request.config.getoption("--update-snapshots")

    def check(name: str, text: str) -> None:
        path = SNAPSHOTS / f"{name}.txt"
        if update:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            return
        if not path.exists():
            pytest.fail(f"no snapshot {path.name}: run pytest --update-snapshots and review it")
        assert text == path.read_text(), f"snapshot {path.name} differs"

    return check


# GL tests skip, with the reason, where no headless EGL context can be made.
@pytest.fixture(scope="session")
def gl_renderer():
    from ps2asm.gl import available
    ok, what = available()
    if not ok:
        pytest.skip(f"no headless GL: {what}")
    return what


# The JIT tests' kernel cache: PS2ASM_CACHE_DIR when it is set, else a directory of its own
# in the user's cache (``<cache>/jit-tests/jit``: the user's kernels in ``<cache>/jit`` stay
# untouched), kept between runs so that the suite's kernels (the fixed cases, and the
# properties' draws, the same every run under the ci profile: interp/jit_settings.py) are
# loaded, not compiled again; a session temporary directory where there is no user cache.
@pytest.fixture(scope="session")
def jit_cache(tmp_path_factory) -> Path:
    from ps2asm.parser.grammar import cache_dir
    given = os.environ.get("PS2ASM_CACHE_DIR")
    if given:
        return Path(given)
    base = cache_dir()
    if base is not None:
        try:
            (base / "jit-tests").mkdir(parents=True, exist_ok=True)
            if os.access(base / "jit-tests", os.W_OK):
                return base / "jit-tests"   # store.cache_root() puts the kernels in its jit/
        except OSError:
            pass
    return tmp_path_factory.getbasetemp() / "jit-cache"


# What the JIT suites ran: per label (suite, model, format), how many runs the JIT took and how
# many lanes came out bit-identical to the numpy engine, and how many it declined and why.
_JIT_TALLY: dict[str, Counter] = defaultdict(Counter)
_JIT_DECLINED: dict[str, Counter] = defaultdict(Counter)


@pytest.fixture(scope="session")
def jit_tally():
    """``jit_tally(label, result)``: count one JIT run already compared with the numpy
    engine's (call it after the comparison passed)."""
    def record(label: str, result) -> None:
        counts = _JIT_TALLY[label]
        if result.engine == "interp-jit":
            counts["jit"] += 1
            counts["lanes"] += int(result.killed.size)
        else:
            counts["declined"] += 1
            why = str(result.extra.get("jit_declined", "no reason recorded"))
            _JIT_DECLINED[label][why[:80]] += 1
    return record


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not _JIT_TALLY:
        return
    terminalreporter.section("JIT against the numpy engine")
    for label, counts in sorted(_JIT_TALLY.items()):
        reasons = "; ".join(f"{n}x {why}" for why, n in _JIT_DECLINED[label].most_common(3))
        terminalreporter.write_line(
            f"{label}: {counts['jit']} runs on the JIT, {counts['lanes']} lanes bit-identical; "
            f"{counts['declined']} declined" + (f" ({reasons})" if reasons else ""))
