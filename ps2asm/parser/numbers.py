"""Number literals of def/defi and of relative-address offsets.

A hexadecimal literal (``0xbf000000``, as Microsoft's sources write) is a bit pattern: in
``def`` the float32 with those bits (-0.5), in ``defi`` the 32-bit integer (``0xffffffff``
is -1).  A minus before it negates the value, as before a decimal.

A ``def`` value is what the float32 token stream holds, so decimal text is rounded to the
nearest float32 (ties to even) directly.  Going through a Python float first would round
twice; that differs from direct rounding only when the double lands exactly halfway between
two float32 values, and then the exact decimal value decides.
"""
from __future__ import annotations

import math
import re

from ..ir import float32_bits, float32_from_bits, to_float32

_INTEGER = re.compile(r"\d+")
_HEX = re.compile(r"0[xX][0-9A-Fa-f]+")
_FLOAT_BITS_INF = 0x7F800000
_TWO_128 = 2.0 ** 128  # where inf would sit if the float32 exponent went on


def is_integer_literal(text: str) -> bool:
    """``12`` yes; ``12.``, ``1e3``, ``1f`` no (defi and offsets take plain integers)."""
    return _INTEGER.fullmatch(text) is not None


INT32_MIN, INT32_MAX = -(2 ** 31), 2 ** 31 - 1


def integer_value(text: str, negative: bool = False) -> int | None:
    """The signed value of an integer literal, or None when it does not fit 32 bits."""
    digits = text.lstrip("0") or "0"
    if len(digits) > 10:
        return None
    value = -int(digits) if negative else int(digits)
    return value if INT32_MIN <= value <= INT32_MAX else None


def is_hex_literal(text: str) -> bool:
    return _HEX.fullmatch(text) is not None


def hex_bits(text: str) -> int | None:
    """The 32-bit pattern of ``0x...``, or None when it needs more than 32 bits."""
    value = int(text, 16)
    return value if value < 1 << 32 else None


def float32_of_bits(bits: int) -> float:
    """The float32 whose bit pattern is ``bits`` (a NaN pattern is the canonical NaN)."""
    value = float32_from_bits(bits)
    return math.nan if math.isnan(value) else value


def int32_of_bits(bits: int) -> int:
    """The signed 32-bit integer with the bit pattern ``bits`` (two's complement)."""
    return bits - (1 << 32) if bits >= 1 << 31 else bits


def decimal_text(text: str) -> str:
    """The literal without its optional ``f`` suffix (``1.0f`` → ``1.0``)."""
    return text[:-1] if text[-1:] in "fF" else text


def float32_value(text: str) -> float:
    """Correctly rounded float32 of a non-negative decimal literal (``.5``, ``1e-6``, ``2.f``)."""
    digits = decimal_text(text)
    double = float(digits)
    single = to_float32(double)
    if double == 0 or math.isinf(double) or single == double:
        return single
    # The neighbours of the double among float32 values (inf counts as 2**128 here).
    bits = float32_bits(single)
    if single < double:
        low, high_bits = single, bits + 1
    else:
        low, high_bits = float32_from_bits(bits - 1), bits
    high = _TWO_128 if high_bits >= _FLOAT_BITS_INF else float32_from_bits(high_bits)
    middle = (low + high) / 2  # exact in float64: two float32 neighbours' midpoint has 25 bits
    if double != middle:
        return single  # not a tie: the double's rounding is the decimal's rounding
    # here, not at module level: only a tie needs exact arithmetic, which costs start-up time
    from decimal import Decimal
    from fractions import Fraction

    exact = Fraction(Decimal(digits))  # Decimal: no limit on the digit count
    if exact == middle:
        return single  # a true tie: struct's conversion already rounded it to even
    if exact > middle:
        return float32_from_bits(high_bits) if high_bits < _FLOAT_BITS_INF else math.inf
    return low
