"""``ps2asm.testing.run_glsl``: run a shader's emitted GLSL on Mesa llvmpipe."""
from ..gl import GlUnavailable, available, run_glsl

__all__ = ["GlUnavailable", "available", "run_glsl"]
