"""kernels.select, the branch-free blend min/max/cmp use, against numpy's where: the same
bits (NaN payloads, signed zeros, infinities) for every broadcasting shape the engine
passes ((n,) lanes, (1,) constants), in float32 and float64; and min/max/cmp end to end on
signed zeros and NaN, against the documented D3D9 comparisons."""
from __future__ import annotations

import numpy as np
import pytest

import ps2asm
from ps2asm.interp.kernels import select

_SPECIAL = [0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, 1e-30, 3.5]


def _values(dtype, n, rng):
    bits = np.uint32 if dtype == np.float32 else np.uint64
    v = rng.choice(np.array(_SPECIAL, dtype), n)
    nan = np.array([np.nan], dtype).view(bits)[0]
    payload = (nan | bits(0x1234)).view(dtype) if dtype == np.float64 else \
        np.array([nan | bits(0x1234)], bits).view(dtype)[0]
    v[::5] = payload
    v[::7] = -np.asarray(payload, dtype)
    return v


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("shapes", [("n", "n", "n"), ("n", "n", 1), ("n", 1, "n"),
                                    ("n", 1, 1), (1, 1, 1), (1, "n", "n")])
def test_select_matches_where_bit_for_bit(dtype, shapes):
    rng = np.random.default_rng(len(str(shapes)))
    n = 97
    cs, xs, ys = (n if s == "n" else 1 for s in shapes)
    cond = rng.random(cs) < 0.5
    x, y = _values(dtype, xs, rng), _values(dtype, ys, rng)
    want = np.where(cond, x, y)
    got = select(cond, x, y)
    bits = np.uint32 if dtype == np.float32 else np.uint64
    assert got.shape == want.shape and got.dtype == want.dtype
    assert np.array_equal(got.view(bits), want.view(bits))


@pytest.mark.parametrize("precision", ["fp32", "fp16", "ref"])
def test_min_max_cmp_on_signed_zeros_and_nan(precision):
    # d3d9 rules: min = s0 < s1 ? s0 : s1, max = s0 >= s1 ? s0 : s1, cmp = s0 >= 0 ? s1 : s2
    sh = ps2asm.parse("ps_2_0\ndcl t0\ndcl t1\nmov r3, t0\nmov r4, t1\n"
                      "min r0, r3, r4\nmax r1, r3, r4\ncmp r2, r3, r3, r4\n"
                      "mov oC0, r0\nmov oC1, r1\nmov oC2, r2\n")
    a = np.array([[0.0, -0.0, np.nan, 1.0], [-0.0, 0.0, 2.0, np.nan]])
    b = np.array([[-0.0, 0.0, 1.0, np.nan], [0.0, -0.0, np.nan, -1.0]])
    res = sh.run(inputs={"t0": a, "t1": b}, precision=precision)

    def want(pick):
        return np.array([[pick(x, y) for x, y in zip(ra, rb)] for ra, rb in zip(a, b)])

    cases = {"oC0": want(lambda x, y: x if x < y else y),
             "oC1": want(lambda x, y: x if x >= y else y),
             "oC2": want(lambda x, y: x if x >= 0 else y)}
    for name, expected in cases.items():
        got = res[name].astype(np.float64)
        same = (np.signbit(got) == np.signbit(expected)) & \
            ((got == expected) | (np.isnan(got) & np.isnan(expected)))
        assert same.all(), (name, got, expected)
