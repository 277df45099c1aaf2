"""Shared test set-up: Hypothesis profiles, paths to the external data, snapshot files."""
from __future__ import annotations

import os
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


# The JIT tests' kernel cache: PS2ASM_CACHE_DIR when it is set (a cache kept warm between
# runs), else one temporary directory for the session, so that a kernel built by one test is
# loaded by the next and random programs never litter the user's cache.
@pytest.fixture(scope="session")
def jit_cache(tmp_path_factory) -> Path:
    given = os.environ.get("PS2ASM_CACHE_DIR")
    return Path(given) if given else tmp_path_factory.getbasetemp() / "jit-cache"
