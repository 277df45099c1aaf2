"""numba source for ``Format.round`` of each float format, special values included.

``rounding_function(fmt)`` gives the source of one scalar function ``x (float64) ->
fmt.round(x)`` (as float64; every value of a format no wider than binary32 converts to
float32 exactly), or None for a format it does not write (fixed point).  It follows
``numerics/formats.py`` case by case: the magnitude's bits rounded to the format's
precision (ties to even, or truncation), then the lanes the numpy code fixes by index:
NaN (kept, or +max_finite for a format without NaN), infinities and overflow (inf, or
+-max_finite when the format saturates or truncates), and results whose rounded magnitude
is below min_normal (a signed zero when subnormals flush, else the subnormal grid's
nearest value).  A float32 input is given as its float64 value: rounding depends only on
the value, so the result is the one ``Format.round`` gives for the float32 array.
"""
from __future__ import annotations

from dataclasses import dataclass

from ...numerics.formats import Format


@dataclass(frozen=True)
class RoundingFunction:
    """One generated scalar function: its name and its source (a ``def``, no decorator)."""

    name: str
    source: str


def rounding_function(fmt: Format) -> RoundingFunction | None:
    """The rounding to ``fmt`` as numba source, or None where it is not written here."""
    if getattr(fmt, "is_fixed", False):
        return None
    m, e = fmt.mantissa_bits, fmt.exponent_bits
    tag = f"m{m}e{e}{'d' if fmt.denormals else 'f'}{fmt.overflow[0]}{fmt.rounding[0]}" \
          f"{'n' if fmt.nan else 'x'}"
    name = f"_round_{tag}"
    drop = 52 - m
    maxf = repr(fmt.max_finite)
    lines = [f"def {name}(x):",
             f"    # {fmt.name}: {m} fraction bits, {e} exponent bits",
             "    if x != x:",
             "        return x" if fmt.nan else f"        return {maxf}",
             "    a = abs(x)",
             "    if a == np.inf:",
             "        return x" if fmt.overflow == "inf" else
             f"        return math.copysign({maxf}, x)"]
    if drop > 0:
        keep = (1 << 63) - (1 << drop)     # the magnitude's kept bits (the sign is 0)
        lines.append("    u = np.float64(a).view(np.int64)")
        if fmt.rounding == "nearest_even":
            lines.append(f"    u = (u + ((u >> {drop}) & 1) + {(1 << (drop - 1)) - 1}) & {keep}")
        else:
            lines.append(f"    u = u & {keep}")
        lines.append("    r = np.int64(u).view(np.float64)")
    else:
        lines.append("    r = a")
    inf_overflow = fmt.overflow == "inf" and fmt.rounding == "nearest_even"
    lines += [f"    if r > {maxf}:",
              "        return math.copysign(np.inf, x)" if inf_overflow else
              f"        return math.copysign({maxf}, x)",
              f"    if r < {fmt.min_normal!r} and a != 0.0:"]
    if not fmt.denormals:
        lines.append("        return math.copysign(0.0, x)")
    else:
        step = "np.rint" if fmt.rounding == "nearest_even" else "np.trunc"
        lines.append(f"        return math.copysign({step}(a / {fmt.min_subnormal!r}) * "
                     f"{fmt.min_subnormal!r}, x)")
    lines.append("    return math.copysign(r, x)")
    return RoundingFunction(name, "\n".join(lines) + "\n")
