"""What the specialiser knows about one register component, valid in EVERY format and profile.

A ``Fact`` is a range [lo, hi] plus two flags (may be NaN, may be -0) and, where possible, an
``exact`` value.  Range reasoning is only used to prove that a value is finite (so that
``0 * x`` is a zero) and that it cannot be -0 (so that ``x + 0`` is ``x``); ranges are widened
by a relative 2^-8 plus an absolute 2^-13 at every step, which covers rounding to fp16 (2^-11
relative, flush of fp16 denormals below 2^-14) and every wider format.  Any bound beyond 2^15
counts as infinite, because a value that large may overflow fp16 (max 65504) in one more op.

``exact`` is set only for *safe* values: +0 or a normal fp16 number of magnitude at most 2^15.
Such a value is stored unchanged by every format (fp16, fp24, fp32, float64), so an
instruction computing it gives the same bits everywhere; and a result is only called exact
when the mathematically exact result (computed with fractions) and every intermediate the
interpreter may round (products, partial sums in any order) are safe too.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..ir import Register

INF = math.inf
LIMIT = 2.0 ** 15  # beyond this a bound is treated as a possible overflow to inf
_REL = 2.0 ** -8
_ABS = 2.0 ** -13


def is_safe(v: float) -> bool:
    """+0, or a normal fp16 number with |v| <= 2^15: every format stores it exactly."""
    v = float(v)
    if math.isnan(v) or math.isinf(v):
        return False
    if v == 0:
        return math.copysign(1.0, v) > 0
    a = abs(v)
    if a < 2.0 ** -14 or a > LIMIT:
        return False
    m, _ = math.frexp(a)
    return (m * 2 ** 11).is_integer()


@dataclass(frozen=True)
class Fact:
    lo: float = -INF
    hi: float = INF
    nan: bool = True
    negzero: bool = True
    exact: float | None = None

    @property
    def finite(self) -> bool:
        return not self.nan and -LIMIT <= self.lo and self.hi <= LIMIT

    @property
    def clean(self) -> bool:
        """Neither NaN nor -0: ``x * 1`` and ``x + (+-0)`` give exactly ``x``."""
        return not self.nan and not self.negzero

    @property
    def is_zero(self) -> bool:
        """Some zero (sign unknown unless exact), never NaN."""
        return not self.nan and self.lo == 0 and self.hi == 0

    @property
    def nonneg(self) -> bool:
        return self.lo >= 0 and not self.negzero and not self.nan


TOP = Fact()
# the fact of one register component: reg_fact(register, component)
RegFact = Callable[["Register", int], Fact]


def exact(v: float) -> Fact:
    return Fact(v, v, False, False, v)


def of_value(v: float) -> Fact:
    """A known value that some format may round (constants of the scene or a def)."""
    v = float(v)
    if is_safe(v):
        return exact(v)
    if math.isnan(v):
        return TOP
    neg0 = v == 0 and math.copysign(1.0, v) < 0
    return widen(Fact(v, v, False, neg0 or v < 0))


def _down(x: float) -> float:
    if x == 0:
        return 0.0  # rounding keeps a zero a zero
    if x < 0:
        return x - abs(x) * _REL - _ABS
    return max(0.0, x - x * _REL - _ABS)  # rounding never turns a positive value negative


def widen(f: Fact) -> Fact:
    if f.exact is not None:
        return f
    lo, hi = _down(f.lo), -_down(-f.hi)
    if lo < -LIMIT:
        lo = -INF
    if hi > LIMIT:
        hi = INF
    if math.isnan(lo) or math.isnan(hi):
        return TOP
    return Fact(lo, hi, f.nan, f.negzero or lo < 0)


def _negzero(lo: float, *inputs: Fact) -> bool:
    """A result can be -0 only if it can be <= 0 and some input can be negative or -0."""
    return lo <= 0 and any(f.negzero or f.lo < 0 for f in inputs)


def join(a: Fact, b: Fact) -> Fact:
    same = a.exact is not None and b.exact is not None and a.exact == b.exact
    return Fact(min(a.lo, b.lo), max(a.hi, b.hi), a.nan or b.nan, a.negzero or b.negzero,
                a.exact if same else None)


def neg(f: Fact) -> Fact:
    if f.exact is not None and f.exact != 0:
        return exact(-f.exact)
    return Fact(-f.hi, -f.lo, f.nan, f.lo <= 0 <= f.hi)  # -(+0) is -0


def _has_inf(f: Fact) -> bool:
    return f.lo == -INF or f.hi == INF


def _contains_zero(f: Fact) -> bool:
    return f.lo <= 0 <= f.hi


def add(a: Fact, b: Fact) -> Fact:
    ex = exact_binary(a, b, lambda x, y: x + y)
    if ex is not None:
        return exact(ex)
    if a.is_zero and b.exact is not None:
        return b  # (+-0) + b is b for every b that is not -0 (exact values never are)
    if b.is_zero and a.exact is not None:
        return a
    nan = a.nan or b.nan or (a.lo == -INF and b.hi == INF) or (a.hi == INF and b.lo == -INF)
    lo, hi = a.lo + b.lo, a.hi + b.hi
    if math.isnan(lo) or math.isnan(hi):
        return TOP
    # IEEE sums are -0 only when both addends are -0 (or a negative sum flushes to -0)
    return widen(Fact(lo, hi, nan, (a.negzero and b.negzero) or lo < 0))


def mul(a: Fact, b: Fact, legacy: bool = False) -> Fact:
    """a*b; ``legacy``: only profiles where 0 * anything is +0 need to agree."""
    if legacy and (a.exact == 0 or b.exact == 0):
        return exact(0.0)
    ex = exact_binary(a, b, lambda x, y: x * y)
    # (an exact product has exact factors)
    if ex is not None and not (ex == 0 and ((a.exact or 0.0) < 0 or (b.exact or 0.0) < 0)):
        return exact(ex)  # (0 * negative is -0 in IEEE but +0 in legacy mul: not exact)
    nan = a.nan or b.nan or (_contains_zero(a) and _has_inf(b)) or \
        (_contains_zero(b) and _has_inf(a))
    prods = [x * y for x in (a.lo, a.hi) for y in (b.lo, b.hi)]
    prods = [0.0 if math.isnan(p) else p for p in prods]
    lo, hi = min(prods), max(prods)
    if (a.exact == 0 and b.nonneg and b.finite) or (b.exact == 0 and a.nonneg and a.finite):
        return exact(0.0)  # +0 times a finite non-negative value: +0 in IEEE and legacy mul
    return widen(Fact(lo, hi, nan, _negzero(lo, a, b)))


# min/max: with the D3D9 rule (s0 < s1 ? s0 : s1) a NaN s0 gives s1, and IEEE minNum/maxNum
# drop the NaN: in both profiles the result is NaN only if s1 is.
def minimum(a: Fact, b: Fact) -> Fact:
    if a.exact is not None and b.exact is not None:
        return exact(a.exact if a.exact < b.exact else b.exact)
    return Fact(min(a.lo, b.lo), min(a.hi, b.hi), b.nan, a.negzero or b.negzero)


def maximum(a: Fact, b: Fact) -> Fact:
    if a.exact is not None and b.exact is not None:
        return exact(a.exact if a.exact >= b.exact else b.exact)
    return Fact(max(a.lo, b.lo), max(a.hi, b.hi), b.nan, a.negzero or b.negzero)


def absolute(f: Fact) -> Fact:
    if f.exact is not None:
        return exact(abs(f.exact))
    if f.lo >= 0:
        lo, hi = f.lo, f.hi
    elif f.hi <= 0:
        lo, hi = -f.hi, -f.lo
    else:
        lo, hi = 0.0, max(-f.lo, f.hi)
    return Fact(lo, hi, f.nan, False)


def saturate(f: Fact) -> Fact:
    if f.exact is not None:
        return exact(min(max(f.exact, 0.0), 1.0))
    lo, hi = min(max(f.lo, 0.0), 1.0), max(min(f.hi, 1.0), 0.0)
    return Fact(lo, hi, f.nan, f.negzero or f.lo < 0)


def fraction(f: Fact) -> Fact:
    if f.exact is not None:
        q = Fraction(f.exact) - math.floor(f.exact)
        if _safe_frac(q):
            return exact(float(q))
    if not f.finite:
        return TOP
    return Fact(0.0, 1.0, False, _negzero(0.0, f))


def select_ge0(s0: Fact, s1: Fact, s2: Fact) -> Fact:
    """cmp: s0 >= 0 (so -0 too) picks s1; NaN picks s2."""
    if not s0.nan and s0.lo >= 0:
        return s1
    if not s0.nan and s0.hi < 0:
        return s2
    return join(s1, s2)


def compare(a: Fact, b: Fact, less: bool) -> Fact:
    """slt (less) / sge: 1.0 or 0.0."""
    if not a.nan and not b.nan:
        if a.hi < b.lo:
            return exact(1.0 if less else 0.0)
        if a.lo >= b.hi:
            return exact(0.0 if less else 1.0)
    return Fact(0.0, 1.0, False, False)


# -- exact arithmetic ---------------------------------------------------------------------

def _safe_frac(q: Fraction) -> bool:
    return is_safe(float(q)) and Fraction(float(q)) == q


def exact_sum(terms: list[Fraction]) -> float | None:
    """The exact sum when it and every partial sum (any order) are safe, else None."""
    for r in range(1, len(terms) + 1):
        for combo in combinations(terms, r):
            if not _safe_frac(sum(combo, Fraction(0))):
                return None
    return float(sum(terms, Fraction(0)))


def dot(pairs: list[tuple[Fact, Fact]], extra: Fact | None = None,
        legacy: bool = False) -> Fact:
    """Sum of products (+ extra), as dp3/dp4/dp2add/mad/m*x* compute it."""
    terms = [mul(a, b, legacy) for a, b in pairs] + ([extra] if extra is not None else [])
    if all(t.exact is not None for t in terms):
        ex = exact_sum([Fraction(t.exact) for t in terms if t.exact is not None])
        if ex is not None:
            return exact(ex)
    acc = _strip(terms[0])
    for t in terms[1:]:
        acc = _strip(add(acc, t))
    return acc


def _strip(f: Fact) -> Fact:
    return Fact(f.lo, f.hi, f.nan, f.negzero) if f.exact is not None else f


def exact_binary(a: Fact, b: Fact,
                 op: Callable[[Fraction, Fraction], Fraction]) -> float | None:
    if a.exact is None or b.exact is None:
        return None
    q = op(Fraction(a.exact), Fraction(b.exact))
    return float(q) if _safe_frac(q) else None


def lerp(s0: Fact, s1: Fact, s2: Fact, legacy: bool = False) -> Fact:
    """lrp in either of its usual forms: s2 + s0*(s1-s2) or s0*s1 + (1-s0)*s2."""
    one = exact(1.0)
    a = add(s2, mul(s0, add(s1, neg(s2)), legacy))
    b = add(mul(s0, s1, legacy), mul(add(one, neg(s0)), s2, legacy))
    return join(a, b)
