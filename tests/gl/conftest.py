"""GL tests skip (with the reason) where no headless EGL context can be made."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def gl_renderer():
    from ps2asm.gl import available
    ok, what = available()
    if not ok:
        pytest.skip(f"no headless GL: {what}")
    return what
