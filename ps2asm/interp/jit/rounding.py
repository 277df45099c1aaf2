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
    """The rounding to ``fmt`` as a numba function's source, or None where it is not
    written here."""
    body = rounding_lines(fmt, "x", "r", "_")
    if body is None:
        return None
    name = f"_round_{_tag(fmt)}"
    lines = [f"def {name}(x):", f"    # {fmt.name}: {fmt.mantissa_bits} fraction bits, "
             f"{fmt.exponent_bits} exponent bits"] + ["    " + ln for ln in body] + \
        ["    return r"]
    return RoundingFunction(name, "\n".join(lines) + "\n")


def _tag(fmt: Format) -> str:
    return f"m{fmt.mantissa_bits}e{fmt.exponent_bits}{'d' if fmt.denormals else 'f'}" \
           f"{fmt.overflow[0]}{fmt.rounding[0]}{'n' if fmt.nan else 'x'}"


def rounding_lines(fmt: Format, x: str, out: str, tmp: str) -> list[str] | None:
    """Straight-line statements setting ``out`` to ``fmt.round(x)`` (float64 scalars; the
    temporaries are named ``tmp`` + a letter), or None where the format is not written here.

    Each special case is a select, not a branch, and the statements go inline into the
    generated loop (a call per step would stop LLVM inlining once a function grows), so
    the loops stay vectorised; NaN compares false everywhere until its own select."""
    if getattr(fmt, "is_fixed", False):
        return None
    a, u, r = f"{tmp}a", f"{tmp}u", f"{tmp}r"
    drop = 52 - fmt.mantissa_bits
    maxf = repr(fmt.max_finite)
    lines = [f"{a} = abs({x})"]
    if drop > 0:
        keep = (1 << 63) - (1 << drop)     # the magnitude's kept bits (the sign is 0)
        lines.append(f"{u} = np.float64({a}).view(np.int64)")
        if fmt.rounding == "nearest_even":
            lines.append(f"{u} = ({u} + (({u} >> {drop}) & 1) + {(1 << (drop - 1)) - 1}) & {keep}")
        else:
            lines.append(f"{u} = {u} & {keep}")
        lines.append(f"{r} = np.int64({u}).view(np.float64)")
    else:
        lines.append(f"{r} = {a}")
    if fmt.overflow == "saturate":
        over = maxf                      # overflow and infinities
    elif fmt.rounding == "nearest_even":
        over = "np.inf"                  # IEEE: a finite overflow rounds to inf
    else:
        over = f"({a} if {a} == np.inf else {maxf})"   # truncation stops at max_finite
    lines.append(f"{r} = {over} if {r} > {maxf} else {r}")
    if not fmt.denormals:   # a rounded magnitude below min_normal flushes (0 itself too)
        lines.append(f"{r} = 0.0 if {r} < {fmt.min_normal!r} else {r}")
    else:
        step = "np.rint" if fmt.rounding == "nearest_even" else "np.trunc"
        sub = fmt.min_subnormal
        lines.append(f"{r} = {step}({a} / {sub!r}) * {sub!r} if {r} < {fmt.min_normal!r} "
                     f"else {r}")
    lines.append(f"{r} = math.copysign({r}, {x})")
    lines.append(f"{out} = {x} if {x} != {x} else {r}" if fmt.nan else
                 f"{out} = {maxf} if {x} != {x} else {r}")
    return lines
