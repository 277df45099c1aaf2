"""Profile resolution rules and the consistency of every profile's formats."""
import dataclasses

import numpy as np
import pytest

from ps2asm import UsageError
from ps2asm.numerics import (
    FP16,
    FP24,
    FP32,
    PROFILES,
    REF,
    HardwareProfile,
    get_format,
    get_profile,
)

REQUIRED = {"ieee", "d3d9", "r300", "nv30", "nv40", "nv50", "r500", "r600", "warp"}


def test_defaults_and_precision_only():
    p = get_profile()
    assert p.name == "ieee" and p.full == p.partial == p.vertex == FP32
    assert (p.rcp_zero, p.log_zero, p.nrm_zero, p.mul_zero) == ("inf", "inf", "nan", "ieee")
    q = get_profile(precision="fp24")
    d3d9 = PROFILES["d3d9"]
    assert q.full == q.partial == q.vertex == FP24 and q.flt_max == FP24.max_finite
    assert dataclasses.replace(q, full=FP32, partial=FP16, vertex=FP32,
                               flt_max=FP32.max_finite) == d3d9
    assert get_profile(precision=REF).flt_max == REF.max_finite


def test_profile_and_precision_together():
    p = get_profile("nv40", "fp16")
    assert p.full == p.partial == p.vertex == FP16 and p.flt_max == 65504.0
    assert p.pow_mode == PROFILES["nv40"].pow_mode == "exp_log"
    assert get_profile("r300") is PROFILES["r300"]
    custom = dataclasses.replace(PROFILES["ieee"], name="mine", mul_zero="legacy")
    assert get_profile(custom) is custom
    assert get_profile(custom, "fp24").full == FP24


@pytest.mark.parametrize("kwargs,argument", [
    (dict(profile="nv99"), "profile"), (dict(precision="fp8"), "precision"),
    (dict(profile="ieee", precision="half"), "precision"), (dict(profile=3), "profile"),
])
def test_unknown_names_raise_usage_errors_naming_the_argument(kwargs, argument):
    with pytest.raises(UsageError) as e:
        get_profile(**kwargs)
    assert e.value.argument == argument
    with pytest.raises(UsageError):
        get_format("fp12")


def test_bad_rule_values_are_usage_errors():
    with pytest.raises(UsageError) as e:
        dataclasses.replace(PROFILES["ieee"], rcp_zero="infinity")
    assert e.value.argument == "rcp_zero"


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_profile_is_consistent(name):
    p = PROFILES[name]
    assert isinstance(p, HardwareProfile) and p.name == name and p.description
    assert p.flt_max == p.full.max_finite
    for fmt in (p.full, p.partial, p.vertex):
        # the storage dtype holds the format; the compute dtype is at least as wide
        assert np.finfo(fmt.dtype).nmant >= fmt.mantissa_bits
        assert np.dtype(fmt.compute_dtype).itemsize >= np.dtype(fmt.dtype).itemsize
        assert fmt.round(np.float64(1.0)) == 1.0
    # partial precision is never more precise than full precision
    assert p.partial.mantissa_bits <= p.full.mantissa_bits
    assert p.stage_format("vs") == p.vertex and p.stage_format("ps") == p.full
    assert p.stage_format("ps", partial=True) == (p.partial if p.honour_partial else p.full)
    assert p.stage_flt_max("vs") == p.vertex.max_finite


def test_required_profiles_and_their_formats():
    assert REQUIRED <= set(PROFILES)
    assert PROFILES["d3d9"].honour_partial is False
    assert PROFILES["r300"].full == PROFILES["r300"].partial == FP24
    assert not PROFILES["r300"].honour_partial
    for nv in ("nv30", "nv40"):
        assert PROFILES[nv].full == FP32 and PROFILES[nv].partial == FP16
        assert PROFILES[nv].honour_partial
    d = PROFILES["d3d9"]
    assert (d.rcp_zero, d.rsq_zero, d.log_zero, d.nrm_zero, d.pow_mode) == \
        ("flt_max", "flt_max", "flt_max", "flt_max", "direct")
