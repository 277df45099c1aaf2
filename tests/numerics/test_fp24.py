"""fp24 (s16e7) and other bit-trick formats against the exact Fraction reference."""
import math

import numpy as np
import pytest
from numerics_exact import exact_round, fmt_kwargs

from ps2asm.numerics import FP24, FP24_IEEE, Format, bits_of, from_bits

M = 16
ULP1 = 2.0 ** -M                 # ULP at 1.0
MAXF = (2 - 2.0 ** -M) * 2.0 ** 63
MIN_NORMAL = 2.0 ** -62
MIN_SUB = 2.0 ** -78
RTZ24 = Format("fp24_rtz", 16, 7, denormals=True, overflow="inf", rounding="toward_zero")
VARIANTS = [FP24, FP24_IEEE, RTZ24]


def reference(xs, fmt):
    return np.array([exact_round(float(x), fmt.mantissa_bits, fmt.exponent_bits,
                                 **fmt_kwargs(fmt)) for x in xs])


def assert_same(got, want):
    got = np.asarray(got, np.float64)
    same = (got.view(np.uint64) == want.view(np.uint64)) | (np.isnan(got) & np.isnan(want))
    bad = np.flatnonzero(~same)
    assert bad.size == 0, [(got[i], want[i]) for i in bad[:5]]


def boundary_cases():
    xs = []
    for mant in (1.0, 1.0 + ULP1, 1.5, 1.0 + 2 * ULP1, 1.75 + ULP1):     # even and odd LSBs
        tie = mant + ULP1 / 2
        xs += [mant, tie, math.nextafter(tie, 0), math.nextafter(tie, 2), mant + ULP1 / 4]
    xs += [MAXF, MAXF + MAXF * 2.0 ** -18, MAXF + 2.0 ** 46, math.nextafter(MAXF + 2.0 ** 46, 0),
           2.0 ** 64, 1e30, 3.4e38]                                           # overflow threshold
    xs += [MIN_NORMAL, math.nextafter(MIN_NORMAL, 0), MIN_NORMAL - MIN_SUB / 2,
           MIN_NORMAL - MIN_SUB / 4, MIN_NORMAL - MIN_SUB, 0.75 * MIN_NORMAL]  # normal edge
    xs += [MIN_SUB, MIN_SUB / 2, MIN_SUB * 1.5, MIN_SUB * 2.5, MIN_SUB * 0.5000001, 1e-30,
           5e-324, 1e-40]                                                     # subnormal/flush
    xs += [0.0, -0.0, math.inf, -math.inf, math.nan, 1.0 / 3, 65504.0, 2.0 ** -24]
    xs = np.array(xs)
    return np.concatenate([xs, -xs])


@pytest.mark.parametrize("fmt", VARIANTS, ids=lambda f: f.name)
def test_boundaries_match_exact_reference(fmt):
    xs = boundary_cases()
    want = reference(xs, fmt)
    assert_same(fmt.round(xs), want)
    # from float32 inputs too (values that float32 cannot hold are excluded)
    x32 = xs[np.isnan(xs) | (xs.astype(np.float32).astype(np.float64) == xs)].astype(np.float32)
    assert_same(fmt.round(x32), reference(x32, fmt))


def test_documented_fp24_defaults():
    assert FP24.round(np.float64(1.0 + ULP1 / 2)) == 1.0                        # tie to even
    assert FP24.round(np.float64(1.0 + 1.5 * ULP1)) == 1.0 + 2 * ULP1           # tie up to even
    assert FP24.round(np.array([np.inf, -1e30])).tolist() == [MAXF, -MAXF]      # saturate
    assert FP24.round(np.float64(np.nan)) == MAXF                               # no NaN
    r = FP24.round(np.array([MIN_NORMAL / 2, -MIN_NORMAL / 2]))                 # flush
    assert r.tolist() == [0.0, 0.0] and np.signbit(r).tolist() == [False, True]
    assert FP24_IEEE.round(np.float64(MIN_NORMAL / 2)) == MIN_NORMAL / 2
    assert np.isinf(FP24_IEEE.round(np.float64(MAXF + 2.0 ** 46)))
    assert FP24.max_finite == MAXF and FP24.min_normal == MIN_NORMAL
    assert FP24.min_subnormal == MIN_SUB and FP24.epsilon == ULP1 and FP24.bias == 63


@pytest.mark.parametrize("fmt", VARIANTS, ids=lambda f: f.name)
def test_random_float64_inputs_match_exact_reference(fmt):
    rng = np.random.default_rng(24)
    n = 33_000
    # random 52-bit mantissas over the whole fp24 range, its subnormals and overflow
    mant = rng.integers(0, 1 << 52, n, dtype=np.uint64)
    expo = rng.integers(-82, 66, n) + 1023
    sign = rng.integers(0, 2, n, dtype=np.uint64) << np.uint64(63)
    xs = (sign | (expo.astype(np.uint64) << np.uint64(52)) | mant).view(np.float64)
    # plus exact ties of random fp24 values (mantissa bit 36 set, lower bits clear)
    ties = (xs.view(np.uint64)[:2000] & ~np.uint64((1 << 36) - 1)) | np.uint64(1 << 35)
    xs = np.concatenate([xs, ties.view(np.float64)])
    assert_same(fmt.round(xs), reference(xs, fmt))


def test_random_float32_inputs_match_exact_reference():
    rng = np.random.default_rng(32)
    bits = rng.integers(0, 1 << 32, 20_000, dtype=np.uint64).astype(np.uint32)
    xs = bits.view(np.float32)
    for fmt in (FP24, FP24_IEEE):
        assert_same(fmt.round(xs), reference(xs, fmt))


def test_fp24_bit_patterns():
    vals = np.array([1.0, -2.0, MAXF, MIN_NORMAL, 1.0 + ULP1, 0.0, -0.0, MIN_SUB, np.inf])
    want = [0x3F0000, 0xC00000, 0x7EFFFF, 0x010000, 0x3F0001, 0, 0x800000, 0x000001, 0x7F0000]
    assert bits_of(vals, FP24_IEEE).tolist() == want
    assert bits_of(np.nan, FP24_IEEE) == 0x7F8000
    every = np.arange(1 << 24, dtype=np.uint32)[::97]
    finite = (every & 0x7F0000) != 0x7F0000
    back = bits_of(from_bits(every, FP24_IEEE), FP24_IEEE)
    assert (back[finite] == every[finite]).all()
    assert np.isnan(from_bits(np.uint32(0x7F0001), FP24_IEEE))


def test_custom_narrow_and_wide_formats():
    bf16 = Format("bf16", 7, 8, denormals=True, overflow="inf")
    xs = boundary_cases() * 3.0
    assert_same(bf16.round(xs), reference(xs, bf16))
    wide = Format("fp40", 31, 8, denormals=False, overflow="saturate")
    assert wide.dtype == np.float64 and wide.compute_dtype == np.float64
    assert_same(wide.round(xs), reference(xs, wide))


def test_round_of_float32_for_fp32_is_the_array_itself():
    from ps2asm.numerics import FP32, REF
    a = np.linspace(-1, 1, 7, dtype=np.float32)
    assert FP32.round(a) is a
    b = a.astype(np.float64)
    assert REF.round(b) is b and REF.is_exact() and not FP32.is_exact()
    out = np.empty(7, np.float32)
    assert FP24.round_into(b, out) is out
    assert_same(out, reference(b, FP24))
