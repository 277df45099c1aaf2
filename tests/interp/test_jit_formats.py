"""Every float format on the compiled engine: fp24, fp16 (also ``_pp`` steps in an fp32
program), fp24_ieee and the float64 reference, bit for bit the numpy engine.

The numpy engine runs fp24 in float32 and recomputes in float64 the lanes where a float32
step lands on an fp24 midpoint (engine.Repair); the JIT computes those steps in float64
and rounds once (kernels.float32_repairs: the two agree).  The inputs therefore hold, beside
the special values, values with short significands (their float32 products and sums are
exact and land on fp24 and fp16 ties) and operand pairs whose float32 product is an fp24
midpoint while the exact product is not (the double-rounding traps of test_fp24_ties.py).

The rounding functions themselves (jit/rounding.py) are checked against ``Format.round``,
which tests/numerics checks against exact arithmetic, on every class of value.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from jit_settings import jit_settings

import ps2asm
from ps2asm.assets import atlas
from ps2asm.interp.jit import JIT_ENGINE
from ps2asm.interp.jit.rounding import rounding_function
from ps2asm.numerics.formats import FIXED_FORMATS, FORMATS, Format
from ps2asm.numerics.profiles import PROFILES
from ps2asm.shader import from_program
from ps2asm.testing.strategies import program_inputs, programs

numba = pytest.importorskip("numba")

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]
LANES = 4096

SPECIALS = np.array([0.0, -0.0, 1e-45, -1e-45, 1.2e-38, -3e-39, 1.0, -1.0, 0.5, -0.5,
                     3.4028235e38, -3.4028235e38, np.inf, -np.inf, np.nan, 0.99999994,
                     65504.0, 65520.0, -65536.0, 6.1e-5, 5.9e-8, 2.0 ** -62, 1.8e19,
                     -1.9e19, 2.0 ** -63, 1e20, -7.25], np.float32)


@pytest.fixture(autouse=True)
def _cache_dir(jit_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(jit_cache))


def same_bits(a: ps2asm.RunResult, b: ps2asm.RunResult) -> None:
    """Every output word identical; two NaNs may differ in payload (see test_jit.same_bits)."""
    assert a.keys() == b.keys()
    for name in a.keys():
        x, y = a[name], b[name]
        assert x.dtype == y.dtype
        u = np.uint32 if x.dtype == np.float32 else np.uint64
        bad = np.flatnonzero((x.view(u) != y.view(u)) & ~(np.isnan(x) & np.isnan(y)))
        assert bad.size == 0, f"{name}: {bad.size} words differ, first at {bad[0]}: " \
                              f"{x.reshape(-1)[bad[0]]!r} vs {y.reshape(-1)[bad[0]]!r}"
    assert np.array_equal(a.killed, b.killed)


# --- the rounding functions -----------------------------------------------------------------

_CUSTOM = [Format("fp24_trunc", 16, 7, denormals=False, overflow="saturate",
                  rounding="toward_zero", nan=False),
           Format("fp16_flush", 10, 5, denormals=False, overflow="saturate"),
           Format("fp16_trunc", 10, 5, denormals=True, overflow="inf", rounding="toward_zero"),
           Format("fp32_flush", 23, 8, denormals=False, overflow="inf"),
           Format("e11m20", 20, 11, denormals=True, overflow="inf")]
_FLOATS = [f for f in FORMATS.values() if f not in FIXED_FORMATS] + _CUSTOM


def _compiled(fmt: Format):   # the generated source, compiled as a generated module is
    fn = rounding_function(fmt)
    assert fn is not None
    space: dict = {"np": np, "math": math}
    exec(fn.source, space)   # noqa: S102 (our own generated source)
    scalar = numba.njit(error_model="numpy")(space[fn.name])

    @numba.njit(error_model="numpy")
    def over(xs):
        out = np.empty_like(xs)
        for i in range(xs.shape[0]):
            out[i] = scalar(xs[i])
        return out
    return over


def _probe_values(fmt: Format) -> np.ndarray:
    """Special values, the format's boundaries and their neighbours, exact ties between
    neighbouring values of the format, and random values over the whole float64 range."""
    with np.errstate(all="ignore"):
        return _probe(fmt)


def _probe(fmt: Format) -> np.ndarray:
    rng = np.random.default_rng(11)
    edges = [0.0, fmt.min_subnormal, fmt.min_normal, fmt.max_finite, 1.0, 1.5,
             fmt.min_normal - fmt.min_subnormal / 2, fmt.max_finite * (1 + fmt.epsilon / 2),
             fmt.max_finite * (1 + fmt.epsilon / 4), float(np.ldexp(1.0, fmt.emax + 1)),
             fmt.min_subnormal / 2, fmt.min_subnormal * 1.5, fmt.min_subnormal * 2.5,
             np.inf, np.nan, 5e-324, 1.7976931348623157e308]
    base = np.array(edges, np.float64)
    near = np.concatenate([np.nextafter(base, np.inf), np.nextafter(base, -np.inf)])
    # ties: a value of the format plus half its ulp (exact in float64), on both sides
    sig = rng.integers(1 << fmt.mantissa_bits, 1 << (fmt.mantissa_bits + 1), 4000)
    exp = rng.integers(fmt.emin - 2, fmt.emax + 1, 4000)
    ties = np.ldexp(sig.astype(np.float64) + 0.5, exp - fmt.mantissa_bits)
    wide = rng.standard_normal(4000) * np.exp2(rng.integers(-1100, 1024, 4000))
    f32 = rng.integers(0, 1 << 32, 4000, dtype=np.uint64).astype(np.uint32).view(np.float32)
    vals = np.concatenate([base, near, ties, np.nextafter(ties, 0), wide,
                           f32.astype(np.float64)])
    return np.concatenate([vals, -vals])


@pytest.mark.parametrize("fmt", _FLOATS, ids=lambda f: f.name)
def test_rounding_functions_equal_format_round(fmt: Format) -> None:
    over = _compiled(fmt)
    x = _probe_values(fmt)
    with np.errstate(all="ignore"):
        got = over(x)
        want = np.asarray(fmt.round(x), np.float64)
    both_nan = np.isnan(got) & np.isnan(want)
    bad = np.flatnonzero((got.view(np.uint64) != want.view(np.uint64)) & ~both_nan)
    assert bad.size == 0, [(x[i], got[i], want[i]) for i in bad[:5]]
    if fmt.dtype == np.float32:   # float32 inputs (the engine's registers) round the same
        with np.errstate(all="ignore"):
            x32 = x.astype(np.float32)
            want32 = np.asarray(fmt.round(x32), np.float64)
        got32 = over(x32.astype(np.float64))
        bad = np.flatnonzero((got32.view(np.uint64) != want32.view(np.uint64))
                             & ~(np.isnan(got32) & np.isnan(want32)))
        assert bad.size == 0, [(x32[i], got32[i], want32[i]) for i in bad[:5]]


@pytest.mark.parametrize("fmt", FIXED_FORMATS, ids=lambda f: f.name)
def test_fixed_point_rounding_functions_equal_format_round(fmt: Format) -> None:
    """The ps_1_x formats (jit/sm1.py's registers): steps, ties between steps (to even,
    or truncated), the range's ends and beyond, infinities, NaN and -0, as float64."""
    over = _compiled(fmt)
    rng = np.random.default_rng(4)
    scale = float(1 << fmt.fraction_bits)
    k = np.arange(-4200, 4200, dtype=np.float64)
    x = np.concatenate([k / scale, (k + 0.5) / scale, (k + 0.25) / scale,
                        np.nextafter((k + 0.5) / scale, 0), rng.uniform(-20, 20, 4000),
                        [np.inf, -np.inf, np.nan, -0.0, 0.0, 1e300, -1e300, 5e-324]])
    with np.errstate(all="ignore"):
        got = over(x)
        want = np.asarray(fmt.round(x), np.float64)
    bad = np.flatnonzero(got.view(np.uint64) != want.view(np.uint64))
    assert bad.size == 0, [(x[i], got[i], want[i]) for i in bad[:5]]


