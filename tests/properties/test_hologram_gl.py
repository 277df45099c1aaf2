"""The hologram pixel shader: interpreter (fp32, profile "ieee") against its GLSL on llvmpipe.

Every instruction of hologram.psh is exact in float32 on both engines (add, mul, mad unfused,
min, max, frc = x - floor(x), rcp = IEEE division), so with an atlas both engines read the
same way the outputs must match bit for bit where the emitter keeps Mesa from rewriting
arithmetic (``precise`` in glsl450, an ``invariant`` colour output in glsl330/es300): no lane
is allowed to differ there, not even at a frame boundary or a texel edge.

glsl110 and ES 1.00 fragment shaders have neither qualifier, and Mesa factors step 10's
``mad r10, r10, r3.x, r1.y`` (r1.y = t0.y * r3.x) into (r10 + t0.y) * r3.x: the v coordinate
of each lookup may move (measured 1 ulp; at most 2^-22 * v, see ``V_SHIFT``).  There a lane
whose v lies that close to a texel edge may read the texel on either side (counted); every
other lane must still be bit-identical, and the bounds of filtered reads grow by what that
shift can do.

The only way the engines read texels differently is llvmpipe's UNORM8 conversion,
float32(k) * float32(1/255) (1 ulp above the correctly rounded k/255 that the interpreter
returns for 126 of the 256 byte values): the bit-identity properties therefore sample an
RGBA32F copy of the byte atlas, and the RGBA8 and bilinear cases carry bounds.
"""
from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
from gl_engines import bits, both, first_differences, shader_file, targets_where
from gl_floats import frame_boundaries, near_points, unit_float32
from hypothesis import example, given
from hypothesis import strategies as st

import ps2asm
from ps2asm import Texture

pytestmark = pytest.mark.gl

NS = (2, 3, 4, 8, 16)
ATLAS = 64  # texels per side: a power of two, so u * 64 is exact in float32 on both sides
EXACT_TARGETS = targets_where("fragment", "oC0", True)  # glsl330, glsl450, es300
FACTORING_TARGETS = targets_where("fragment", "oC0", False)  # glsl110, es100
# How far Mesa's factoring can move v = row * s + t0.y * s (s = float32 1/N, row and t0.y
# >= 0): both a*s + b*s and (a + b)*s take two roundings, each within 2^-24 relative, of
# the exact (a + b)*s, so they differ by at most 4 * 2^-24 * v = 2^-22 * v.
V_SHIFT = 2.0**-22


def hologram():
    return shader_file("hologram.psh")


@functools.cache
def hologram_taps():
    """hologram.psh cut before its lookups: oC0/oC1/oC2 = the .xy coordinates of frames k,
    k-1, k+1 (r0, r2, r3), oC3 = the blend weights r8.xyz (computed after the lookups in
    the shader, but from f alone).  The interpreter runs it to learn where each lookup reads."""
    lines = hologram().text().splitlines()
    first = next(i for i, ln in enumerate(lines) if ln.strip().startswith("texld"))
    blend = next(i for i, ln in enumerate(lines) if ln.strip().startswith("mul r0, r0, r8.x"))
    assert [ln.split()[0] for ln in lines[first:first + 3]] == ["texld"] * 3
    tail = ["mov r11, c2.z", "mov r11.xy, r0", "mov oC0, r11", "mov r11.xy, r2",
            "mov oC1, r11", "mov r11.xy, r3", "mov oC2, r11", "mov r11.xyz, r8",
            "mov oC3, r11"]
    return ps2asm.parse("\n".join(lines[:first] + lines[first + 3:blend] + tail) + "\n")


def atlas_bytes(n: int, seed: int) -> np.ndarray:
    """Random bytes: any texel picked differently shows up (a smooth atlas could hide it)."""
    return np.random.default_rng(seed).integers(0, 256, (ATLAS, ATLAS, 4), dtype=np.uint8)


def lanes(n: int, seed: int, extra) -> dict[str, np.ndarray]:
    """t0 = uv, t1.x = DP: every float32 within 4 ulps of each k/N^2 (0 and 1 included),
    with random uv (10% within 4 ulps of 0 or 1, 20% within 4 ulps of a multiple of 1/64,
    which puts the coordinate row/N + uv/N on or next to a texel edge), plus uniform lanes."""
    rng = np.random.default_rng(seed)
    dp_edges = near_points(frame_boundaries(n), 4)
    uv_ends = near_points([0.0, 1.0], 4)
    uv_texels = near_points(np.arange(ATLAS + 1) / ATLAS, 4)
    dp = np.concatenate([dp_edges, rng.random(2048, dtype=np.float32),
                         np.array([e[0] for e in extra], np.float32)])
    count = dp.size
    uv = rng.random((count, 2), dtype=np.float32)
    pick = rng.random((count, 2))
    ends, texels = pick < 0.1, (pick >= 0.1) & (pick < 0.3)
    uv[ends] = rng.choice(uv_ends, size=int(ends.sum()))
    uv[texels] = rng.choice(uv_texels, size=int(texels.sum()))
    if extra:
        uv[-len(extra):] = np.array([e[1:] for e in extra], np.float32)
    t0 = np.zeros((count, 4), np.float32)
    t0[:, :2] = uv
    t1 = np.zeros((count, 4), np.float32)
    t1[:, 0] = dp
    return {"t0": t0, "t1": t1}


