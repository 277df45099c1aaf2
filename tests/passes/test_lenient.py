"""specialize() of a shader loaded with lenient=True: the result keeps what the relaxed rules
allow (validated leniently, as the input was) and computes the same consumed outputs; a
strictly loaded shader's result is still held to every rule."""
from __future__ import annotations

import numpy as np
import pytest

import ps2asm
from ps2asm.passes import specialize
from ps2asm.shader import from_program

# two c# in one instruction (constant-read-port) and _sat on oC0 (output-saturate)
TEXT = ("ps_2_0\ndef c1, 0.25, 0.5, 2, 1\ndcl t0\nadd r0, c0, c2\nmul r1, t0, c1\n"
        "add r0, r0, r1\nmov_sat oC0, r0\n")


def test_specialising_a_lenient_shader_works_and_agrees():
    shader = ps2asm.parse(TEXT, "lenient.psh", lenient=True)
    assert {w.rule for w in shader.info.warnings} == {"constant-read-port", "output-saturate"}
    result = specialize(shader, constants={"c0": (0.5, -1, 3, 0)})
    assert result.info.lenient
    t0 = np.random.default_rng(1).integers(-128, 128, (64, 4)) / 64   # exact in fp32
    c2 = (0.125, 0.75, -0.5, 2.0)
    # the reference: the same arithmetic in float64, saturated (all values exact in fp32)
    want = np.clip(np.array([0.5, -1, 3, 0]) + np.array(c2) + t0 * [0.25, 0.5, 2, 1], 0, 1)
    got = from_program(result.program, lenient=True).run(
        inputs={"t0": t0}, constants={"c2": c2}, precision="fp32")["oC0"]
    assert np.array_equal(got, want.astype(np.float32))


def test_the_strict_rules_still_refuse_the_same_text():
    with pytest.raises(ps2asm.ShaderError):
        ps2asm.parse(TEXT, "strict.psh")
