"""ps2asm: Direct3D 9 shader model 2 assembly (vs_2_0 / ps_2_0) for Python.

    import ps2asm
    sh = ps2asm.load("shaders/hologram.psh")
    res = sh.run(inputs={"t0": uv, "t1": dp}, constants={"c0": (3, 0, 0, 0)},
                 textures={"s0": ps2asm.Texture(atlas)}, precision="fp24")
"""
from .diagnostics import Diagnostic, ShaderError, UsageError
from .shader import Shader, from_program, load, parse

__version__ = "0.1.0"


def __getattr__(name):
    # Engine-side names load numpy only when asked for.
    if name in ("Texture", "SamplerState"):
        from .interp import textures
        return getattr(textures, name)
    raise AttributeError(f"module 'ps2asm' has no attribute {name!r}")


__all__ = ["Diagnostic", "SamplerState", "Shader", "ShaderError", "Texture", "UsageError",
           "from_program", "load", "parse"]
