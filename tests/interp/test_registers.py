"""Register accuracy: masks, swizzles, negate, _sat, _pp, initial values, profile specials."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import ps2asm
from ps2asm.numerics.profiles import PROFILES

FLT_MAX32 = float(np.finfo(np.float32).max)


def run_ps(body, inputs=None, constants=None, **kw):
    return ps2asm.parse("ps_2_0\n" + body).run(inputs=inputs, constants=constants, **kw)


def test_write_mask_keeps_other_components():
    res = run_ps("def c0, 1, 2, 3, 4\ndef c1, 9, 8, 7, 6\nmov r0, c0\nmov r0.yw, c1\nmov oC0, r0\n")
    assert list(res["oC0"]) == [1, 8, 3, 6]


def test_swizzles_and_negate():
    res = run_ps("def c0, 1, 2, 3, 4\nmov r0, -c0.wzyx\nmov r1, c0.yzxw\nadd r0, r0, r1\n"
                 "mov oC0, r0\n")
    # -(4, 3, 2, 1) + (2, 3, 1, 4)
    assert list(res["oC0"]) == [-2, 0, -1, 3]


def test_swizzle_within_one_register_reads_before_writing():
    res = run_ps("def c0, 1, 2, 3, 4\nmov r0, c0\nmov r0, r0.wzyx\nmov oC0, r0\n")
    assert list(res["oC0"]) == [4, 3, 2, 1]


def test_scalar_instruction_replicates_into_the_mask():
    res = run_ps("def c0, 4, 2, 3, 4\nmov r0, c0\nrcp r0.yz, c0.x\nmov oC0, r0\n")
    assert list(res["oC0"]) == [4, 0.25, 0.25, 4]


@pytest.mark.parametrize("precision", ["fp32", "fp24", "fp16", "ref"])
def test_saturate_clamps_and_nan_becomes_zero(precision):
    vals = np.array([[-2.0, 0.25, 7.0, np.nan]])
    res = run_ps("dcl t0\nmov_sat r0, t0\nmov oC0, r0\n", {"t0": vals}, profile="ieee",
                 precision=precision)
    # fp24 (R300 style) has no NaN: the NaN input enters as +max_finite and saturates to 1
    nan_sat = 1.0 if precision == "fp24" else 0.0
    assert list(res["oC0"][0]) == [0.0, 0.25, 1.0, nan_sat]


def test_partial_precision_rounds_to_fp16_only_where_honoured():
    x = np.array([[1 + 2.0 ** -12, 0, 0, 0]])  # exact in fp32, not in fp16 (10 bits)
    body = "dcl t0\nmov r0, t0\nadd_pp r1, r0, r0\nadd r2, r0, r0\nmov r0.x, r1.x\n" \
           "mov r0.y, r2.x\nmov oC0, r0\n"
    nv30 = run_ps(body, {"t0": x}, profile="nv30")["oC0"][0]
    assert nv30[0] == 2.0                      # 2 + 2^-11 rounds to 2 in fp16 (ties to even)
    assert nv30[1] == 2 + 2.0 ** -11            # full precision keeps it
    ieee = run_ps(body, {"t0": x}, profile="ieee")["oC0"][0]
    assert ieee[0] == ieee[1] == 2 + 2.0 ** -11  # _pp ignored


def test_fp24_rounds_inputs_and_results():
    x = np.array([[1 + 2.0 ** -20, 1 + 2.0 ** -16, 3, 0]])  # 2^-20 is below fp24's 16 bits
    res = run_ps("dcl t0\nmov r0, t0\nmul r0.z, r0.y, r0.y\nmov oC0, r0\n", {"t0": x},
                 precision="fp24")["oC0"][0]
    assert res[0] == 1.0
    assert res[1] == 1 + 2.0 ** -16
    assert res[2] == 1 + 2.0 ** -15  # (1 + 2^-16)^2 = 1 + 2^-15 + 2^-32 -> 1 + 2^-15


def test_unset_constants_read_zero_and_def_overrides_api():
    res = run_ps("def c1, 5, 5, 5, 5\nmov r0, c0\nadd r0, r0, c1\nadd r0, r0, c2\nmov oC0, r0\n",
                 constants={"c1": (1, 1, 1, 1), "c2": 2})
    assert list(res["oC0"]) == [7, 5, 5, 5]  # c0 = 0, def c1 wins, c2 = (2, 0, 0, 0)


def test_missing_input_components_read_0_0_0_1():
    res = run_ps("dcl t0\ndcl v0\nmov r0, t0\nadd r0, r0, v0\nmov oC0, r0\n",
                 {"t0": np.array([[0.5, 0.25]]), "v0": None})
    assert list(res["oC0"][0]) == [0.5, 0.25, 0, 2]  # t0 = (.5,.25,0,1), v0 = None


def test_color_inputs_quantised_to_8_bits_in_profiles_that_say_so():
    v = np.array([[0.31, 1.5, -1, 0.5]])  # 0.31 * 255 = 79.05 -> 79
    r300 = run_ps("dcl v0\nmov oC0, v0\n", {"v0": v}, profile="r300")["oC0"][0]
    # fp24 keeps 17 significant bits: 79/255 within half an fp24 ulp (2^-18 at 0.3)
    assert list(r300[:3]) == [pytest.approx(79 / 255, abs=2 ** -19), 1.0, 0.0]
    ieee = run_ps("dcl v0\nmov oC0, v0\n", {"v0": v}, profile="ieee")["oC0"][0]
    assert ieee[0] == np.float32(0.31) and ieee[1] == 1.5


# ---- profile special values --------------------------------------------------------------

def special(op_line, x, profile, defs=""):
    body = f"dcl t0\n{defs}mov r0, t0\n{op_line}\nmov oC0, r1\n"
    return run_ps(body, {"t0": np.array([x], float)}, profile=profile)["oC0"][0]


@pytest.mark.parametrize("profile,want", [("ieee", math.inf), ("d3d9", FLT_MAX32)])
def test_rcp_and_rsq_of_zero(profile, want):
    assert special("rcp r1, r0.x", [0, 0, 0, 0], profile)[0] == want
    assert special("rcp r1, r0.x", [-0.0, 0, 0, 0], profile)[0] == -want
    assert special("rsq r1, r0.x", [-0.0, 0, 0, 0], profile)[0] == want


@pytest.mark.parametrize("profile,want", [("ieee", -math.inf), ("d3d9", -FLT_MAX32)])
def test_log_of_zero(profile, want):
    assert special("log r1, r0.x", [0, 0, 0, 0], profile)[0] == want


def test_nrm_of_zero_per_profile():
    z = [0, 0, 0, 2]
    ieee = special("nrm r1, r0", z, "ieee")
    assert np.isnan(ieee[:3]).all() and ieee[3] == math.inf          # 0 * inf, 2 * inf
    assert list(special("nrm r1, r0", z, "nv50")) == [0, 0, 0, 0]   # nrm_zero 'zero'
    d = special("nrm r1, r0", z, "d3d9")                             # k = FLT_MAX
    assert list(d[:3]) == [0, 0, 0] and d[3] == math.inf             # 2 * FLT_MAX overflows


def test_pow_zero_zero():
    assert special("pow r1, r0.x, r0.y", [0, 0, 0, 0], "ieee")[0] == 1.0   # direct
    assert np.isnan(special("pow r1, r0.x, r0.y", [0, 0, 0, 0], "warp")[0])  # exp2(0*-inf)


def test_legacy_multiply_zero_times_inf():
    defs = "def c0, 0, 0, 0, 0\n"
    body = "mul r1, r0, c0\nmad r2, c0, r0, r1\ndp4 r2.y, r0, c0\nmov r1, r2"
    x = [math.inf, math.nan, 1, -math.inf]
    ieee = special(body, x, "ieee", defs)
    assert np.isnan(ieee[0]) and np.isnan(ieee[1]) and ieee[2] == 0
    legacy = special(body, x, "nv50", defs)
    assert list(legacy) == [0, 0, 0, 0]


def test_cmp_nan_rule():
    defs = "def c0, 1, 1, 1, 1\ndef c1, 2, 2, 2, 2\n"
    body = "mov r2, c1\ncmp r1, r0, c0, r2"
    assert special(body, [math.nan, 0, -0.0, -1], "ieee", defs).tolist() == [2, 1, 1, 2]
    src1 = replace(PROFILES["ieee"], cmp_nan="src1")
    assert special(body, [math.nan, 0, -0.0, -1], src1, defs).tolist() == [1, 1, 1, 2]


def test_min_max_nan_rules():
    defs = "def c0, 1, 1, 1, 1\n"
    body = "min r1.x, r0, c0\nmax r1.y, r0, c0\nmov r1.zw, c0"
    d3d9 = special(body, [math.nan] * 4, "d3d9", defs)   # comparison false: s1
    assert d3d9[0] == 1 and d3d9[1] == 1
    ieee_mm = replace(PROFILES["d3d9"], minmax="ieee")
    mm = special(body, [math.nan] * 4, ieee_mm, defs)    # NaN loses
    assert mm[0] == 1 and mm[1] == 1
    body2 = "min r1.x, c0, r0\nmax r1.y, c0, r0\nmov r1.zw, c0"
    assert np.isnan(special(body2, [math.nan] * 4, "d3d9", defs)[:2]).all()
    assert (special(body2, [math.nan] * 4, ieee_mm, defs)[:2] == 1).all()


def test_texkill_marks_lanes_with_any_negative_component():
    t = np.array([[0, 0, 0, 0], [1, 1, 1, -0.5], [-1, 1, 1, 1], [np.nan, 0, 0, 0]], float)
    res = run_ps("dcl t0\ndef c0, 1, 1, 1, 1\ntexkill t0\nmov oC0, c0\n", {"t0": t})
    assert res.killed.tolist() == [False, True, True, False]
