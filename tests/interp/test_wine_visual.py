"""Wine's d3d9 visual tests (tests/conformance/wine_visual/cases.json) on the interpreter.

Each case runs its vertex and/or pixel shader with the case's constants and inputs; the
fixed-function stages are emulated as the data's README says (ps2asm.interp.pipeline); the
A8R8G8B8 colour must match within the probe's tolerance.  Profiles: fp_special_test probes
are checked for EVERY non-broken vendor column, each in the vendor profile of that name;
every other case in both 'ieee' and 'd3d9'.

Exceptions (listed, with reasons):
* nv40 on fp_special_test def1 / pow / nrm: nv40 shows NaN as green 1.0, which no
  comparison rule reproduces (see ps2asm/numerics/profiles.py); our nv40 gives the IEEE NaN
  colour instead, so those three nv40 columns are not checked.
* test_nrm_instruction/nrm_c0_swizzle: its ps_2_0 form uses the .yzwx swizzle, which ps_2_0
  does not have (the validator rejects it), so it cannot run as ps_2_0.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

import ps2asm
from ps2asm.interp.pipeline import a8r8g8b8, fixed_function_color, varyings

NV40_NAN = {"fp_special_test/def1", "fp_special_test/pow", "fp_special_test/nrm"}
SKIPPED = {"test_nrm_instruction/nrm_c0_swizzle": "ps_2_0 has no .yzwx swizzle"}
VENDORS = {"r500", "r600", "nv40", "nv50", "warp"}


def _cases(conformance_dir):
    return json.loads((conformance_dir / "wine_visual/cases.json").read_text())["cases"]


from pathlib import Path  # noqa: E402

CONFORMANCE = Path(__file__).resolve().parents[1] / "conformance"
CASES = _cases(CONFORMANCE)


def _vs_inputs(case):
    out = {}
    for name, spec in (case.get("vs_inputs") or {}).items():
        value = spec.get("value") if isinstance(spec, dict) else spec
        out[name] = np.array(value if isinstance(value, list) else (0.0, 0.0, 0.5, 1.0))
    return out


def _colour(case, profile, ps_inputs=None):
    """The final pixel colour(s) (..., 4) and the killed mask of one case."""
    vs = ps = vs_res = None
    if case["vs"]:
        vs = ps2asm.parse(case["vs"])
        consts = dict(case.get("vs_constants") or {})
        consts.update(case.get("vs_int_constants") or {})
        vs_res = vs.run(inputs=_vs_inputs(case), constants=consts, profile=profile)
    ps_text = case.get("ps_sm2_form") or case["ps"]
    if ps_text is None:
        return fixed_function_color(vs_res, vs), np.zeros((), bool)
    ps = ps2asm.parse(ps_text)
    # a varying no vertex shader writes is uninitialised: None reads (0, 0, 0, 1)
    inputs = {str(r): None for r in ps.info.inputs}
    if vs_res is not None:
        inputs.update({k: v for k, v in varyings(vs_res, vs, profile).items() if k in inputs})
    if ps_inputs is not None:
        inputs = ps_inputs
    textures = {f"s{i}": None for i in ps.info.samplers}  # the unbound-sampler cases
    res = ps.run(inputs=inputs, constants=case.get("ps_constants") or {}, textures=textures,
                 profile=profile)
    return res["oC0"], res.killed


def _clear(case) -> int:
    return int(case["render_target"]["clear"].split()[0], 16)


def _matches(word, want, probe, channel_mask=None) -> bool:
    mask = int(channel_mask, 16) if channel_mask else (
        0xFFFFFFFF if probe["compare_alpha"] else 0x00FFFFFF)
    tol = probe["tolerance"]
    for shift in (0, 8, 16, 24):
        if not mask >> shift & 0xFF:
            continue
        if abs((word >> shift & 0xFF) - (want >> shift & 0xFF)) > tol:
            return False
    return True


def _word(colour, killed, case, probe):
    if bool(killed):
        return _clear(case)
    return int(a8r8g8b8(colour))


def _checks():
    """(case, probe index, profile, wanted colour word, label) for every check."""
    out = []
    for case in CASES:
        if case["id"] in SKIPPED:
            continue
        for i, probe in enumerate(case["probes"]):
            if case["test_function"] == "fp_special_test":
                for alt in probe["alternatives"]:
                    if alt["broken"] or alt["label"] not in VENDORS:
                        continue
                    if alt["label"] == "nv40" and case["id"] in NV40_NAN:
                        continue
                    out.append((case, i, alt["label"], int(alt["color"], 16), alt["label"]))
            else:
                for profile in ("ieee", "d3d9"):
                    out.append((case, i, profile, int(probe["expected"], 16), "expected"))
    return out


CHECKS = _checks()


def test_case_counts():
    assert len(CASES) == 39
    ran = {c["id"] for c, *_ in CHECKS}
    assert len(ran) == 38 and set(c["id"] for c in CASES) - ran == set(SKIPPED)
    assert len(CHECKS) >= 38


@pytest.mark.parametrize("case,probe_index,profile,want,label", CHECKS,
                         ids=[f"{c['id']}#{i}@{p}" for c, i, p, _, _ in CHECKS])
def test_wine_visual_probe(case, probe_index, profile, want, label):
    probe = case["probes"][probe_index]
    ps_inputs = None
    if "ps_inputs" in probe:
        ps_inputs = {k: np.array(v) for k, v in probe["ps_inputs"].items()}
    colour, killed = _colour(case, profile, ps_inputs)
    if "discarded" in probe:
        assert bool(killed) == probe["discarded"]
    word = _word(colour, killed, case, probe)
    ok = _matches(word, want, probe)
    if not ok and label == "expected":
        # any non-broken alternative is also what a real GPU produced
        ok = any(_matches(word, int(a["color"], 16), probe, a.get("channel_mask"))
                 for a in probe["alternatives"] if not a["broken"] and a["color"])
    assert ok, f"{case['id']} in {profile}: got 0x{word:08x}, want 0x{want:08x} ({label})"


def test_fp_special_expected_column_is_reproduced():
    """The colour labelled ``expected`` of every fp_special_test probe comes out of one of
    the profiles its label names."""
    for case in CASES:
        if case["test_function"] != "fp_special_test":
            continue
        probe = case["probes"][0]
        labels = [s.strip() for s in probe["expected_label"].split(",")]
        usable = [lb for lb in labels if not (lb == "nv40" and case["id"] in NV40_NAN)]
        colour, killed = _colour(case, usable[0])
        word = _word(colour, killed, case, probe)
        assert _matches(word, int(probe["expected"], 16), probe), (case["id"], hex(word))
