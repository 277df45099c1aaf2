"""ulp_distance / ulp_of / assert_close against hand-checked cases and numpy's spacing."""
import numpy as np
import pytest

from ps2asm import UsageError
from ps2asm.numerics import FP24_IEEE, from_bits
from ps2asm.numerics.ulp import NAN_DISTANCE, assert_close, ulp_distance, ulp_of


def test_nextafter_neighbours_are_one_ulp_apart():
    rng = np.random.default_rng(1)
    x32 = (rng.standard_normal(1000) * 10.0 ** rng.integers(-30, 30, 1000)).astype(np.float32)
    up32 = np.nextafter(x32, np.float32(np.inf))
    assert (ulp_distance(x32, up32, "fp32") == 1).all()
    x64 = x32.astype(np.float64) * np.pi
    assert (ulp_distance(x64, np.nextafter(x64, -np.inf), "ref") == 1).all()
    k = np.arange(0, 0x7F0000, 4099, dtype=np.uint32)          # fp24 patterns
    assert (ulp_distance(from_bits(k, FP24_IEEE), from_bits(k + 1, FP24_IEEE),
                         "fp24_ieee") == 1).all()


def test_hand_checked_distances():
    assert ulp_distance(1.0, 1.0 + 3 * 2.0 ** -10, "fp16") == 3
    assert ulp_distance(1.0, 2.0, "fp16") == 1024        # one binade holds 2**10 values
    assert ulp_distance(2.0, 1.0, "fp24") == 1 << 16
    assert ulp_distance(-0.0, 0.0, "fp32") == 0
    tiny = float(np.float32(1e-45))                      # smallest float32 subnormal
    assert ulp_distance(-tiny, tiny, "fp32") == 2
    assert ulp_distance(65504.0, np.inf, "fp16") == 1
    # fp24 flushes subnormals, so a tiny value is 0 there; fp24_ieee counts the steps
    assert ulp_distance(2.0 ** -70, 0.0, "fp24") == 0
    assert ulp_distance(2.0 ** -70, 0.0, "fp24_ieee") == 2 ** 8
    assert ulp_distance(1e30, 1.8446603e+19, "fp24") == 1     # saturated max vs beyond
    assert ulp_distance(np.nan, np.nan, "fp16") == 0
    assert ulp_distance(np.nan, 1.0, "fp32") == NAN_DISTANCE
    assert ulp_distance(-1.7e308, 1.7e308, "ref") > 2 ** 63    # no int64 overflow
    # values the format cannot hold are rounded to it first: 1 + 2**-12 is 1.0 in fp16
    assert ulp_distance(1.0, 1.0 + 2.0 ** -12, "fp16") == 0
    d = ulp_distance(np.ones((2, 3)), np.full(3, 1.5), "fp16")
    assert d.shape == (2, 3) and (d == 512).all()


def test_ulp_of_matches_numpy_spacing():
    rng = np.random.default_rng(2)
    x = (rng.standard_normal(500) * 10.0 ** rng.integers(-30, 30, 500)).astype(np.float32)
    assert (ulp_of(x, "fp32") == np.spacing(np.abs(x)).astype(np.float64)).all()
    h = rng.standard_normal(500).astype(np.float16) * np.float16(100)
    assert (ulp_of(h, "fp16") == np.spacing(np.abs(h)).astype(np.float64)).all()
    assert ulp_of(1.0, "fp24") == 2.0 ** -16 and ulp_of(0.0, "fp24") == 2.0 ** -78
    assert ulp_of(2.0 ** -70, "fp24") == 2.0 ** -78          # subnormal range
    assert np.isinf(ulp_of(np.inf, "fp16")) and np.isnan(ulp_of(np.nan, "fp16"))


def test_assert_close_passes_within_the_bound_and_fails_beyond_it():
    a = np.float32([1.0, 2.0, 3.0])
    b = np.nextafter(a, np.float32(9))
    assert_close(a, b, ulps=1)
    with pytest.raises(AssertionError):
        assert_close(a, b, ulps=0)
    assert_close([np.nan, 1.0], [np.nan, 1.0])
    with pytest.raises(AssertionError):
        assert_close([np.nan, 1.0], [np.nan, 1.0], nan_equal=False)
    with pytest.raises(AssertionError, match="broadcast"):
        assert_close(np.zeros(2), np.zeros(3))
    with pytest.raises(UsageError):
        assert_close(a, a, ulps=-1)
    with pytest.raises(UsageError) as e:
        assert_close(a, a, precision="fp12")
    assert e.value.argument == "precision"


def test_assert_close_message_lists_worst_lanes_in_hex():
    actual = np.array([[1.0, 2.0], [3.0, np.nan]])
    expected = np.array([[1.0, 2.0 + 2 * 2.0 ** -15], [3.0 + 2.0 ** -15, 4.0]])
    with pytest.raises(AssertionError) as e:
        assert_close(actual, expected, ulps=1, precision="fp24", err_msg="hologram lane check")
    msg = str(e.value).splitlines()
    assert msg[0] == ("Not within 1 ulp of fp24: 2 of 4 lanes differ "
                      "(max distance NaN mismatch)")
    assert msg[1] == "hologram lane check"
    assert msg[2] == "  [1, 1] actual nan (0x7f8000) expected 4.0 (0x410000) distance NaN mismatch"
    # 2 + 2**-14 is two fp24 steps above 2.0 (0x400000)
    assert msg[3] == ("  [0, 1] actual 2.0 (0x400000) expected 2.00006103515625 (0x400002) "
                      "distance 2 ulp")
    assert len(msg) == 4      # the 1-ulp lane [1, 0] is within the bound


def test_helpers_are_re_exported_from_ps2asm_testing():
    import ps2asm.testing as testing
    assert testing.assert_close is assert_close and testing.ulp_distance is ulp_distance