def hologram_case(n, blend, seed, extra, fmt, filt):
    img = atlas_bytes(n, seed)
    data = img if fmt == "rgba8" else (img.astype(np.float64) / 255).astype(np.float32)
    tex = Texture(data, format=fmt, filter=filt, address="clamp")
    return (lanes(n, seed, extra), {"c0": (n, 0, 0, 0), "c1": (blend, 0, 0, 0)}, {"s0": tex})


explicit_lanes = st.lists(st.tuples(unit_float32(tuple(frame_boundaries(4))),
                                    unit_float32(), unit_float32()), max_size=8)


@given(n=st.sampled_from(NS), blend=st.sampled_from([0.0, 1.0]),
       target=st.sampled_from(EXACT_TARGETS), seed=st.integers(0, 2**32 - 1),
       extra=explicit_lanes)
def test_hologram_bit_identical_with_point_sampling(gl_renderer, tally, n, blend,
                                                    target, seed, extra):
    inputs, constants, textures = hologram_case(n, blend, seed, extra, "rgba32f", "point")
    ref, gl = both(hologram(), inputs, constants, textures, target=target)
    assert not gl.killed.any() and not ref.killed.any()
    same = bits(ref["oC0"]) == bits(gl["oC0"])
    tally(f"hologram point rgba32f, {target} (bit-identical)", lanes=same.shape[0])
    assert same.all(), f"N={n} blend={blend} {target}: " + first_differences(ref["oC0"],
                                                                              gl["oC0"])


def texel_candidates(inputs, constants, textures, img, fmt):
    """Point-sampled colours a factoring target may produce: (colours (8, lanes, 4), the
    lanes whose v lies within V_SHIFT of a texel edge for some lookup).

    The interpreter's coordinates and weights (``hologram_taps``) pick the texels; each v
    within V_SHIFT * v of an edge also offers the texel across it; the blend is redone in
    float32 numpy in the shader's order (mul, mad, mad: numpy never fuses).  Candidate 0 is
    the interpreter's own choice for every lane."""
    taps = hologram_taps().run(inputs, constants, textures)
    texels = (img.astype(np.float32) / np.float32(255) if fmt == "rgba8"  # rounded once
              else (img.astype(np.float64) / 255).astype(np.float32))
    weights = taps["oC3"].astype(np.float32)
    columns, rows, ambiguous = [], [], np.zeros(weights.shape[0], bool)
    for reg in ("oC0", "oC1", "oC2"):  # frames k, k-1, k+1
        u = taps[reg][:, 0].astype(np.float64)
        v = taps[reg][:, 1].astype(np.float64)
        columns.append(np.clip(np.floor(u * ATLAS), 0, ATLAS - 1).astype(np.int64))
        own = np.clip(np.floor(v * ATLAS), 0, ATLAS - 1).astype(np.int64)
        lo = np.clip(np.floor((v - V_SHIFT * v) * ATLAS), 0, ATLAS - 1).astype(np.int64)
        hi = np.clip(np.floor((v + V_SHIFT * v) * ATLAS), 0, ATLAS - 1).astype(np.int64)
        other = np.where(lo != own, lo, hi)
        ambiguous |= other != own
        rows.append((own, other))
    colours = []
    for choice in itertools.product((0, 1), repeat=3):
        t = [texels[rows[i][c], columns[i]] for i, c in enumerate(choice)]
        r0 = t[0] * weights[:, 0:1]
        r0 = t[1] * weights[:, 1:2] + r0
        r0 = t[2] * weights[:, 2:3] + r0
        colours.append(r0)
    return np.stack(colours), ambiguous


# Bounds, in float32 ULPs at 1.0 (2^-23), for the cases that cannot be bit-identical:
# * RGBA8 point: each texel read differs by at most 1 ulp (llvmpipe's k * (1/255)); the blend
#   weights sum to 1, so the blended colour moves by at most 1 ulp(1.0) plus the rounding
#   of three products and two sums taken on different operands: 4 ulps (measured: 1).
# * RGBA32F bilinear: llvmpipe's float filtering is within 1.8e-7 (= 1.5 ulps) of a float
#   bilinear (measured, /work/shared/notes/headless-gl.md); after the blend: 4 ulps
#   (measured: 1.5).
# * RGBA8 bilinear: llvmpipe filters bytes with 8-bit weights, within 1.8/255 of a float
#   bilinear (same notes): bound 2/255 absolute (measured: 1.42/255).
BOUNDS = {("rgba8", "point"): 4 * 2.0**-23, ("rgba32f", "linear"): 4 * 2.0**-23,
          ("rgba8", "linear"): 2 / 255}
