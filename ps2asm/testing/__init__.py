"""Helpers for testing shaders with ps2asm; submodules load on first use.

``ps2asm.testing.strategies``: Hypothesis strategies (``programs``, ``program_inputs``).
``assert_close``, ``ulp_distance``, ``ulp_of``: distances in ULPs of a format (defined in
``ps2asm.numerics.ulp``, below the reports that use them too).
``ps2asm.testing.grid``: ``run_on_grid``, ``uv_grid`` (a shader over a grid of pixel inputs);
the pytest plugin ``ps2asm.testing.plugin`` offers it as the ``shader_grid`` fixture.
"""
from importlib import import_module

_LAZY = {"programs": "strategies", "program_inputs": "strategies", "strategies": None}


def __getattr__(name):
    if name == "run_glsl":  # the GL runner (ps2asm.gl); moderngl loads on the first run
        return import_module(f"{__name__}.glrun").run_glsl
    # Lazy so that importing ps2asm.testing does not need Hypothesis installed.
    if name in _LAZY:
        module = import_module(f"{__name__}.strategies")
        return module if _LAZY[name] is None else getattr(module, name)
    if name in ("run_on_grid", "uv_grid"):  # grids of inputs (ps2asm.testing.grid)
        return getattr(import_module(f"{__name__}.grid"), name)
    if name in ("assert_close", "ulp_distance", "ulp_of"):
        return getattr(import_module("ps2asm.numerics.ulp"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