# --- random programs in every format ------------------------------------------------------

def _fp24(rng: np.random.Generator, n: int, lo: int, hi: int, bits: int = 17) -> np.ndarray:
    sig = rng.integers(1 << (bits - 1), 1 << bits, n).astype(np.float64)
    return rng.choice([-1.0, 1.0], n) * np.ldexp(sig, rng.integers(lo, hi + 1, n) - bits + 1)


def _traps(rng: np.random.Generator, want: int) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) fp24 values whose float32 product is an fp24 midpoint and inexact."""
    found_a, found_b = [], []
    while sum(map(len, found_a)) < want:
        a, b = _fp24(rng, 1 << 15, -3, 3), _fp24(rng, 1 << 15, -3, 3)
        p32 = (a * b).astype(np.float32)
        keep = ((p32.view(np.uint32) & 0x7F) == 0x40) & (p32.astype(np.float64) != a * b)
        found_a.append(a[keep])
        found_b.append(b[keep])
    return np.concatenate(found_a)[:want], np.concatenate(found_b)[:want]


def _inputs(drawn: dict, seed: int) -> dict:
    """The drawn lanes tiled over LANES, then blocks of special values, short significands
    (exact float32 results on fp24/fp16 ties) and trap operands, in every input."""
    rng = np.random.default_rng(seed)
    a, b = _traps(rng, 256)
    short = np.concatenate([_fp24(rng, 512, -4, 4, bits=9), _fp24(rng, 512, -8, 8, bits=6)])
    out = {}
    for k, (name, arr) in enumerate(sorted(drawn["inputs"].items())):
        big = np.resize(arr.reshape(-1, 4), (LANES, 4)).astype(np.float32)
        n = len(SPECIALS)
        for c in range(4):
            big[c * n:(c + 1) * n, c] = SPECIALS
        big[512:768] = (a if k % 2 == 0 else b)[:, None]
        big[768:1024] = np.stack([a, b, b, a], -1) if k % 2 else np.stack([b, a, a, b], -1)
        big[1024:2048] = np.roll(short, k)[:, None] * np.array([1, -1, 0.5, 2])
        out[name] = big
    return out


_PRECISIONS = ["fp24", "fp16", "ref", "fp24_ieee", None]


@jit_settings(6)
@given(data=st.data(), model=st.sampled_from(["ps_2_0", "vs_2_0"]),
       profile=st.sampled_from(sorted(PROFILES)))
@pytest.mark.parametrize("precision", _PRECISIONS, ids=str)
def test_jit_and_numpy_agree_in_every_format(precision: str | None, data: st.DataObject,
                                             model: str, profile: str) -> None:
    program = data.draw(programs(model, max_instructions=12, allow_texture=False))
    drawn = data.draw(program_inputs(program, lanes=8))
    shader = from_program(program)
    run = dict(inputs=_inputs(drawn, data.draw(st.integers(0, 99))),
               constants=drawn["constants"], profile=profile, precision=precision,
               shape=LANES)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert "did not build" not in b.extra.get("jit_declined", "")
    if b.engine == JIT_ENGINE:
        # the steps left on numpy are the recorded exceptions, never a format
        for _, op, why in b.extra["numpy_steps"]:
            assert "round" not in why, (op, why)
    same_bits(a, b)


@pytest.mark.parametrize("precision", ["fp24", "fp16", "ref"])
def test_the_hologram_in_each_format_is_bit_identical(precision: str) -> None:
    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    rng = np.random.default_rng(7)
    size = 64
    t0 = np.zeros((size, size, 4), np.float32)
    t0[..., :2] = rng.random((size, size, 2), dtype=np.float32)
    t1 = np.zeros((size, size, 4), np.float32)
    t1[..., 0] = rng.random((size, size), dtype=np.float32)
    t1[0, :len(SPECIALS), 0] = SPECIALS
    run = dict(inputs={"t0": t0, "t1": t1},
               constants={"c0": (3, 0, 0, 0), "c1": (0.5, 0, 0, 0)},
               textures={"s0": ps2asm.Texture(atlas(3, 128), filter="linear",
                                              address="clamp")},
               precision=precision)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE
    # the arithmetic is compiled in every format: only lookups may be left on numpy
    assert b.extra["jit_steps"] >= 40
    assert {s[1] for s in b.extra["numpy_steps"]} <= {"texld"}
    same_bits(a, b)
    if precision == "ref":
        assert a["oC0"].dtype == np.float64
