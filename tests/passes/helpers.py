"""Shared by the pass tests: specialise text and check bit-identity on the interpreter."""
from __future__ import annotations

import numpy as np

import ps2asm
from ps2asm.ir import print_program
from ps2asm.numerics.profiles import PROFILES
from ps2asm.passes import specialize

PRECISIONS = (None, "fp32", "fp24", "fp16", "ref")


def spec(text: str, **kw):
    return specialize(ps2asm.parse(text), **kw)


def body(result) -> list[str]:
    """The executable lines of a specialised program's text."""
    lines = print_program(result.program).splitlines()[1:]
    return [ln for ln in lines if not ln.startswith(("dcl", "def"))]


def _bits(a):
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


def assert_same(text, result, consume, *, constants=None, inputs=None, textures=None):
    """The consumed components agree bit for bit in every precision and profile."""
    orig = ps2asm.parse(text)
    new = ps2asm.from_program(result.program)
    names = {str(d.register) for d in result.program.declarations}
    for prof in PROFILES:
        for prec in PRECISIONS:
            a = orig.run(inputs=inputs, constants=constants, textures=textures,
                         precision=prec, profile=prof)
            b = new.run(inputs={k: v for k, v in (inputs or {}).items() if k in names},
                        constants=constants,
                        textures={k: v for k, v in (textures or {}).items() if k in names},
                        precision=prec, profile=prof)
            for name, comps in consume.items():
                got = np.array(np.broadcast_to(b[name], a[name].shape))
                assert np.array_equal(_bits(a[name][..., comps]), _bits(got[..., comps])), \
                    (name, prof, prec)
