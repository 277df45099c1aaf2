"""Independent exact rounding reference (Python integers and Fractions, one value at a time).

It knows nothing of ps2asm's bit tricks: it finds the binade of the exact value, divides by
the ULP, and applies the rounding rule to the exact remainder.  Tininess for flush-to-zero
formats is detected after rounding with an unbounded exponent (IEEE 754's "after rounding").
"""
from __future__ import annotations

import math
from fractions import Fraction


def exact_round(x: float, m: int, e: int, *, denormals=True, overflow="inf",
                rounding="nearest_even", nan=True) -> float:
    bias = (1 << (e - 1)) - 1
    emin, emax = 1 - bias, bias
    maxf = (2 - Fraction(1, 1 << m)) * Fraction(2) ** emax
    if math.isnan(x):
        return math.nan if nan else float(maxf)
    if math.isinf(x):
        return x if overflow == "inf" else math.copysign(float(maxf), x)
    if x == 0:
        return x
    num, den = abs(x).as_integer_ratio()        # exact; den is a power of two
    E = num.bit_length() - den.bit_length()
    if (num << max(0, -E)) < (den << max(0, E)):  # 2**E > |x|
        E -= 1
    E_eff = max(E, emin) if denormals else E
    ulp = Fraction(2) ** (E_eff - m)
    # n = |x| / ulp as an exact integer part and remainder
    scaled_num, scaled_den = (num << max(0, m - E_eff)), (den << max(0, E_eff - m))
    fl, rem = divmod(scaled_num, scaled_den)
    if rounding == "nearest_even" and (2 * rem > scaled_den or
                                       (2 * rem == scaled_den and fl % 2)):
        fl += 1
    r = fl * ulp
    if r > maxf:
        if overflow == "inf" and rounding == "nearest_even":
            return math.copysign(math.inf, x)
        return math.copysign(float(maxf), x)
    if not denormals and r < Fraction(2) ** emin:
        return math.copysign(0.0, x)
    return math.copysign(float(r), x)


def fmt_kwargs(fmt) -> dict:
    return dict(denormals=fmt.denormals, overflow=fmt.overflow, rounding=fmt.rounding,
                nan=fmt.nan)
