"""Texture sampling against a slow float64 reference written here, one lane at a time.

The reference follows the D3D9 rules directly (texel centres at (i + 0.5)/size, point =
floor(u*W), bilinear around u*W - 0.5, integer-texel address modes, the D3D/GL cube-face
table, nearest-mip ties rounding down) with Python loops and exact float64 arithmetic.

Error bound for filtered values: the sampler rounds each weight and each product/sum to
float32, at most ~2 + 16 roundings along any term's path (weights of up to 4 factors, up to
16 taps summed).  So |got - ref| <= 32 * 2**-24 * sum_t |w_t * texel_t|, the standard
bound for a floating-point dot product.  Point-sampled RGBA8 texels must be exactly
float32(k / 255): one tap, one division, no other rounding.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ps2asm import UsageError
from ps2asm.interp.textures import SamplerState, Texture, cube_face, unbound_sample

MODES = ("wrap", "clamp", "mirror", "mirror_once", "border")
EPS32 = 2.0 ** -24
BORDER = (0.25, 0.5, 0.75, 1.0)


# --------------------------------------------------------------------------- the reference

def ref_address(i: int, size: int, mode: str):
    if mode == "wrap":
        return i % size
    if mode == "clamp":
        return min(max(i, 0), size - 1)
    if mode == "mirror":
        period, k = 2 * size, i % (2 * size)
        return k if k < size else period - 1 - k
    if mode == "mirror_once":
        return min(-i - 1 if i < 0 else i, size - 1)
    return i if 0 <= i < size else None  # border


def ref_axis(coord: float, size: int, linear: bool):
    if not linear:
        return [(math.floor(coord * size), 1.0)]
    x = coord * size - 0.5
    i = math.floor(x)
    f = x - i
    return [(i, 1.0 - f), (i + 1, f)]


def as_float(texels: np.ndarray) -> np.ndarray:
    """Stored texels as the shader reads them, float64, 4 channels."""
    if texels.dtype == np.uint8:
        return texels.astype(np.float64) / 255.0
    return texels.astype(np.float64)


def ref_filter(level: np.ndarray, layer, coords, modes, linear, border):
    """level: (L, H, W, 4) float64.  layer: fixed layer index (2d/cube) or None (volume).
    Returns (value, sum of |terms|)."""
    sizes = (level.shape[2], level.shape[1], level.shape[0])
    axes = [ref_axis(c, sizes[k], linear) for k, c in enumerate(coords)]
    if layer is not None:
        axes.append([(layer, 1.0)])
    total, magnitude = np.zeros(4), np.zeros(4)
    for taps in _cartesian(axes):
        weight = math.prod(w for _, w in taps)
        idx = []
        for k, (i, _) in enumerate(taps):
            mode = modes[k] if k < len(coords) else "clamp"
            idx.append(i if (layer is not None and k == len(coords))
                       else ref_address(i, sizes[k], mode))
        texel = np.asarray(border, float) if None in idx else level[idx[2], idx[1], idx[0]]
        total += weight * texel
        magnitude += abs(weight * texel)
    return total, magnitude


def _cartesian(lists):
    out = [[]]
    for options in lists:
        out = [prev + [o] for prev in out for o in options]
    return out


def ref_face(d):
    """D3D9 cube faces (= GL): major axis, then s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2."""
    x, y, z = (float(v) for v in d)
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax >= ay and ax >= az:
        face, sc, tc, ma = (0, -z, -y, ax) if x >= 0 else (1, z, -y, ax)
    elif ay >= az:
        face, sc, tc, ma = (2, x, z, ay) if y >= 0 else (3, x, -z, ay)
    else:
        face, sc, tc, ma = (4, x, -y, az) if z >= 0 else (5, -x, -y, az)
    return face, (sc / ma + 1) / 2, (tc / ma + 1) / 2


def ref_levels(lod, state: SamplerState, levels: int):
    """[(level, weight)] for one lane, from the D3D9 sampler rules."""
    top = min(state.max_mip_level, levels - 1)
    if state.mip_filter == "none" or levels == 1:
        return [(top, 1.0)]
    lam = (0.0 if lod is None else float(lod)) + state.mip_lod_bias
    lam = min(max(lam, top), levels - 1)
    base = math.floor(lam)
    frac = lam - base
    if state.mip_filter == "point":
        return [(base if frac <= 0.5 else base + 1, 1.0)]  # nearest, ties toward detail
    if frac == 0:
        return [(base, 1.0)]
    return [(base, 1.0 - frac), (base + 1, frac)]


def ref_sample(chain, kind, coords, state, lod=None):
    """chain: list of stored arrays (L, H, W, C->4 already filled). One lane per row."""
    linear = state.filter == "linear"
    modes = (state.address_u, state.address_v, state.address_w)
    out = np.zeros((len(coords), 4))
    mag = np.zeros((len(coords), 4))
    for n, c in enumerate(coords):
        for level, lw in ref_levels(None if lod is None else lod[n], state, len(chain)):
            data = as_float(chain[level])
            if kind == "cube":
                face, s, t = ref_face(c)
                v, m = ref_filter(data, face, (s, t), ("clamp", "clamp"), linear,
                                  state.border_color)
            elif kind == "2d":
                v, m = ref_filter(data, 0, tuple(c[:2]), modes, linear, state.border_color)
            else:
                v, m = ref_filter(data, None, tuple(c[:3]), modes, linear, state.border_color)
            out[n] += lw * v
            mag[n] += abs(lw) * m
    return out, mag


def assert_close(got, ref, mag, eps=EPS32, k=32):
    err = np.abs(got.astype(np.float64) - ref)
    bound = k * eps * mag + 1e-300
    worst = np.argmax(err - bound)
    assert (err <= bound).all(), f"lane {np.unravel_index(worst, err.shape)}: " \
                                 f"got {got.flat[worst]}, " \
                                 f"want {ref.flat[worst]} (bound {bound.flat[worst]:.3g})"


# --------------------------------------------------------------------------- fixtures

RNG_SEED = 20240607


def rgba8_image(h, w, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (h, w, 4), dtype=np.uint8)


def coords2d(n, seed=1, lo=-1.3, hi=2.3):
    rng = np.random.default_rng(seed)
    c = rng.uniform(lo, hi, (n, 2))
    c[: n // 8] = np.round(c[: n // 8] * 16) / 16  # texel edges and centres of a 16-wide grid
    return c.astype(np.float32)


# --------------------------------------------------------------------------- 2D

@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("filt", ["point", "linear"])
def test_2d_rgba8_matches_reference(mode, filt):
    img = rgba8_image(5, 7)  # odd, non-power-of-two sizes exercise the modulo paths
    tex = Texture(img, filter=filt, address=mode, border=BORDER)
    c = coords2d(300)
    ref, mag = ref_sample([img[None]], "2d", c.astype(np.float64), tex.state)
    got = tex.sample(c)
    assert got.shape == (300, 4) and got.dtype == np.float32
    if filt == "point":
        np.testing.assert_array_equal(got, ref.astype(np.float32))
    else:
        assert_close(got, ref, mag)


@pytest.mark.parametrize("mode", ["wrap", "mirror", "border"])
def test_2d_power_of_two_and_float64_output(mode):
    img = rgba8_image(8, 16, seed=3)
    tex = Texture(img, filter="linear", address=mode, border=BORDER)
    c = coords2d(200, seed=4).astype(np.float64)
    ref, mag = ref_sample([img[None]], "2d", c, tex.state)
    got = tex.sample(c, out_dtype=np.float64)
    assert got.dtype == np.float64
    assert_close(got, ref, mag, eps=2.0 ** -53)


@pytest.mark.parametrize("mode", MODES)
def test_2d_float32_linear_matches_reference(mode):
    data = np.random.default_rng(5).uniform(-2, 2, (6, 4, 4)).astype(np.float32)
    tex = Texture(data, filter="linear", address=(mode, "clamp"), border=BORDER)
    assert tex.format == "rgba32f"
    c = coords2d(300, seed=6)
    state = tex.state
    assert (state.address_u, state.address_v) == (mode, "clamp")
    ref, mag = ref_sample([data[None]], "2d", c.astype(np.float64), state)
    assert_close(tex.sample(c), ref, mag)


def test_float16_point_is_exact():
    data = np.random.default_rng(7).normal(size=(4, 4, 4)).astype(np.float16)
    tex = Texture(data, address="clamp")
    assert tex.format == "rgba16f"
    c = coords2d(100, seed=8)
    ref, _ = ref_sample([data[None]], "2d", c.astype(np.float64), tex.state)
    np.testing.assert_array_equal(tex.sample(c), ref.astype(np.float32))


def test_rgba8_point_fetch_is_exactly_k_over_255():
    # Every byte value at a texel centre: the fetch must be float32(k / 255) exactly.
    img = np.arange(256, dtype=np.uint8).reshape(16, 16, 1).repeat(4, axis=2)
    tex = Texture(img)
    j, i = np.divmod(np.arange(256), 16)
    c = np.stack([(i + 0.5) / 16, (j + 0.5) / 16], axis=1).astype(np.float32)
    got = tex.sample(c)
    want = np.array([np.float32(k / 255) for k in range(256)], dtype=np.float32)
    np.testing.assert_array_equal(got[:, 0], want)
    np.testing.assert_array_equal(got[:, 3], want)


def test_texel_centres_and_point_floor():
    img = np.zeros((1, 4, 4), dtype=np.uint8)
    img[0, :, 0] = [10, 20, 30, 40]
    tex = Texture(img, filter="linear", address="clamp")
    # At a texel centre bilinear returns that texel; halfway between two it is the mean.
    got = tex.sample(np.array([[0.375, 0.5], [0.5, 0.5], [0.0, 0.5]]))[:, 0] * 255
    np.testing.assert_allclose(got, [20, 25, 10], rtol=1e-6)
    point = tex.with_state(filter="point").sample(
        np.array([[0.2499, 0.5], [0.25, 0.5]]))[:, 0] * 255
    np.testing.assert_allclose(point, [10, 20], rtol=1e-6)


def test_border_colour_exact_for_point():
    tex = Texture(rgba8_image(4, 4), address="border", border=(0.1, 0.2, 0.3, 0.4))
    got = tex.sample(np.array([[-0.01, 0.5], [1.0, 0.5], [0.5, 1.5]], dtype=np.float32))
    np.testing.assert_array_equal(got, np.tile(np.float32([0.1, 0.2, 0.3, 0.4]), (3, 1)))


def test_row_zero_is_v_zero():
    img = np.zeros((2, 1, 4), dtype=np.uint8)
    img[0] = 255  # first row white
    tex = Texture(img)
    got = tex.sample(np.array([[0.5, 0.25], [0.5, 0.75]]))
    np.testing.assert_array_equal(got[:, 0], [1.0, 0.0])


def test_non_finite_coordinates_do_not_raise():
    img = rgba8_image(4, 4, seed=9)
    c = np.array([[np.nan, np.nan], [np.inf, 0.1], [-np.inf, 0.1], [np.nan, 0.9]], dtype=np.float32)
    wrap = Texture(img).sample(c)
    # NaN reads as coordinate 0; +/-inf as +/-2**24 (a whole number of wraps -> texel 0).
    np.testing.assert_array_equal(wrap[0], img[0, 0] / np.float32(255))
    np.testing.assert_array_equal(wrap[1], img[0, 0] / np.float32(255))
    np.testing.assert_array_equal(wrap[3], img[3, 0] / np.float32(255))
    clamp = Texture(img, address="clamp", filter="linear").sample(c)
    np.testing.assert_allclose(clamp[1], img[0, 3] / 255, rtol=1e-6)
    np.testing.assert_allclose(clamp[2], img[0, 0] / 255, rtol=1e-6)
    assert np.isfinite(Texture(img, address="border", filter="linear").sample(c)).all()


@given(st.lists(st.tuples(st.floats(-4, 4, width=32), st.floats(-4, 4, width=32)),
                min_size=1, max_size=20),
       st.sampled_from(MODES), st.sampled_from(["point", "linear"]))
def test_property_2d_any_coordinates(pts, mode, filt):
    img = rgba8_image(3, 5, seed=10)
    tex = Texture(img, filter=filt, address=mode, border=BORDER)
    c = np.array(pts, dtype=np.float32)
    ref, mag = ref_sample([img[None]], "2d", c.astype(np.float64), tex.state)
    assert_close(tex.sample(c), ref, mag)


# --------------------------------------------------------------------------- channels

@pytest.mark.parametrize("data, want", [
    (np.full((2, 2), 51, np.uint8), [0.2, 0.2, 0.2, 1.0]),             # L8: (L, L, L, 1)
    (np.full((2, 2, 1), 51, np.uint8), [0.2, 0.2, 0.2, 1.0]),
    (np.full((2, 2, 2), 51, np.uint8), [0.2, 0.2, 1.0, 1.0]),          # G16R16-like: B = A = 1
    (np.full((2, 2, 3), 51, np.uint8), [0.2, 0.2, 0.2, 1.0]),          # R8G8B8: A = 1
    (np.full((2, 2), 0.5, np.float32), [0.5, 1.0, 1.0, 1.0]),          # R32F: G = B = A = 1
    (np.full((2, 2, 2), 0.5, np.float16), [0.5, 0.5, 1.0, 1.0]),       # G16R16F: B = A = 1
    (np.full((2, 2, 3), 0.5, np.float64), [0.5, 0.5, 0.5, 1.0]),
])
def test_default_channel_fill(data, want):
    got = Texture(data).sample(np.array([[0.3, 0.6]]))
    np.testing.assert_array_equal(got[0], np.float32(want))


def test_pil_image_and_format_conversion():
    from PIL import Image
    img = Image.new("RGB", (3, 2), (255, 0, 51))
    tex = Texture(img)
    assert (tex.format, tex.width, tex.height) == ("rgba8", 3, 2)
    np.testing.assert_array_equal(tex.sample(np.array([[0.5, 0.5]]))[0], np.float32([1, 0, 0.2, 1]))
    q = Texture(np.array([[[0.5, -1.0, 2.0, np.nan]]], np.float32), format="rgba8")
    np.testing.assert_array_equal(q.level_data(0)[0, 0], [128, 0, 255, 0])
    f = Texture(np.array([[[255, 0, 51, 255]]], np.uint8), format="rgba32f")
    assert f.format == "rgba32f"
    np.testing.assert_array_equal(f.level_data(0)[0, 0], np.float32([1, 0, 0.2, 1]))


# --------------------------------------------------------------------------- cube and volume

def test_cube_face_table_fixed_points():
    d = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1],
                  [0.2, 1.0, -0.6], [1, 0.5, -0.25], [0, 0, 0]], dtype=np.float64)
    face, s, t = cube_face(d)
    np.testing.assert_array_equal(face, [0, 1, 2, 3, 4, 5, 2, 0, 0])
    np.testing.assert_allclose(s[6:], [0.6, 0.625, 0.5])   # +Y: s = (x + 1)/2
    np.testing.assert_allclose(t[6:], [0.2, 0.25, 0.5])    # +Y: t = (z + 1)/2; +X: t = (-y + 1)/2


@pytest.mark.parametrize("filt", ["point", "linear"])
def test_cube_matches_reference(filt):
    rng = np.random.default_rng(11)
    faces = rng.integers(0, 256, (6, 4, 4, 4), dtype=np.uint8)
    tex = Texture(faces, kind="cube", filter=filt, address="wrap")  # cube ignores address
    d = rng.normal(size=(300, 3)).astype(np.float32)
    ref, mag = ref_sample([faces], "cube", d.astype(np.float64), tex.state)
    got = tex.sample(d)
    if filt == "point":
        np.testing.assert_array_equal(got, ref.astype(np.float32))
    else:
        assert_close(got, ref, mag)


@pytest.mark.parametrize("modes", [("wrap", "clamp", "mirror"), ("border", "mirror_once", "wrap")])
@pytest.mark.parametrize("filt", ["point", "linear"])
def test_volume_matches_reference(modes, filt):
    rng = np.random.default_rng(12)
    vol = rng.uniform(0, 1, (3, 4, 5, 4)).astype(np.float32)
    tex = Texture(vol, kind="volume", filter=filt, address=modes, border=BORDER)
    assert (tex.width, tex.height, tex.depth) == (5, 4, 3)
    c = rng.uniform(-1.2, 2.2, (300, 3)).astype(np.float32)
    ref, mag = ref_sample([vol], "volume", c.astype(np.float64), tex.state)
    assert_close(tex.sample(c), ref, mag)


# --------------------------------------------------------------------------- mip maps

def explicit_chain(seed=13):
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 256, (8 >> k, 16 >> k, 4), dtype=np.uint8) for k in range(4)]


@pytest.mark.parametrize("mip_filter", ["none", "point", "linear"])
@pytest.mark.parametrize("filt", ["point", "linear"])
@pytest.mark.parametrize("bias, max_level", [(0.0, 0), (0.7, 0), (-1.25, 1)])
def test_mip_chain_matches_reference(mip_filter, filt, bias, max_level):
    chain = explicit_chain()
    tex = Texture(chain[0], mipmaps=chain[1:], filter=filt, mip_filter=mip_filter, address="wrap")
    tex = tex.with_state(mip_lod_bias=bias, max_mip_level=max_level)
    assert tex.levels == 4
    rng = np.random.default_rng(14)
    c = coords2d(240, seed=15)
    lod = rng.uniform(-1.5, 5.0, 240)
    lod[:40] = np.round(lod[:40] * 2) / 2  # exact halves: the nearest-level tie rule
    ref, mag = ref_sample([a[None] for a in chain], "2d", c.astype(np.float64), tex.state, lod)
    got = tex.sample(c, lod)
    if filt == "point" and mip_filter != "linear":
        np.testing.assert_array_equal(got, ref.astype(np.float32))
    else:
        assert_close(got, ref, mag)


def test_lod_none_uses_level_zero_plus_bias():
    chain = explicit_chain(16)
    tex = Texture(chain[0], mipmaps=chain[1:], mip_filter="point")
    c = coords2d(50, seed=17)
    ref0, _ = ref_sample([chain[0][None]], "2d", c.astype(np.float64), SamplerState())
    np.testing.assert_array_equal(tex.sample(c), ref0.astype(np.float32))
    ref2, _ = ref_sample([chain[2][None]], "2d", c.astype(np.float64), SamplerState())
    np.testing.assert_array_equal(tex.with_state(mip_lod_bias=2.0).sample(c),
                                  ref2.astype(np.float32))
    # A NaN lod is treated as 0.
    nan = tex.sample(c, np.full(50, np.nan))
    np.testing.assert_array_equal(nan, ref0.astype(np.float32))


def test_box_filtered_chain():
    rng = np.random.default_rng(18)
    img = rng.integers(0, 256, (8, 4, 3), dtype=np.uint8)
    tex = Texture(img, mipmaps=True)
    assert tex.levels == 4  # 8x4, 4x2, 2x1, 1x1
    sizes = [tex.level_data(k).shape[:2] for k in range(4)]
    assert sizes == [(8, 4), (4, 2), (2, 1), (1, 1)]
    full = np.concatenate([img, np.full((8, 4, 1), 255, np.uint8)], axis=2).astype(np.float64)
    want1 = full.reshape(4, 2, 2, 2, 4).mean(axis=(1, 3))
    np.testing.assert_array_equal(tex.level_data(1), np.floor(want1 + 0.5).astype(np.uint8))
    # Odd sizes: 5 -> 2, output texel i covers [2.5 i, 2.5 (i + 1)) of the source.
    row = np.array([[1.0, 2.0, 4.0, 8.0, 16.0]], np.float32)
    t = Texture(row, mipmaps=True)
    np.testing.assert_allclose(t.level_data(1)[0, :, 0], [(1 + 2 + 2) / 2.5, (2 + 8 + 16) / 2.5],
                               rtol=1e-6)
    vol = Texture(rng.uniform(size=(4, 2, 2, 4)).astype(np.float32), kind="volume", mipmaps=True)
    assert [vol.level_data(k).shape[:3] for k in range(vol.levels)] \
        == [(4, 2, 2), (2, 1, 1), (1, 1, 1)]
    np.testing.assert_allclose(vol.level_data(2)[0, 0, 0], vol.level_data(0).mean(axis=(0, 1, 2)),
                               rtol=1e-6)


def test_lod_from_derivatives():
    lod = Texture.lod_from_derivatives(np.array([1 / 256, 3 / 256, 0.0]),
                                       np.array([0.0, 4 / 128, 0.0]),
                                       np.array([0.0, 0.0, 0.0]), np.array([4 / 128, 0.0, 0.0]),
                                       256, 128)
    np.testing.assert_allclose(lod[:2], [2.0, math.log2(5.0)])
    assert lod[2] == -np.inf
    vol = Texture.lod_from_derivatives(0, 0, 0, 0, 8, 8, dwdx=0.5, dwdy=0.0, depth=16)
    assert vol == pytest.approx(3.0)


# --------------------------------------------------------------------------- API

def test_unbound_sampler_reads_0001():
    for kind in ("2d", "cube", "volume"):
        np.testing.assert_array_equal(unbound_sample(3, kind),
                                      np.tile(np.float32([0, 0, 0, 1]), (3, 1)))


def test_with_state_shares_texels_and_keeps_original():
    tex = Texture(rgba8_image(4, 4))
    lin = tex.with_state(filter="linear", address_u="clamp")
    assert tex.state.filter == "point" and lin.state.filter == "linear"
    assert np.shares_memory(lin.level_data(0), tex.level_data(0))
    assert not tex.level_data(0).flags.writeable


@pytest.mark.parametrize("make", [
    lambda: Texture(np.zeros((4, 4, 5), np.uint8)),                        # 5 channels
    lambda: Texture(np.zeros((4,), np.uint8)),                             # 1-D
    lambda: Texture(np.zeros((4, 4), np.int32)),                           # dtype
    lambda: Texture([[0, 1]]),                                             # not an array
    lambda: Texture(np.zeros((0, 4), np.uint8)),                           # empty
    lambda: Texture(np.zeros((4, 4), np.uint8), address="repeat"),         # unknown mode
    lambda: Texture(np.zeros((4, 4), np.uint8), address=("wrap",)),        # one mode as tuple
    lambda: Texture(np.zeros((4, 4), np.uint8), filter="anisotropic"),
    lambda: Texture(np.zeros((4, 4), np.uint8), kind="3d"),
    lambda: Texture(np.zeros((4, 4), np.uint8), format="dxt1"),
    lambda: Texture(np.zeros((5, 4, 4, 4), np.uint8), kind="cube"),        # 5 faces
    lambda: Texture(np.zeros((6, 4, 2, 4), np.uint8), kind="cube"),        # not square
    lambda: Texture(np.zeros((4, 4), np.uint8), mipmaps=[np.zeros((3, 2), np.uint8)]),
    lambda: Texture(np.zeros((4, 4), np.uint8), mipmaps="yes"),
    lambda: Texture(np.zeros((4, 4), np.uint8), filter="linear", state=SamplerState()),
    lambda: Texture(np.zeros((4, 4), np.uint8), border=(1, 2)),
    lambda: Texture(np.zeros((4, 4), np.uint8), border=(0, 0, 0, np.inf)),
    lambda: Texture(np.zeros((4, 4), np.uint8)).with_state(filtr="linear"),
    lambda: Texture(np.zeros((4, 4), np.uint8)).with_state(max_mip_level=-1),
    lambda: Texture(np.zeros((4, 4), np.uint8)).sample(np.zeros((3, 1))),
    lambda: Texture(np.zeros((4, 4), np.uint8)).sample(np.zeros(3)),
    lambda: Texture(np.zeros((4, 4), np.uint8)).sample(np.zeros((3, 2)), lod=np.zeros(2)),
    lambda: Texture(np.zeros((4, 4), np.uint8)).sample(np.zeros((3, 2)), out_dtype=np.int32),
    lambda: Texture(np.zeros((2, 4, 4), np.uint8), kind="volume").sample(np.zeros((3, 2))),
    lambda: Texture(np.zeros((4, 4), np.uint8)).level_data(1),
    lambda: SamplerState(mip_filter="trilinear"),
    lambda: SamplerState(mip_lod_bias=float("nan")),
    lambda: unbound_sample(2, "1d"),
])
def test_bad_arguments_raise_usage_error(make):
    with pytest.raises(UsageError):
        make()


def test_large_sample_is_chunked_consistently():
    # More lanes than one chunk: chunk boundaries must not change any lane's value.
    img = rgba8_image(32, 32, seed=19)
    tex = Texture(img, filter="linear", mipmaps=True, mip_filter="linear")
    c = coords2d(70000, seed=20)
    lod = np.random.default_rng(21).uniform(-1, 6, 70000)
    whole = tex.sample(c, lod)
    pieces = np.concatenate([tex.sample(c[i:i + 7000], lod[i:i + 7000])
                             for i in range(0, 70000, 7000)])
    np.testing.assert_array_equal(whole, pieces)
    sel = np.arange(0, 70000, 997)
    ref, mag = ref_sample([a[None] for a in (tex.level_data(k) for k in range(tex.levels))], "2d",
                          c[sel].astype(np.float64), tex.state, lod[sel])
    assert_close(whole[sel], ref, mag)


def test_callers_array_is_copied():
    img = rgba8_image(2, 2)
    tex = Texture(img)
    img[...] = 0
    assert img.flags.writeable
    assert tex.level_data(0).any()


@pytest.mark.parametrize("kind, shape, mip_filter", [("cube", (6, 8, 8, 4), "point"),
                                                     ("cube", (6, 8, 8, 4), "linear"),
                                                     ("volume", (8, 4, 8, 4), "linear")])
def test_cube_and_volume_mip_chains(kind, shape, mip_filter):
    rng = np.random.default_rng(22)
    data = rng.integers(0, 256, shape, dtype=np.uint8)
    tex = Texture(data, kind=kind, mipmaps=True, filter="linear", mip_filter=mip_filter,
                  address=("wrap", "mirror", "clamp"))
    assert tex.levels == 4
    chain = [tex.level_data(k) for k in range(tex.levels)]  # contents: see test_box_filtered_chain
    c = rng.uniform(-1.5, 1.5, (200, 3)).astype(np.float32)
    lod = rng.uniform(-1, 4, 200)
    ref, mag = ref_sample(chain, kind, c.astype(np.float64), tex.state, lod)
    assert_close(tex.sample(c, lod), ref, mag)


def test_zero_lanes_and_channel_major_result():
    tex = Texture(rgba8_image(4, 4), filter="linear")
    assert tex.sample(np.zeros((0, 2))).shape == (0, 4)
    res = tex.sample(coords2d(10))
    assert res.shape == (10, 4) and res[:, 2].flags.contiguous
