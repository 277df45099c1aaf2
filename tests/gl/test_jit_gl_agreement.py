"""The compiled engine (engine="jit") against llvmpipe, at fp32, within the bounds the
interpreter-vs-GL tests state.

* The hologram's four rows (blend 0/1 x point/bilinear) with an RGBA8 atlas, and point
  sampling of an RGBA32F copy: the lanes, atlases and bounds of
  tests/properties/test_hologram_gl.py on glsl330 (an exact-arithmetic target): point
  RGBA32F bit for bit, the others within its ``BOUNDS``.
* Every Wine SM2 visual case (tests/conformance/wine_visual/cases.json, as
  tests/interp/test_wine_visual.py runs them) with every ``Shader.run`` on the JIT, and the
  same case with every stage on GL (glsl330): the two A8R8G8B8 words within the probe's own
  tolerance per channel, the kill flags equal.

Each JIT run must say it ran compiled (``RunResult.engine``): a run the JIT declined would
compare the numpy engine, which the interpreter-vs-GL tests already do.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS / "properties"))
sys.path.insert(0, str(TESTS / "interp"))
import test_hologram_gl as holo  # noqa: E402
import test_wine_visual as wine  # noqa: E402
from gl_engines import bits, first_differences  # noqa: E402

import ps2asm  # noqa: E402
from ps2asm.gl import run_glsl  # noqa: E402
from ps2asm.glsl import emit  # noqa: E402
from ps2asm.interp.pipeline import a8r8g8b8, fixed_function_color, varyings  # noqa: E402

pytest.importorskip("numba")
pytestmark = pytest.mark.gl

TARGET = "glsl330"
JIT = "interp-jit"  # ps2asm.interp.jit.JIT_ENGINE, named here so the import stays lazy
ROWS = [(blend, filt) for filt in ("point", "linear") for blend in (0.0, 1.0)]


def _jit(shader: ps2asm.Shader, *args: Any, **kw: Any) -> ps2asm.RunResult:
    res = shader.run(*args, engine="jit", **kw)
    assert res.engine == JIT, f"the JIT declined: {res.extra.get('jit_declined')}"
    return res


@pytest.mark.parametrize("fmt", ["rgba8", "rgba32f"])
@pytest.mark.parametrize("blend, filt", ROWS, ids=[f"blend{b:g}-{f}" for b, f in ROWS])
@pytest.mark.parametrize("n", [3, 16])
def test_hologram_rows_on_the_jit_agree_with_llvmpipe(gl_renderer, n, blend, filt, fmt):
    # point RGBA32F: bit for bit, as test_hologram_bit_identical_with_point_sampling
    bound = holo.BOUNDS.get((fmt, filt), 0.0)
    inputs, constants, textures = holo.hologram_case(n, blend, 17 + n, [], fmt, filt)
    shader = holo.hologram()
    jit = _jit(shader, inputs, constants, textures)
    gl = run_glsl(emit(shader, TARGET), inputs, constants, textures, target=TARGET)
    assert not jit.killed.any() and not gl.killed.any()
    if bound == 0.0:
        same = bits(jit["oC0"]) == bits(gl["oC0"])
        assert same.all(), first_differences(jit["oC0"], gl["oC0"])
    err = np.abs(jit["oC0"].astype(np.float64) - gl["oC0"].astype(np.float64))
    assert err.max() <= bound, f"max error {err.max():.3g} > {bound:.3g}: " + \
        first_differences(jit["oC0"], gl["oC0"])


def _gl_colour(case: dict[str, Any], ps_inputs: dict[str, np.ndarray] | None):
    """test_wine_visual._colour with both stages on GL: the vertex shader by transform
    feedback, its outputs turned into the pixel shader's inputs as there (``varyings``)."""
    vs = vs_res = None
    if case["vs"]:
        vs = ps2asm.parse(case["vs"])
        consts = dict(case.get("vs_constants") or {})
        consts.update(case.get("vs_int_constants") or {})
        vs_in = {k: np.asarray(v, np.float32) for k, v in wine._vs_inputs(case).items()}
        vs_res = run_glsl(emit(vs, TARGET), vs_in, consts, target=TARGET)
    ps_text = case.get("ps_sm2_form") or case["ps"]
    if ps_text is None:
        return fixed_function_color(vs_res, vs), np.zeros((), bool)
    ps = ps2asm.parse(ps_text)
    inputs: dict[str, Any] = {str(r): None for r in ps.info.inputs}
    if vs_res is not None:
        inputs.update({k: v for k, v in varyings(vs_res, vs, "ieee").items() if k in inputs})
    if ps_inputs is not None:
        inputs = ps_inputs
    textures = {f"s{i}": None for i in ps.info.samplers}
    res = run_glsl(emit(ps, TARGET), inputs, case.get("ps_constants") or {}, textures,
                   target=TARGET)
    return res["oC0"], res.killed


WINE = [(case, i) for case in wine.CASES if case["id"] not in wine.SKIPPED
        for i in range(len(case["probes"]))]


@pytest.mark.parametrize("case, probe_index", WINE,
                         ids=[f"{c['id']}#{i}" for c, i in WINE])
def test_wine_sm2_cases_on_the_jit_agree_with_llvmpipe(gl_renderer, monkeypatch, case,
                                                      probe_index):
    probe = case["probes"][probe_index]
    ps_inputs = None
    if "ps_inputs" in probe:
        ps_inputs = {k: np.array(v) for k, v in probe["ps_inputs"].items()}
    run = ps2asm.Shader.run
    engines: list[str] = []

    def jit_run(self: ps2asm.Shader, *args: Any, **kw: Any) -> ps2asm.RunResult:
        res = run(self, *args, engine="jit", **kw)
        # for these fp32 SM2 cases the JIT may decline only a program with no compiled
        # instruction at all (as test_jit_wine.py)
        assert res.engine == JIT or res.extra["jit_declined"].startswith(
            "no instruction"), res.extra
        engines.append(res.engine)
        return res

    monkeypatch.setattr(ps2asm.Shader, "run", jit_run)
    colour, killed = wine._colour(case, "ieee", ps_inputs)
    monkeypatch.setattr(ps2asm.Shader, "run", run)
    gl_colour, gl_killed = _gl_colour(case, ps_inputs)
    assert bool(killed) == bool(gl_killed)
    if bool(killed):
        return
    word, gl_word = int(a8r8g8b8(colour)), int(a8r8g8b8(gl_colour))
    mask = 0xFFFFFFFF if probe["compare_alpha"] else 0x00FFFFFF
    apart = max(abs((word >> s & 0xFF) - (gl_word >> s & 0xFF))
                for s in (0, 8, 16, 24) if mask >> s & 0xFF)
    assert apart <= probe["tolerance"], \
        f"jit 0x{word:08x} (engines {engines}) vs gl 0x{gl_word:08x}"
