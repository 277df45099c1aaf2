"""One headless OpenGL context per process (Mesa llvmpipe through EGL), made on first use.

moderngl is imported here and nowhere else, lazily, so ``import ps2asm`` never needs it.
A few GL calls moderngl does not wrap (mirrored wrap, LOD bias, mip levels) go through
ctypes to the same current context.
"""
from __future__ import annotations

import ctypes
import functools
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

# moderngl loads lazily inside this package (never at module level, see tests/test_layers.py),
# so its classes cannot be named in hints: a context and its objects are typed Any.
GLContext = Any
GLObject = Any


class GlUnavailable(RuntimeError):
    """No headless GL context could be made (no EGL, no Mesa, or too old a GL)."""

    def __init__(self, reason: str) -> None:
        super().__init__(
            "cannot create a headless OpenGL context through EGL (Mesa llvmpipe): "
            f"{reason}. Install Debian's libegl1, libgl1 and libgl1-mesa-dri, and the "
            "Python package moderngl.")
        self.reason = reason


# 4.5 core runs every target we emit: Mesa also accepts `#version 100` and `300 es`
# shaders in a desktop 4.3+ context (ARB_ES2/ES3_compatibility), measured here.
_REQUIRED = 450


@functools.cache
def _create() -> GLContext:
    try:
        import moderngl
    except ImportError as exc:  # the package itself is missing
        raise GlUnavailable(f"moderngl is not importable ({exc})") from None
    try:
        # moderngl's signature lists only its named parameters; backend goes to glcontext
        ctx = moderngl.create_context(standalone=True, backend="egl",  # type: ignore[arg-type]
                                      require=_REQUIRED)
    except Exception as exc:  # glcontext raises plain Exceptions with a short text
        raise GlUnavailable(str(exc).strip() or type(exc).__name__) from None
    return ctx


def context() -> GLContext:
    """The process's moderngl context (raises GlUnavailable with the reason)."""
    return _create()


def moderngl_module() -> ModuleType:
    context()
    import moderngl
    return moderngl


def available() -> tuple[bool, str]:
    """(True, renderer) or (False, why): for tests that skip without GL."""
    try:
        return True, renderer()
    except GlUnavailable as exc:
        return False, exc.reason


def renderer() -> str:
    """The GL renderer string, e.g. ``llvmpipe (LLVM 15.0.6, 256 bits)``."""
    info = context().info
    return f"{info['GL_RENDERER']}; {info['GL_VERSION']}"


