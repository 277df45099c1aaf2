"""pytest plugin (registered as the ``ps2asm`` pytest11 entry point): shader-test fixtures.

``shader_grid(shader, width, height, inputs=..., **run_options)`` runs a shader over a grid of
pixel-centre inputs (see ``ps2asm.testing.grid``); ``load_shader(path_or_text)`` parses a file
or assembly text, so a failing parse shows the located diagnostics in pytest's report.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from ..shader import Shader, parse
from ..shader import load as load_file


@pytest.fixture
def shader_grid() -> Callable[..., Any]:
    from .grid import run_on_grid
    return run_on_grid


@pytest.fixture
def load_shader() -> Callable[..., Shader]:
    def load(source: str | Path, **kw: Any) -> Shader:
        if isinstance(source, Path) or (isinstance(source, str) and "\n" not in source
                                        and Path(source).suffix in (".psh", ".vsh", ".asm")):
            return load_file(source, **kw)
        return parse(source, **kw)

    return load
