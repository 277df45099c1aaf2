"""Numerics layer: register formats (fp32, fp24, fp16, float64 ref), rounding to them,
and hardware profiles (formats plus special-value rules)."""
from .formats import (
    FORMATS,
    FP16,
    FP24,
    FP24_IEEE,
    FP32,
    REF,
    Format,
    bits_of,
    from_bits,
    get_format,
)
from .profiles import FP32_NO_NAN, PROFILES, HardwareProfile, get_profile

__all__ = ["FORMATS", "FP16", "FP24", "FP24_IEEE", "FP32", "FP32_NO_NAN", "PROFILES", "REF",
           "Format", "HardwareProfile", "bits_of", "from_bits", "get_format", "get_profile"]
