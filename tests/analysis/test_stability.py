"""The stiff-case sweep against exact arithmetic: the grid, the exact frame, a planted bug,
the stable shader, and the trace naming an instruction."""
from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np

import ps2asm
from ps2asm.analysis.stability import (
    SweepConfig,
    boundaries,
    cases,
    classify,
    exact_frame,
    run_probe,
    sweep,
    sweep_values,
)

ROOT = Path(__file__).resolve().parents[2]
STABLE = ROOT / "shaders" / "hologram_stable.psh"
SEED = ROOT / "shaders" / "hologram.psh"


def test_sweep_grid_is_every_float32_around_every_boundary():
    n, h = 3, 5
    dp, which, offs = sweep_values(n, h)
    bounds = boundaries(n)
    assert bounds == sorted({Fraction(k, 9) for k in range(10)})  # row boundaries included
    for b, frac in enumerate(bounds):
        vals = dp[which == b]
        assert vals.size == 2 * h + 1
        # consecutive float32 values (nextafter), centred within one ULP of k/N^2
        assert all(np.nextafter(vals[i], np.float32(np.inf)) == vals[i + 1]
                   for i in range(vals.size - 1))
        centre = Fraction(float(vals[h]))
        gap = abs(Fraction(float(np.nextafter(vals[h], np.float32(np.inf)))) - centre)
        assert abs(centre - frac) <= gap


def test_exact_frame_matches_fractions():
    rng = np.random.default_rng(1)
    dp = np.concatenate([rng.random(2000, dtype=np.float32),
                         np.float32([0, -0.0, 1, 1.5, -2, 0.25])])
    for n in (3, 7, 16, 255):
        got = exact_frame(dp, n)
        for d, g in zip(dp, got):
            x = min(max(Fraction(float(d)), Fraction(0)), Fraction(1))
            assert g == min(math.floor(x * n * n), n * n - 1)


def planted_shader():
    """The stable shader with a deliberately low 1/N for the row (x 0.999) and no bias: for
    every frame k = jN the row comes out j-1, so frame jN reads frame jN-1."""
    text = STABLE.read_text()
    good = "add r8.xyz, r7, c2.y\nmul r8.xyz, r8, r3.x\n"
    assert good in text
    text = text.replace(good, "mul r8.xyz, r7, r3.x\nmul r8.xyz, r8, c4.x\n")
    text = text.replace("def c3,", "def c4, 0.999, 0, 0, 0\ndef c3,")
    return ps2asm.parse(text, "planted.psh")


def test_sweep_finds_the_planted_wrong_frames_exactly():
    shader = planted_shader()
    n, h = 3, 6
    dp, which, offs = sweep_values(n, h)
    by_label = {c.label: c for c in cases()}
    for label in ("ref", "fp32"):
        case = by_label[label]
        res = classify(run_probe(shader, dp, (0.5, 0.5), n, 0.0, case), dp, which, offs,
                       (0.5, 0.5), n, 0.0, case, h)
        # independent expectation: lanes whose exact k (Fractions) is a multiple of N, k > 0,
        # and (for fp32) at least 2 fp32 ULPs above the boundary, so no nearby DP reads jN-1
        expected = 0
        for d in dp:
            x = min(max(Fraction(float(d)), Fraction(0)), Fraction(1))
            k = min(math.floor(x * 9), 8)
            if k % n == 0 and k > 0:
                ulp = Fraction(2) ** (math.frexp(float(d))[1] - 24)
                low = x - (0 if label == "ref" else 2 * ulp)
                if math.floor(low * 9) == k:
                    expected += 1
        assert expected > 0
        assert res.stray == expected
        assert res.wrong_row >= expected and res.seam_ulps == h + 1  # the upper half window


def test_stable_shader_selects_no_stray_frame_on_a_reduced_sweep():
    shader = ps2asm.load(STABLE)
    result = sweep(shader, SweepConfig(ns=(2, 3, 5, 6, 7, 11, 13, 16), half_width=6,
                                       traces_per_case=0))
    assert {r["case"] for r in result["results"]} == {c.label for c in cases()}
    assert all(r["stray"] == 0 for r in result["results"]), \
        [r for r in result["results"] if r["stray"]]
    for r in result["results"]:
        if r["case"] == "ref" or (r["case"] == "fp32" and r["n"] in (2, 16)):
            # float64 products of a float32 DP, and fp32 with N a power of two, are exact
            assert r["wrong"] == 0, r


def test_seed_shader_strays_and_the_trace_names_rcp():
    shader = ps2asm.load(SEED)
    result = sweep(shader, SweepConfig(ns=(11,), half_width=64, case_labels=("fp16",),
                                       blends=(0.0,), traces_per_case=2))
    assert sum(r["stray"] for r in result["results"]) > 0
    # fp16's 1/11 is below the exact value (independent check with Fractions) ...
    r11 = Fraction(float(np.float16(1 / 11)))
    assert r11 < Fraction(1, 11)
    # ... and the replay names that rcp as the origin of the column's jump
    sigs = [k["signature"] for k in result["kinds"] if k["category"] == "stray"]
    assert any("frc r9.xyz, r8" in s and "rcp r3.x, c0.x" in s and "below exact" in s
               for s in sigs), sigs
