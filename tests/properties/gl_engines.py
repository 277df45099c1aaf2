"""Run one shader on both engines: the interpreter and its emitted GLSL on llvmpipe."""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ps2asm.gl import run_glsl

FP32_TARGETS = ("glsl110", "glsl330", "glsl450", "es100", "es300")
# GLSL 1.10 and ES 1.00 have no bit casts, so the emitter cannot round to fp16/fp24 there.
EMULATING_TARGETS = ("glsl330", "glsl450", "es300")


ROOT = Path(__file__).resolve().parents[2]


def exact_outputs(target: str, stage: str):
    """Which output registers the emitter guarantees bit-identical on Mesa (a predicate on
    "oC0", "oPos", ...): every output where the target has ``precise`` (glsl450); else the
    ``invariant`` ones (Mesa keeps the computations feeding an invariant output exact):
    fragment colours in glsl330/es300, gl_Position in glsl330/es100/es300, the varyings in
    es300.  Elsewhere (all of glsl110, ES 1.00 fragments, glsl330/ES 1.00 varyings) Mesa
    may factor a*b + a*c into a*(b + c): about an ulp, see ps2asm.glsl's docstring."""
    from ps2asm.glsl import get_target
    t = get_target(target)

    def exact(reg: str) -> bool:
        if t.precise:
            return True
        if stage == "fragment":
            return reg.startswith("oC") and t.invariant_fragment_outputs
        if reg in ("oPos", "oPts"):
            return t.invariant_position
        return t.invariant_varyings
    return exact


def targets_where(stage: str, reg: str, exact: bool) -> tuple[str, ...]:
    """The FP32 targets on which ``reg`` of a ``stage`` shader is (or is not) exact."""
    return tuple(t for t in FP32_TARGETS if exact_outputs(t, stage)(reg) == exact)


@functools.cache
def shader_file(name):
    """A shader of the repository's shaders/ folder, loaded once (a plain function, not a
    fixture, so Hypothesis does not print the whole Shader with a failing example)."""
    import ps2asm
    return ps2asm.load(ROOT / "shaders" / name)


_MODULES: dict = {}  # (id(shader), target, emulate, profile) -> (shader, module)


def _module(shader, target, emulate, profile):
    key = (id(shader), target, emulate, str(profile))
    if key not in _MODULES:  # the shader is kept in the value, so its id stays unique
        from ps2asm.glsl import emit
        _MODULES[key] = (shader, emit(shader, target, emulate=emulate, profile=profile))
    return _MODULES[key][1]


def both(shader, inputs, constants, textures, *, target, precision="fp32", profile="ieee",
         emulate=None):
    """(interpreter RunResult, GL RunResult) for the same arguments."""
    ref = shader.run(inputs, constants, textures, precision=precision, profile=profile)
    module = _module(shader, target, emulate, profile)
    gl = run_glsl(module, inputs, constants, textures, target=target, emulate=emulate,
                  profile=profile)
    return ref, gl


def bits(a) -> np.ndarray:
    """float32 bit patterns with every NaN made one pattern (NaN payloads are not compared)."""
    a = np.ascontiguousarray(a, dtype=np.float32)
    out = a.view(np.uint32).copy()
    out[np.isnan(a)] = 0x7FC00000
    return out


def first_differences(a, b, lanes=5) -> str:
    """A readable list of the first lanes where two (..., 4) arrays differ in bits."""
    a2, b2 = a.reshape(-1, 4), b.reshape(-1, 4)
    bad = np.nonzero((bits(a2) != bits(b2)).any(axis=1))[0]
    rows = [f"lane {i}: interp {a2[i].tolist()} gl {b2[i].tolist()}" for i in bad[:lanes]]
    return f"{bad.size} lanes differ; " + "; ".join(rows)


def defines_a_zero(shader) -> bool:
    """Whether a ``def`` of the shader has a 0 component.  The emitter inlines def'd values
    as literals, and Mesa folds arithmetic with a literal 0.0 even under ``precise`` without
    keeping the sign of a zero result (measured on llvmpipe, every target: ``m4x4 r1, c0,
    c0`` with ``def c1, 0, 0, 0, 0`` and c0 < 0 gives r1.y = +0 where IEEE, and the same
    GLSL with c1 a uniform, give -0; and ``(-a) + vec4(0.0)`` with a = 0 gives -0 where
    IEEE gives +0).  docs/shader-models.md, "Agreement with the interpreter"."""
    return any(d.kind.value == "def" and any(v == 0 for v in d.values)
               for d in shader.info.definitions.values())


def same_bits(shader, want, got) -> np.ndarray:
    """Per value: the same float32 bits (NaNs as one), or, in a shader that defines a zero
    (``defines_a_zero``), both zeros of either sign: the one documented exception, the sign
    of a zero result only, where a def'd zero meets Mesa's folding."""
    want = np.asarray(want, np.float32)
    got = np.asarray(got, np.float32)
    same = bits(want) == bits(got)
    if defines_a_zero(shader):
        same |= (want == 0) & (got == 0)
    return same
