"""def values are rounded from the decimal text straight to float32 (nearest, ties to even).

The reference below is exact rational arithmetic over float32 bit patterns; it shares no
code with the parser's rounding (which takes a fast path through a Python float).
"""
from __future__ import annotations

import decimal
from fractions import Fraction

from hypothesis import given
from hypothesis import strategies as st

import ps2asm
from ps2asm.ir import float32_bits, float32_from_bits

INF_BITS = 0x7F800000


def exact(bits: int) -> Fraction:
    return Fraction(2) ** 128 if bits >= INF_BITS else Fraction(float32_from_bits(bits))


def reference_bits(value: Fraction) -> int:
    """Bits of the float32 nearest to value >= 0 (ties to even; past the top: inf)."""
    lo, hi = 0, INF_BITS - 1  # binary search: the largest finite pattern <= value
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if exact(mid) <= value:
            lo = mid
        else:
            hi = mid - 1
    if exact(lo) == value:
        return lo
    below, above = value - exact(lo), exact(lo + 1) - value
    if below < above:
        return lo
    if above < below:
        return lo + 1
    return lo if lo % 2 == 0 else lo + 1


def decimal_text(value: Fraction) -> str:
    with decimal.localcontext() as ctx:
        ctx.prec = 2000  # dyadic rationals have finite expansions: this is exact here
        text = format(decimal.Decimal(value.numerator) / decimal.Decimal(value.denominator), "f")
    return text


def parsed_bits(text: str) -> int:
    (d,) = ps2asm.parse(f"vs_2_0\ndef c0, {text}, 0, 0, 0\n", validate=False).program.statements
    return float32_bits(d.values[0])


@given(st.integers(0, INF_BITS - 1), st.sampled_from([-1, 0, 1]), st.integers(30, 80))
def test_near_midpoints_round_like_exact_arithmetic(bits, side, digits):
    # The midpoint between two float32 neighbours, nudged by far less than a double's ulp:
    # a double rounds every such text to the midpoint itself, so only direct rounding is right.
    middle = (exact(bits) + exact(bits + 1)) / 2
    value = middle + side * middle / 10 ** digits
    text = decimal_text(value)
    assert parsed_bits(text) == reference_bits(value)


@given(st.integers(0, INF_BITS - 1), st.integers(1, 9))
def test_short_decimals_round_like_exact_arithmetic(bits, significant):
    text = f"{float32_from_bits(bits):.{significant}e}"
    assert parsed_bits(text) == reference_bits(Fraction(decimal.Decimal(text)))


def test_known_roundings():
    assert parsed_bits("0.1") == 0x3DCCCCCD
    assert parsed_bits("16777217") == 0x4B800000  # tie between 2**24 and 2**24 + 2: even
    assert parsed_bits("16777217.000000000000000000001") == 0x4B800001  # above the tie
    # FLT_MAX + ulp/2 exactly ties to "even", which is inf; just below it stays finite.
    assert parsed_bits("340282356779733661637539395458142568448") == INF_BITS
    # This text reads as a double equal to that tie, but the decimal is below it.
    assert parsed_bits("3.4028235677973366e38") == 0x7F7FFFFF
    assert parsed_bits("3.40282356779733661637539395458142568447e38") == 0x7F7FFFFF
    assert parsed_bits("1e-46") == 0  # below half the smallest subnormal
    assert parsed_bits("1.4e-45") == 1
