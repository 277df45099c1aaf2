"""Error figures against an exact, independent computation: ``mul`` by 0.1 in fp16."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

import ps2asm
from ps2asm.analysis.accuracy import accuracy_report, compare_one, shader_workload
from ps2asm.analysis.engines import engine_by_name
from ps2asm.analysis.errors import output_error, quantize8

MUL = ps2asm.parse("ps_2_0\ndcl t0\nmul r0, t0, c0\nmov oC0, r0\n")


def round_to_grid(x: Fraction, spacing: Fraction) -> Fraction:
    """Round to the nearest multiple of ``spacing``, ties to even (exact)."""
    q = x / spacing
    n = math.floor(q)
    rem = q - n
    if rem > Fraction(1, 2) or (rem == Fraction(1, 2) and n % 2):
        n += 1
    return n * spacing


def expected_fp16_mul_error():
    """|fp16(0.1) * 1 - 0.1| and its distance in fp32 ULPs, exactly.

    0.1 lies in [2^-4, 2^-3): fp16 spacing there is 2^-14, fp32 spacing 2^-27."""
    c = Fraction(0.1)                              # the float the constant is given as
    fp16 = round_to_grid(c, Fraction(1, 2 ** 14))
    fp32_ref = round_to_grid(c, Fraction(1, 2 ** 27))
    ulps = abs(fp32_ref - fp16) / Fraction(1, 2 ** 27)
    steps = abs(math.floor(c * 255 + Fraction(1, 2)) - math.floor(fp16 * 255 + Fraction(1, 2)))
    return abs(fp16 - c), ulps, steps


def test_fp16_constant_error_in_ulps_and_steps():
    err_abs, ulps, steps = expected_fp16_mul_error()
    assert ulps.denominator == 1 and ulps == 3277  # sanity of the exact computation itself
    work = shader_workload(MUL, {"t0": np.ones((64, 4), np.float32)}, {"c0": (0.1,) * 4})
    report = accuracy_report(work, [engine_by_name("ref", gl=False),
                                    engine_by_name("fp16", gl=False),
                                    engine_by_name("fp32", gl=False)], repeat=1)
    rows = {r["engine"]: r for r in report["engines"]}
    fp16 = rows["interp fp16"]["errors"]["oC0"]
    assert fp16["ulp_fp32"]["max"] == fp16["ulp_fp32"]["mean"] == float(ulps)
    assert fp16["abs"]["max"] == pytest.approx(float(err_abs), rel=1e-12)
    assert fp16["steps8"]["max"] == steps == 1
    # fp32 holds float32(0.1): the reference rounded to fp32 is the same value, 0 ULPs apart
    assert rows["interp fp32"]["errors"]["oC0"]["ulp_fp32"]["max"] == 0
    assert rows["interp fp32"]["seconds_per_mpx"] > 0


def test_compare_one_prints_the_same_figures():
    inputs = {"t0": np.ones((16, 4), np.float32)}
    res = MUL.run(inputs=inputs, constants={"c0": (0.1,) * 4}, precision="fp16")
    text = compare_one(MUL, inputs, {"c0": (0.1,) * 4}, None, None, res, 0.001, against="ref")
    _, ulps, _ = expected_fp16_mul_error()
    assert f"fp32 ulp max {int(ulps)}" in text and "8-bit steps max 1" in text
    assert "s/Mpx" in text


def test_nan_against_number_is_counted_not_averaged():
    a = np.array([[np.nan, 0.5, 0.25, 1.0]])
    r = np.array([[0.0, 0.5, np.nan, 1.0]])
    err = output_error(a, r, colour=True)
    assert err["nan_mismatch"] == 2 and err["abs"]["max"] == 0
    assert list(quantize8(np.array([np.nan, -1, 0.5, 2.0]))) == [0, 0, 128, 255]
