"""The value facts behind folding: safe values checked against numpy's float16."""
from __future__ import annotations

import math

import numpy as np

from ps2asm.passes import facts as F


def test_safe_values_are_exactly_the_normal_fp16_numbers_up_to_2_15_and_plus_zero():
    # every fp16 bit pattern (independent reference: numpy's IEEE half precision)
    vals = np.arange(65536, dtype=np.uint32).astype(np.uint16).view(np.float16)
    for v in vals.astype(np.float64):
        expected = (v == 0 and math.copysign(1, v) > 0) or (
            math.isfinite(v) and 2.0 ** -14 <= abs(v) <= 2.0 ** 15)
        assert F.is_safe(v) == expected, v
    assert not F.is_safe(1 / 3) and not F.is_safe(1 + 2 ** -11) and F.is_safe(1 + 2 ** -10)


def test_zero_times_a_finite_non_negative_value_is_plus_zero_but_not_for_maybe_negative():
    texel = F.Fact(0.0, 1.0, False, False)
    assert F.mul(texel, F.exact(0.0)).exact == 0.0
    signed = F.Fact(-1.0, 1.0, False, True)
    r = F.mul(signed, F.exact(0.0))
    assert r.exact is None and r.is_zero and r.negzero  # -1 * +0 is -0 in IEEE, +0 legacy
    assert F.mul(F.TOP, F.exact(0.0)).nan  # inf * 0
    assert F.mul(F.TOP, F.exact(0.0), legacy=True).exact == 0.0


def test_exact_products_and_sums_only_when_every_intermediate_is_safe():
    assert F.mul(F.exact(1.5), F.exact(2.0)).exact == 3.0
    assert F.mul(F.exact(-2.0), F.exact(0.0)).exact is None  # -0 in IEEE
    big = F.exact(2.0 ** 15)
    assert F.dot([(big, F.exact(1.0)), (big, F.exact(1.0))], F.exact(-(2.0 ** 15))).exact is None
    assert F.add(F.exact(1.0), F.exact(2.0 ** -11)).exact is None  # needs 12 bits
    assert F.fraction(F.exact(-0.25)).exact == 0.75
    assert F.of_value(0.1).exact is None and F.of_value(0.1).lo < 0.1 < F.of_value(0.1).hi


def test_nan_free_max_against_a_constant_and_signed_zero_sums():
    z = F.Fact(0.0, 0.0, True, True)
    m = F.maximum(z, F.exact(0.0))
    assert not m.nan and m.is_zero
    assert F.add(m, F.exact(1.0)).exact == 1.0
    texel = F.Fact(0.0, 1.0, False, False)
    assert not F.add(texel, F.Fact(0.0, 0.0, False, True)).negzero  # +0 + -0 = +0