# What Mesa's factoring adds on glsl110/es100 (v moves by at most V_SHIFT * v <= 2^-22):
# * RGBA32F bilinear: a bilinear read changes by at most its slope, 64 texels per unit times
#   the largest neighbour difference (1), times the shift: 2^-16 (measured: 3.8e-6 = 2^-18).
# * RGBA8 bilinear: the same shift moves llvmpipe's 8-bit v weight by at most one step,
#   1/256 of a neighbour difference <= 1: 1/256 more.
FACTORING_SLACK = {("rgba32f", "linear"): 2.0**-16, ("rgba8", "linear"): 1 / 256}


@given(n=st.sampled_from(NS), blend=st.sampled_from([0.0, 1.0]),
       fmt=st.sampled_from(["rgba32f", "rgba8"]), target=st.sampled_from(FACTORING_TARGETS),
       seed=st.integers(0, 2**32 - 1), extra=explicit_lanes)
def test_hologram_point_sampling_where_mesa_factors(gl_renderer, tally, n, blend, fmt,
                                                    target, seed, extra):
    # glsl110/es100: bit-identical (rgba32f) or within the RGBA8 bound of the interpreter in
    # every lane, except that a lane whose v is within V_SHIFT of a texel edge may read the
    # texel on the other side for that lookup (counted as "edge"; "other_side" = it did).
    inputs, constants, textures = hologram_case(n, blend, seed, extra, fmt, "point")
    ref, gl = both(hologram(), inputs, constants, textures, target=target)
    colours, edge = texel_candidates(inputs, constants, textures, atlas_bytes(n, seed), fmt)
    assert (bits(colours[0]) == bits(ref["oC0"])).all(), "the candidates miss the interpreter"
    got = gl["oC0"].astype(np.float64)
    if fmt == "rgba32f":
        fits = (bits(colours) == bits(gl["oC0"])[None]).all(axis=-1)
    else:
        fits = (np.abs(colours - got[None]) <= BOUNDS[("rgba8", "point")]).all(axis=-1)
    tally(f"hologram point {fmt}, {target} (v within 2^-22*v of a texel edge: either side)",
          lanes=fits.shape[1], edge=int(edge.sum()), other_side=int((~fits[0]).sum()))
    assert fits[0][~edge].all(), f"N={n} blend={blend} {target} off an edge: " + \
        first_differences(ref["oC0"][~edge], gl["oC0"][~edge])
    assert fits.any(axis=0).all(), f"N={n} blend={blend} {target}: a lane read neither " \
        "side of a texel edge: " + first_differences(ref["oC0"], gl["oC0"])


CASES = [(fmt, filt, target) for fmt, filt in sorted(BOUNDS) for target in
         (EXACT_TARGETS if filt == "point" else EXACT_TARGETS + FACTORING_TARGETS)]


@given(n=st.sampled_from(NS), blend=st.sampled_from([0.0, 1.0]), case=st.sampled_from(CASES),
       seed=st.integers(0, 2**32 - 1), extra=explicit_lanes)
@example(n=3, blend=0.0, case=("rgba32f", "linear", "glsl110"), seed=0, extra=[])
def test_hologram_within_bounds_for_bytes_and_bilinear(gl_renderer, tally, n, blend,
                                                       case, seed, extra):
    # The @example: glsl110 once failed the plain 4-ulp bound by 3.5e-6 (Mesa's factoring).
    fmt, filt, target = case
    bound = BOUNDS[(fmt, filt)] + (FACTORING_SLACK[(fmt, filt)]
                                   if target in FACTORING_TARGETS else 0.0)
    inputs, constants, textures = hologram_case(n, blend, seed, extra, fmt, filt)
    ref, gl = both(hologram(), inputs, constants, textures, target=target)
    err = np.abs(ref["oC0"].astype(np.float64) - gl["oC0"].astype(np.float64))
    kind = "factoring" if target in FACTORING_TARGETS else "exact arithmetic"
    tally(f"hologram {fmt} {filt}, {kind} targets (bound {bound:.3g})", lanes=err.shape[0],
          exact=int((err == 0).all(axis=1).sum()))
    assert err.max() <= bound, (
        f"N={n} blend={blend} {fmt}/{filt} {target}: max error {err.max():.3g}; "
        + first_differences(ref["oC0"], gl["oC0"]))


def test_rgba8_point_sampling_is_llvmpipes_unorm_conversion(gl_renderer):
    # Blend 0 shows one texel as is: GL's colour is exactly the interpreter's byte k
    # converted the llvmpipe way, float32(k) * float32(1/255), in every lane.
    inputs, constants, textures = hologram_case(4, 0.0, 7, [], "rgba8", "point")
    ref, gl = both(hologram(), inputs, constants, textures, target="glsl330")
    k = np.rint(ref["oC0"].astype(np.float64) * 255)
    assert np.all(np.abs(ref["oC0"] * 255.0 - k) < 1e-4)  # the interpreter gave k/255
    want = k.astype(np.float32) * np.float32(1 / 255)
    np.testing.assert_array_equal(bits(gl["oC0"]), bits(want))
