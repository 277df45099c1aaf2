"""Property: specialize() keeps every consumed output bit-identical, in every precision format
and every numeric profile, for random valid programs, scenes and consumed components.

The reference is the interpreter running the ORIGINAL program with the same constants; the
comparison is on raw bits (NaN payloads and zero signs included), so any fold that is not
exact in some format or profile fails.  Inputs sometimes carry inf, NaN, -0 and huge values,
which is what the range reasoning behind ``0 * x`` and ``x + 0`` must survive.
"""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import ps2asm
from ps2asm.ir import RegisterFile, print_program
from ps2asm.numerics.profiles import PROFILES
from ps2asm.passes import specialize
from ps2asm.testing.strategies import program_inputs, programs
from ps2asm.validate import validate

PRECISIONS = ("fp32", "fp24", "fp16", "ref")
SCALAR = (RegisterFile.DEPTH_OUT, RegisterFile.FOG_OUT, RegisterFile.POINT_SIZE_OUT)
SPECIAL = [math.inf, -math.inf, math.nan, -0.0, 0.0, 1e6, -3e5]
# values a scene would set: safe ones (folded), -0 and a non-fp16 one (not folded), specials
SCENE_VALUES = st.one_of(
    st.sampled_from([0.0, 1.0, -1.0, 0.5, 2.0, 0.25, 3.0, -0.0, 0.1]),
    st.floats(-2, 2, width=32),
    st.sampled_from([math.inf, -math.inf, math.nan]))


def _bits(a: np.ndarray) -> np.ndarray:
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


@st.composite
def scenes(draw, profile):
    program = draw(programs(profile, max_instructions=10))
    drawn = draw(program_inputs(program, lanes=8))
    constants = dict(drawn["constants"])
    known = {}
    for name in sorted(constants):
        if not draw(st.booleans()):
            continue
        if name[0] == "c":
            value = tuple(draw(SCENE_VALUES) for _ in range(4))
        else:
            value = constants[name]
        constants[name] = known[name] = value
    inputs = {}
    for name, arr in drawn["inputs"].items():
        arr = arr.copy()
        if draw(st.booleans()):
            arr[0] = [draw(st.sampled_from(SPECIAL)) for _ in range(4)]
        inputs[name] = arr
    textures, ranges = {}, {}
    rgba8 = draw(st.booleans())
    for name, tex in drawn["textures"].items():
        if rgba8:
            textures[name] = np.round(tex * 255).astype(np.uint8)
            ranges[name] = "rgba8"
        else:
            textures[name] = tex
            ranges[name] = (0.0, 1.0)
    info = validate(program)
    written = []
    for reg, mask in sorted(info.outputs_written.items()):
        comps = (0,) if reg.file in SCALAR else mask.components
        written += [f"{reg}.{'xyzw'[c]}" for c in comps]
    consume = draw(st.sets(st.sampled_from(written), min_size=1))
    rules = draw(st.sampled_from([None, None, None, "r300", ["nv50", "r500"]]))
    return program, inputs, constants, known, textures, ranges, consume, rules


def _declared(program, values: dict) -> dict:
    names = {str(d.register) for d in program.declarations}
    return {k: v for k, v in values.items() if k in names}


def _check(profile, data):
    program, inputs, constants, known, textures, ranges, consume, rules = \
        data.draw(scenes(profile))
    res = specialize(program, constants=known, consume=consume, textures=ranges,
                     profile_rules=rules)
    validate(res.program)  # valid, and its text reads back as a valid program
    ps2asm.parse(print_program(res.program))
    if rules is None:
        combos = [(None, p) for p in PROFILES]
        combos += [(prec, data.draw(st.sampled_from(sorted(PROFILES)))) for prec in PRECISIONS]
    else:
        names = [rules] if isinstance(rules, str) else rules
        combos = [(prec, p) for p in names for prec in (None,) + PRECISIONS]
    orig, spec = ps2asm.from_program(program), ps2asm.from_program(res.program)
    for precision, prof in combos:
        a = orig.run(inputs=inputs, constants=constants, textures=textures,
                     precision=precision, profile=prof)
        b = spec.run(inputs=_declared(res.program, inputs), constants=constants,
                     textures=_declared(res.program, textures), precision=precision,
                     profile=prof)
        # a program left with no inputs runs once and broadcasts: compare per lane
        assert np.array_equal(a.killed, np.broadcast_to(b.killed, a.killed.shape)), \
            (precision, prof)
        for item in consume:
            name, comp = item.split(".")
            c = "xyzw".index(comp)
            got = np.broadcast_to(b[name], a[name].shape)
            assert np.array_equal(_bits(a[name][..., c]), _bits(np.array(got[..., c]))), \
                (item, precision, prof, a[name][..., c], got[..., c],
                 print_program(res.program))


@given(st.data())
def test_pixel_specialisation_is_bit_identical(data):
    _check("ps_2_0", data)


@given(st.data())
def test_vertex_specialisation_is_bit_identical(data):
    _check("vs_2_0", data)
