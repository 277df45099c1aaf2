"""The vendor profiles against Wine's fp_special_test colours (tests/conformance/wine_visual).

A small scalar model of the test's shaders (written here, independent of ps2asm.interp)
applies a profile's special-value rules and its formats' rounding; the resulting colour must
match the profile's vendor column within the test's tolerance.  The one known gap: nv40
shows NaN as green 1.0, which no rule here produces (see ps2asm.numerics.profiles).
"""
import json
import math

import numpy as np
import pytest

from ps2asm.numerics import PROFILES

VENDORS = ["r500", "r600", "nv40", "nv50", "warp"]
NV40_NAN_GAP = {"pow", "nrm", "def1"}     # nv40 reads 00ff00 there; the model gives 008000


def _cases(conformance):
    data = json.loads((conformance / "wine_visual" / "cases.json").read_text())
    return {c["variant"]: c for c in data["cases"] if c["test_function"] == "fp_special_test"}


class Stage:
    def __init__(self, profile, fmt, regs):
        self.p, self.fmt, self.regs = profile, fmt, regs
        self.maxf = fmt.max_finite

    def rnd(self, v):
        return float(self.fmt.round(np.float64(v)))

    def read(self, text):
        neg = text.startswith("-")
        name, _, sw = text.lstrip("-").partition(".")
        sw = (sw or "xyzw")
        sw = (sw * 4)[:4] if len(sw) == 1 else sw
        vals = [self.regs[name]["xyzw".index(c)] for c in sw]
        return [-v for v in vals] if neg else vals

    def mul(self, a, b):
        if self.p.mul_zero == "legacy" and (a == 0 or b == 0):
            return 0.0
        return a * b if not (math.isinf(a) and b == 0 or math.isinf(b) and a == 0) else math.nan

    def special(self, op, x, y=None):
        p, big = self.p, self.maxf
        if op == "rcp":
            if x == 0:
                mag = math.inf if p.rcp_zero == "inf" else big
                return math.copysign(mag, x) if p.rcp_zero_signed else mag
            return 1 / x
        if op == "rsq":
            if x == 0:
                return math.inf if p.rsq_zero == "inf" else big
            return 1 / math.sqrt(abs(x))
        if op == "log":
            if x == 0:
                return -math.inf if p.log_zero == "inf" else -big
            return math.log2(abs(x)) if math.isfinite(x) else abs(x)
        if op == "pow":
            if p.pow_mode == "direct":
                return 1.0 if y == 0 else abs(x) ** y
            m = self.mul(y, self.rnd(self.special("log", x)))
            return math.nan if math.isnan(m) else 2.0 ** m
        raise AssertionError(op)

    def run(self, text):
        for line in text.splitlines()[1:]:
            op, _, rest = line.partition(" ")
            args = [a.strip() for a in rest.split(",")]
            if op == "def":
                self.regs[args[0]] = [float(a) for a in args[1:]]
                continue
            if op.startswith("dcl"):
                continue
            dst, _, mask = args[0].partition(".")
            s = [self.read(a) for a in args[1:]]
            per = {
                "mov": lambda a: a, "abs": abs,
                "add": lambda a, b: a + b, "mul": self.mul,
                "mad": lambda a, b, c: self.rnd(self.mul(a, b)) + c,
                "sge": lambda a, b: 1.0 if a >= b else 0.0,
                "slt": lambda a, b: 1.0 if a < b else 0.0,
                "max": lambda a, b: a if a >= b else b,
                "min": lambda a, b: a if a < b else b,
                "cmp": lambda a, b, c: b if a >= 0 else c,
            }
            if op in per:
                out = [per[op](*(src[i] for src in s)) for i in range(4)]
            elif op in ("rcp", "rsq", "log", "pow"):
                out = [self.special(op, *(src[0] for src in s))] * 4
            elif op == "nrm":
                v = s[0]
                f = sum(self.rnd(c * c) for c in v[:3])
                if f == 0:
                    rule = self.p.nrm_zero
                    k = {"nan": math.inf, "zero": 0.0, "flt_max": self.maxf}[rule]
                    out = [math.nan if rule == "nan" else c * k for c in v]
                else:
                    out = [c * self.rnd(1 / math.sqrt(f)) for c in v]
            elif op == "lit":
                out = [1.0, max(s[0][0], 0.0), 0.0, 1.0]
            else:
                raise AssertionError(f"model lacks {op}")
            reg = self.regs.setdefault(dst, [0.0, 0.0, 0.0, 1.0])
            for c in (mask or "xyzw"):
                reg["xyzw".index(c)] = self.rnd(out["xyzw".index(c)])
        return self.regs


def model_colour(case, profile):
    vs = Stage(profile, profile.vertex, {"v1": list(case["vs_inputs"]["v1"]["value"]),
                                         "v0": [0.0, 0.0, 0.5, 1.0]}).run(case["vs"])
    t0 = list(vs["oT0"])
    if profile.varying_inf_to_nan:
        t0 = [math.nan if math.isinf(v) else v for v in t0]
    ps = Stage(profile, profile.full, {"t0": t0}).run(case["ps"])
    chans = [0 if math.isnan(v) else round(min(max(v, 0.0), 1.0) * 255) for v in ps["oC0"]]
    return (chans[0] << 16) | (chans[1] << 8) | chans[2]


def close(a, b, tol):
    return all(abs(((a >> s) & 255) - ((b >> s) & 255)) <= tol for s in (16, 8, 0))


@pytest.mark.parametrize("vendor", VENDORS)
def test_vendor_profile_reproduces_its_column(conformance, vendor):
    cases = _cases(conformance)
    assert len(cases) == 11
    for variant, case in sorted(cases.items()):
        probe = case["probes"][0]
        want = int(next(a["color"] for a in probe["alternatives"] if a["label"] == vendor), 16)
        got = model_colour(case, PROFILES[vendor])
        if vendor == "nv40" and variant in NV40_NAN_GAP:
            assert close(got, 0x008000, 1) and not close(got, want, 1), variant
        else:
            assert close(got, want, probe["tolerance"]), (variant, hex(got), hex(want))


def test_ieee_profile_matches_the_recorded_fp32_reference(conformance):
    for variant, case in _cases(conformance).items():
        probe = case["probes"][0]
        got = model_colour(case, PROFILES["ieee"])
        assert close(got, int(probe["ieee_fp32"]["prediction"], 16), 1), variant
