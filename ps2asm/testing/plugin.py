"""pytest plugin (registered as the ``ps2asm`` pytest11 entry point): shader-test fixtures.

``shader_grid(shader, width, height, inputs=..., **run_options)`` runs a shader over a grid of
pixel-centre inputs (see ``ps2asm.testing.grid``); ``load_shader(path_or_text)`` parses a file
or assembly text, so a failing parse shows the located diagnostics in pytest's report.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from ..shader import load as load_file
from ..shader import parse


@pytest.fixture
def shader_grid():
    from .grid import run_on_grid
    return run_on_grid


@pytest.fixture
def load_shader():
    def load(source, **kw):
        if isinstance(source, Path) or (isinstance(source, str) and "\n" not in source
                                        and Path(source).suffix in (".psh", ".vsh", ".asm")):
            return load_file(source, **kw)
        return parse(source, **kw)

    return load
