"""hologram.vsh on random vertices and eyes: interpreter against transform feedback.

oPos (m4x4 = four dp4 summed in order; the emitter writes dot products out, since llvmpipe's
dot() sums backwards) and oT0 (a move) must match bit for bit.  oT1.x goes through rsq:
the interpreter rounds 1/sqrt(x) once, llvmpipe computes 1/sqrt(x) as two rounded steps,
which is within 2 ulps of the once-rounded value; that relative error passes through
normalising (1 mul), a dp3 against a unit tangent (|terms| <= 1) and the final mad by 1/2, so
DP, which lies in [0, 1], moves by at most 2^-21 absolute (4 ulps at 1.0, with room for the
dp3's own roundings on the perturbed operands).  Measured: 2^-23, a quarter of the bound,
the same on every target.

Which of those the emitter guarantees (``gl_engines.exact_outputs``): gl_Position is
``invariant`` (glsl330, es100, es300) or ``precise`` (glsl450); glsl110 has neither, and
its oPos is still required bit-identical because m4x4 gives Mesa nothing to rewrite (four
dot products of v0 with four different rows: no two products share a factor, no constant
to fold; measured on every target).  oT1 is an unprotected varying in glsl110/glsl330/es100,
where Mesa may pull the common factor r0.w out of the second dp3 (r0 * r0.w dotted with v1):
one more or one fewer rounding of a value of size <= 1, inside the room left in the bound.
"""
from __future__ import annotations

import numpy as np
import pytest
from gl_engines import FP32_TARGETS, bits, both, first_differences, shader_file
from hypothesis import given
from hypothesis import strategies as st

pytestmark = pytest.mark.gl

DP_BOUND = 2.0**-21


def hologram_vs():
    return shader_file("hologram.vsh")


@given(seed=st.integers(0, 2**32 - 1), target=st.sampled_from(FP32_TARGETS),
    eye_scale=st.sampled_from([0.5, 3.0, 100.0]))
def test_hologram_vertex_shader(gl_renderer, tally, seed, target, eye_scale):
    rng = np.random.default_rng(seed)
    count = 4096
    pos = np.ones((count, 4), np.float32)
    pos[:, :3] = rng.uniform(-1, 1, (count, 3))
    angle = rng.uniform(0, 2 * np.pi, count)
    tangent = np.zeros((count, 4), np.float32)
    tangent[:, 0], tangent[:, 2] = np.cos(angle), np.sin(angle)  # unit, in the XZ plane
    uv = np.zeros((count, 4), np.float32)
    uv[:, :2] = rng.random((count, 2))
    wvp = rng.uniform(-2, 2, (4, 4)).astype(np.float32)
    eye = np.append(rng.uniform(-1, 1, 3) * eye_scale, 1.0).astype(np.float32)
    constants = {f"c{i}": wvp[i] for i in range(4)} | {"c4": eye}
    ref, gl = both(hologram_vs(), {"v0": pos, "v1": tangent, "v2": uv}, constants, None,
                   target=target)
    tally(f"hologram.vsh, {target} (oPos, oT0 bit-identical; oT1.x bound 2^-21)",
          lanes=count)
    for reg in ("oPos", "oT0"):
        want, got = ref[reg][:, :2] if reg == "oT0" else ref[reg], \
            gl[reg][:, :2] if reg == "oT0" else gl[reg]
        assert (bits(want) == bits(got)).all(), f"{reg} {target}: " + first_differences(
            ref[reg], gl[reg])
    err = np.abs(ref["oT1"][:, 0].astype(np.float64) - gl["oT1"][:, 0])
    assert err.max() <= DP_BOUND, f"oT1.x {target}: max error {err.max():.3g}"
