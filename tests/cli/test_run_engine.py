"""The engine choice on the command line: ``ps2asm run --engine``, and ``render`` and
``report accuracy`` naming the engine that ran.

Expected colours come from float64 formulas over the documented default grid (pixel centres
u = (x + 0.5) / 256, v = (y + 0.5) / 256), rounded once to float32: every step below is exact
in float64, so the float32 result of an IEEE run is that one rounding.  Two tests compile a
kernel (``--engine jit`` on a small program, a render with ``engine="jit"``); everything
else runs under ``auto``'s threshold and compiles nothing.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from ps2asm.cli import main
from ps2asm.diagnostics import UsageError
from ps2asm.interp.jit import AUTO_LANES
from ps2asm.scene.config import load_scene
from ps2asm.scene.render import pixel_engine, render_scene

ROOT = Path(__file__).resolve().parents[2]
N = 256

# a lookup (left to numpy) between compiled arithmetic
LOOKUP = ("ps_2_0\ndcl t0\ndcl_2d s0\ndef c0, 0.5, 0.25, 2, 1\ntexld r1, t0, s0\n"
          "mad r0, t0, c0.x, c0.y\nmul r0, r0, r0\nadd r0, r0, r1\nmov oC0, r0\n")
# arithmetic only, a program no other test here compiles (auto stays on numpy for it)
PLAIN = "ps_2_0\ndcl t0\nadd r0, t0, t0\nmov oC0, r0\n"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path / "jit-cache"))


def grid() -> tuple[np.ndarray, np.ndarray]:
    y, x = np.mgrid[0:N, 0:N].astype(np.float64)
    return (x + 0.5) / N, (y + 0.5) / N


def lookup_expected() -> np.ndarray:
    """LOOKUP's oC0 with a texture of 0.25 everywhere: (t*0.5 + 0.25)^2 + 0.25, t the
    texture coordinate (u, v, 0, 1); the square rounds to float32, then the add does."""
    u, v = grid()
    t = np.stack([u, v, np.zeros_like(u), np.ones_like(u)], -1)
    square = np.float32((t * 0.5 + 0.25) ** 2)   # exact in float64, one rounding
    return square + np.float32(0.25)


def write(tmp_path, text, name="s.psh") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def quarter_texture(tmp_path) -> str:
    path = tmp_path / "quarter.npy"
    np.save(path, np.full((4, 4, 4), 0.25, np.float32))
    return f"s0={path}"


def test_auto_is_the_default_and_says_it_stayed_on_numpy(tmp_path, capsys):
    out = tmp_path / "o.npz"
    assert main(["run", write(tmp_path, PLAIN), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"engine: interp (numpy; auto: {N * N} lanes, under {AUTO_LANES}" in text
    u, v = grid()
    oc0 = np.load(out)["oC0"]
    np.testing.assert_array_equal(oc0[..., 0], np.float32(2 * u))
    np.testing.assert_array_equal(oc0[..., 1], np.float32(2 * v))


def test_engine_numpy_names_numpy_and_nothing_else(tmp_path, capsys):
    assert main(["run", write(tmp_path, PLAIN), "--engine", "numpy"]) == 0
    text = capsys.readouterr().out
    assert re.search(r"(?m)^engine: interp \(numpy\)$", text)
    assert "killed lanes: 0 of 65536" in text   # the usual summary follows


@pytest.mark.parametrize("value", ["fast", "JIT", ""])
def test_a_bad_engine_exits_1_naming_the_choices(tmp_path, capsys, value):
    out = tmp_path / "o.npz"
    assert main(["run", write(tmp_path, PLAIN), "--engine", value, "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "--engine" in err and "numpy, jit, auto" in err and repr(value) in err
    assert "Traceback" not in err
    assert not out.exists()   # checked before anything runs or is written


def test_engine_jit_compiles_the_whole_program_lookup_included(tmp_path, capsys, cache):
    pytest.importorskip("numba")
    out = tmp_path / "o.npz"
    assert main(["run", write(tmp_path, LOOKUP), "-t", quarter_texture(tmp_path),
                 "--engine", "jit", "--compare", "ref", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "compare: interp-jit fp32 against interp ref (65536 lanes)" in text
    assert "engine: interp-jit (jit requested; 5 steps compiled, 0 on numpy)" in text
    np.testing.assert_array_equal(np.load(out)["oC0"], lookup_expected())


def test_engine_jit_at_fp24_runs_compiled_and_matches_the_numpy_engine(tmp_path, capsys,
                                                                       cache):
    pytest.importorskip("numba")
    outs = {}
    for engine in ("jit", "numpy"):
        outs[engine] = tmp_path / f"{engine}.npz"
        assert main(["run", write(tmp_path, LOOKUP), "-t", quarter_texture(tmp_path),
                     "--engine", engine, "--precision", "fp24", "-o", str(outs[engine])]) == 0
    text = capsys.readouterr().out
    assert "engine: interp-jit (jit requested; " in text   # fp24 arithmetic is compiled
    assert re.search(r"(?m)^engine: interp \(numpy\)$", text)
    jit, ref = (np.load(outs[e])["oC0"] for e in ("jit", "numpy"))
    np.testing.assert_array_equal(jit.view(np.uint32), ref.view(np.uint32))


def small_scene(tmp_path, size=32, steps=3) -> Path:
    text = (ROOT / "shaders" / "hologram.scene.toml").read_text()
    text = re.sub(r"(?m)^width = \d+", f"width = {size}", text)
    text = re.sub(r"(?m)^height = \d+", f"height = {size}", text)
    text = re.sub(r"(?m)^steps = \d+", f"steps = {steps}", text)
    for name in ("hologram.vsh", "hologram.psh"):
        text = text.replace(f'"{name}"', json.dumps(str(ROOT / "shaders" / name)))
    path = tmp_path / "small.scene.toml"
    path.write_text(text)
    return path


def test_render_summary_names_the_engine_per_view(tmp_path):
    out = tmp_path / "out"
    assert main(["render", str(small_scene(tmp_path)), "-o", str(out), "--quiet",
                 "--no-gl"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interp_engine_requested"] == "auto"
    per_view = summary["interp_engine_per_view"]
    assert list(per_view) == summary["views"] and len(per_view) == 3
    for view in per_view.values():
        assert view["engine"] == "interp" and view["jit_declined"].startswith("auto: ")
    text = (out / "summary.txt").read_text()
    assert "interpreter engine (auto): interp on all views (jit declined: auto: " in text


def test_a_render_is_one_run_for_auto():
    # its bands each stay under AUTO_LANES: the pixels of all views decide, at the threshold
    assert pixel_engine("auto", AUTO_LANES) == "jit"
    assert pixel_engine("auto", AUTO_LANES - 1) == "auto"
    assert pixel_engine("numpy", 10 * AUTO_LANES) == "numpy"
    assert pixel_engine("jit", 1) == "jit"


def test_render_scene_refuses_an_unknown_engine_before_writing(tmp_path):
    scene = load_scene(small_scene(tmp_path))
    with pytest.raises(UsageError, match="numpy, jit, auto"):
        render_scene(scene, tmp_path / "out", use_gl=False, progress=False, engine="gpu")
    assert not (tmp_path / "out").exists()


def test_render_on_the_jit_names_it_and_draws_the_same_pixels(tmp_path, cache):
    pytest.importorskip("numba")
    scene = load_scene(small_scene(tmp_path, steps=2))
    jit = render_scene(scene, tmp_path / "jit", use_gl=False, progress=False, engine="jit")
    numpy = render_scene(scene, tmp_path / "numpy", use_gl=False, progress=False,
                         engine="numpy")
    assert {v["engine"] for v in jit["interp_engine_per_view"].values()} == {"interp-jit"}
    assert {v["engine"] for v in numpy["interp_engine_per_view"].values()} == {"interp"}
    assert "interp-jit on all views" in (tmp_path / "jit" / "summary.txt").read_text()
    # the sheets are the RGB8 images of every view: the same bytes from both engines
    assert (tmp_path / "jit" / "interp_sheet.png").read_bytes() == \
        (tmp_path / "numpy" / "interp_sheet.png").read_bytes()


def test_accuracy_rows_name_the_engine_that_ran(tmp_path, capsys):
    rng = np.random.default_rng(0)
    inputs = tmp_path / "in.npz"
    np.savez(inputs, t0=rng.random((8, 8, 2), dtype=np.float32))
    js = tmp_path / "acc.json"
    assert main(["report", "accuracy", write(tmp_path, PLAIN), "-i", str(inputs), "--no-gl",
                 "--repeat", "1", "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "ran on" in out
    rows = json.loads(js.read_text())["engines"]
    ran = [r for r in rows if "skipped" not in r]
    assert ran and all(r["ran_on"] == "interp" for r in ran)   # 64 lanes: auto picks numpy
    assert all("ran_on" not in r for r in rows if "skipped" in r)


def test_compare_names_this_runs_engine(tmp_path, capsys):
    assert main(["run", write(tmp_path, PLAIN), "--engine", "numpy", "--compare", "ref"]) == 0
    assert "compare: interp fp32 against interp ref (65536 lanes)" in capsys.readouterr().out