class RawGL:
    """The handful of GL entry points moderngl lacks, called on the current context."""

    TEXTURE_2D = 0x0DE1
    TEXTURE_3D = 0x806F
    TEXTURE_CUBE_MAP = 0x8513
    TEXTURE_MIN_FILTER = 0x2801
    TEXTURE_MAG_FILTER = 0x2800
    TEXTURE_WRAP_S = 0x2802
    TEXTURE_WRAP_T = 0x2803
    TEXTURE_WRAP_R = 0x8072
    TEXTURE_BORDER_COLOR = 0x1004
    TEXTURE_LOD_BIAS = 0x8501
    TEXTURE_BASE_LEVEL = 0x813C
    TEXTURE_MAX_LEVEL = 0x813D
    TEXTURE_MIN_LOD = 0x813A
    NEAREST = 0x2600
    LINEAR = 0x2601
    NEAREST_MIPMAP_NEAREST = 0x2700
    LINEAR_MIPMAP_NEAREST = 0x2701
    NEAREST_MIPMAP_LINEAR = 0x2702
    LINEAR_MIPMAP_LINEAR = 0x2703
    REPEAT = 0x2901
    CLAMP_TO_EDGE = 0x812F
    CLAMP_TO_BORDER = 0x812D
    MIRRORED_REPEAT = 0x8370
    MIRROR_CLAMP_TO_EDGE = 0x8743

    def __init__(self) -> None:
        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        u, i, f = ctypes.c_uint, ctypes.c_int, ctypes.c_float

        def fn(name: str, *args: Any) -> Any:
            ptr = egl.eglGetProcAddress(name.encode())
            if not ptr:
                raise GlUnavailable(f"the GL entry point {name} is missing")
            return ctypes.CFUNCTYPE(None, *args)(ptr)

        self.active_texture = fn("glActiveTexture", u)
        self.bind_texture = fn("glBindTexture", u, u)
        self.tex_parameteri = fn("glTexParameteri", u, u, i)
        self.tex_parameterf = fn("glTexParameterf", u, u, f)
        self.tex_parameterfv = fn("glTexParameterfv", u, u, ctypes.POINTER(f))
        self.gen_textures = fn("glGenTextures", i, ctypes.POINTER(u))
        self.delete_textures = fn("glDeleteTextures", i, ctypes.POINTER(u))
        self.tex_image_2d = fn("glTexImage2D", u, i, i, i, i, i, u, u, ctypes.c_void_p)
        self.bind_framebuffer = fn("glBindFramebuffer", u, u)
        self.framebuffer_texture_2d = fn("glFramebufferTexture2D", u, u, u, u, i)

    def float_depth_texture(self, fbo: GLObject, size: Sequence[int]) -> int:
        """Attach a DEPTH_COMPONENT32F texture to ``fbo`` (moderngl only makes 24-bit
        depth, which would round oDepth); returns its GL name for ``delete_texture``."""
        name = ctypes.c_uint(0)
        self.gen_textures(1, ctypes.byref(name))
        self.bind_texture(self.TEXTURE_2D, name.value)
        self.tex_image_2d(self.TEXTURE_2D, 0, 0x8CAC, size[0], size[1], 0, 0x1902, 0x1406, None)
        self.tex_parameteri(self.TEXTURE_2D, self.TEXTURE_MIN_FILTER, self.NEAREST)
        self.tex_parameteri(self.TEXTURE_2D, self.TEXTURE_MAG_FILTER, self.NEAREST)
        self.bind_framebuffer(0x8D40, fbo.glo)
        self.framebuffer_texture_2d(0x8D40, 0x8D00, self.TEXTURE_2D, name.value, 0)
        return name.value

    def empty_unit(self, unit: int) -> None:
        """Unbind every texture target this project samples (2D, cube, 3D) from ``unit``: a
        unit keeps one binding per target from draw to draw, and a sampler reads its own
        target's, whatever was bound to the others."""
        self.active_texture(0x84C0 + unit)  # GL_TEXTURE0 + unit
        for target in (self.TEXTURE_2D, self.TEXTURE_CUBE_MAP, self.TEXTURE_3D):
            self.bind_texture(target, 0)

    def delete_texture(self, name: int) -> None:
        self.delete_textures(1, ctypes.byref(ctypes.c_uint(name)))

    def border_color(self, target: int, rgba: Sequence[float]) -> None:
        arr = (ctypes.c_float * 4)(*[float(v) for v in rgba])
        self.tex_parameterfv(target, self.TEXTURE_BORDER_COLOR, arr)


# Linked programs by their stages' source text (the text carries the target's #version);
# the oldest goes when the cache is full.  Programs stay alive for the process.
PROGRAM_CACHE_SIZE = 256
_programs: dict[tuple[object, ...], GLObject] = {}


def program(vertex_shader: str, fragment_shader: str | None = None,
            varyings: Sequence[str] = (),
            fragment_outputs: dict[str, int] | None = None) -> GLObject:
    """The linked program of these sources, compiled once per process."""
    key = (vertex_shader, fragment_shader, tuple(varyings),
           tuple(sorted((fragment_outputs or {}).items())))
    prog = _programs.get(key)
    if prog is None:
        prog = context().program(vertex_shader=vertex_shader, fragment_shader=fragment_shader,
                                 varyings=list(varyings), fragment_outputs=fragment_outputs)
        if len(_programs) >= PROGRAM_CACHE_SIZE:
            _release_program(_programs.pop(next(iter(_programs))))
        _programs[key] = prog
    return prog


# Called with a program the cache lets go of, before it is released: what was made for it
# (a VAO, say) goes with it rather than living on under a GL name that may be reused.
_release_hooks: list[Callable[[GLObject], None]] = []


def on_program_release(hook: Callable[[GLObject], None]) -> None:
    """Have ``hook(program)`` called whenever the program cache lets a program go."""
    if hook not in _release_hooks:
        _release_hooks.append(hook)


def _release_program(prog: GLObject) -> None:
    for hook in _release_hooks:
        hook(prog)
    prog.release()


def cached_programs() -> int:
    """How many linked programs the cache holds (for tests of the cache)."""
    return len(_programs)


@functools.cache
def raw_gl() -> RawGL:
    context()
    return RawGL()
