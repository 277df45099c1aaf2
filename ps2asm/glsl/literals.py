"""GLSL spellings of float32 values that read back bit for bit.

Finite values use the shortest decimal that round-trips through float64 -> float32 (what
glslang and Mesa do with a literal).  NaN and infinities have no literal: targets with bit
casts spell them ``uintBitsToFloat(0x...u)`` (keeping the payload); GLSL 1.10 and ES 1.00
fall back on IEEE constant folding, ``(0.0/0.0)`` and ``(1.0/0.0)``.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

from ..ir import float32_bits, format_float32, to_float32
from .targets import Target

FLT_MAX = 3.4028234663852886e38


def float_literal(value: float, target: Target) -> str:
    value = to_float32(float(value))
    if math.isnan(value) or math.isinf(value):
        if target.bit_casts:
            return f"uintBitsToFloat(0x{float32_bits(value):08x}u)"
        if math.isnan(value):
            return "(0.0/0.0)"
        return "(1.0/0.0)" if value > 0 else "(-1.0/0.0)"
    text = format_float32(value)
    if "e" in text:
        mant, exp = text.split("e")
        if "." not in mant:
            mant += ".0"
        return f"{mant}e{exp}"
    if "." not in text:
        text += ".0"
    return text


def vec4_literal(values: Iterable[float], target: Target) -> str:
    return "vec4(" + ", ".join(float_literal(v, target) for v in values) + ")"
