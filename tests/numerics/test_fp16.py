"""fp16 rounding checked exhaustively: every half, every midpoint between adjacent halves."""
import numpy as np

from ps2asm.numerics import FP16, bits_of, from_bits

ALL = np.arange(1 << 16, dtype=np.uint32)
HALVES = ALL.astype(np.uint16).view(np.float16)
NAN_PATTERN = (ALL & 0x7C00) == 0x7C00
NAN_PATTERN &= (ALL & 0x03FF) != 0


def same_bits(a, b):
    """Equal as fp16 bit patterns (so -0 != +0); NaN equals NaN."""
    a16 = np.asarray(a, np.float32).astype(np.float16)
    b16 = np.asarray(b, np.float32).astype(np.float16)
    both_nan = np.isnan(a16) & np.isnan(b16)
    return both_nan | (a16.view(np.uint16) == b16.view(np.uint16))


def test_every_half_round_trips_through_float32_and_float64():
    for wide in (np.float32, np.float64):
        r = FP16.round(HALVES.astype(wide))
        assert r.dtype == np.float32
        assert same_bits(r, HALVES).all()


def test_bits_of_and_from_bits_are_the_half_encoding():
    finite = ~NAN_PATTERN
    vals = from_bits(ALL, FP16)
    # numpy's float16 view is the IEEE binary16 decoding, an independent reference
    assert same_bits(vals, HALVES).all()
    assert (bits_of(vals[finite], FP16) == ALL[finite]).all()
    assert np.isnan(vals[NAN_PATTERN]).all()
    assert (bits_of(np.float32(np.nan), FP16) == 0x7E00).all()


def _adjacent_pairs():
    """(lower, upper) magnitudes of every adjacent pair of non-negative halves, inf last."""
    lo = np.arange(0x0000, 0x7C00, dtype=np.uint16)          # 0 .. 65504
    return lo, lo + np.uint16(1)                              # .. (65504, inf)


def _midpoint_cases(dtype):
    lo, hi = _adjacent_pairs()
    flo = lo.view(np.float16).astype(np.float64)
    fhi = hi.view(np.float16).astype(np.float64)
    fhi[-1] = 65536.0          # the overflow threshold sits half an ULP above 65504: 65520
    mid = (flo + fhi) / 2      # exact: halves have 11 significant bits
    mid = mid.astype(dtype)
    assert ((mid.astype(np.float64) * 2) == flo + fhi).all()   # exact in float32 too
    below = np.nextafter(mid, dtype(-np.inf))
    above = np.nextafter(mid, dtype(np.inf))
    even = np.where(lo % 2 == 0, lo, hi)
    return lo, hi, even, mid, below, above


def test_midpoints_round_to_nearest_even_without_numpy():
    """Expected halves from the rule itself: below -> lower, above -> upper, tie -> even."""
    for dtype in (np.float32, np.float64):
        lo, hi, even, mid, below, above = _midpoint_cases(dtype)
        for sign in (1, -1):
            sbit = np.uint16(0 if sign > 0 else 0x8000)
            for x, want in ((below, lo), (mid, even), (above, hi)):
                got = bits_of(FP16.round(sign * x), FP16).astype(np.uint16)
                assert (got == (want | sbit)).all(), (dtype, sign)


def test_midpoints_match_numpys_float16_cast():
    for dtype in (np.float32, np.float64):
        _, _, _, mid, below, above = _midpoint_cases(dtype)
        x = np.concatenate([mid, below, above, -mid, -below, -above])
        with np.errstate(over="ignore"):
            want = x.astype(np.float16)
        assert same_bits(FP16.round(x), want).all()


def test_overflow_threshold_subnormals_signed_zero_and_nan():
    r = FP16.round(np.array([65519.996, 65520.0, -65520.0, 1e6, -np.inf, np.inf], np.float64))
    assert list(r) == [65504.0, np.inf, -np.inf, np.inf, -np.inf, np.inf]
    tiny = 2.0 ** -24
    r = FP16.round(np.array([tiny / 2, tiny * 0.5000001, tiny * 1.5, tiny * 2.5, -tiny / 2]))
    assert list(r) == [0.0, tiny, 2 * tiny, 2 * tiny, -0.0]
    assert np.signbit(r[-1]) and not np.signbit(r[0])
    assert np.isnan(FP16.round(np.array([np.nan], np.float32))).all()
    assert np.signbit(FP16.round(np.float32(-0.0)))
