"""Independent references for the interpreter tests: exact rational arithmetic and a
rounding function written from the format definitions (not from ps2asm.numerics)."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

# name -> (stored mantissa bits, exponent bits, subnormals kept, overflow saturates)
FORMATS = {
    "fp32": (23, 8, True, False),
    "fp24": (16, 7, False, True),   # R300-style default of ps2asm: flush, saturate
    "fp16": (10, 5, True, False),
    "ref": (52, 11, True, False),
}


def _exponent(a: Fraction) -> int:
    """floor(log2(a)) for a > 0, exactly."""
    e = a.numerator.bit_length() - a.denominator.bit_length()
    if Fraction(2) ** e > a:
        e -= 1
    elif Fraction(2) ** (e + 1) <= a:
        e += 1
    return e


def round_to(q, name: str):
    """q (a Fraction, or inf) rounded to nearest-even in format ``name``; returns a float."""
    m, e, subnormals, saturate = FORMATS[name]
    if isinstance(q, float):
        if math.isnan(q):
            return q
        if math.isinf(q):
            return math.copysign(_max(name), q) if saturate else q
        q = Fraction(q)
    if q == 0:
        return 0.0
    bias = 2 ** (e - 1) - 1
    emin = 1 - bias
    sign = -1 if q < 0 else 1
    a = abs(q)
    quantum = Fraction(2) ** (max(_exponent(a), emin) - m)
    r = round(a / quantum) * quantum  # round() of a Fraction is round-half-even
    if not subnormals and r < Fraction(2) ** emin:
        return math.copysign(0.0, sign)
    if r > Fraction(_max(name)):
        return sign * (_max(name) if saturate else math.inf)
    return sign * float(r)


def _max(name: str) -> float:
    m, e, _, _ = FORMATS[name]
    return (2 - 2.0 ** -m) * 2.0 ** (2 ** (e - 1) - 1)


def ulp(x: float, name: str) -> float:
    """Spacing of format ``name`` at |x| (normal range; min normal spacing below it)."""
    m, e, _, _ = FORMATS[name]
    emin = 2 - 2 ** (e - 1)
    if x == 0 or not math.isfinite(x):
        return 2.0 ** (emin - m)
    return 2.0 ** (max(math.floor(math.log2(abs(x))), emin) - m)


def representable(rng: np.random.Generator, shape, name: str, lo=-4, hi=4) -> np.ndarray:
    """Random nonzero values with the format's mantissa width and exponents in [lo, hi]."""
    m = FORMATS[name][0]
    frac = rng.integers(0, 2 ** min(m, 52), size=shape, dtype=np.int64).astype(np.float64)
    mant = 1.0 + frac / 2.0 ** min(m, 52)
    exp = rng.integers(lo, hi + 1, size=shape)
    sign = rng.choice([-1.0, 1.0], size=shape)
    return sign * np.ldexp(mant, exp)


def ulp_error(actual: float, exact: float, name: str) -> float:
    return abs(actual - exact) / ulp(exact, name)
