"""The GL engine: emitted GLSL run headless on Mesa llvmpipe (moderngl, EGL).

moderngl loads on the first run, not on import.
"""
from .context import GlUnavailable, available, renderer
from .runner import run_glsl

__all__ = ["GlUnavailable", "available", "renderer", "run_glsl"]
