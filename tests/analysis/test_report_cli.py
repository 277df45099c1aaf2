"""``ps2asm report`` end to end: files written, help, and bad arguments (exit 1, no traceback)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ps2asm.cli import main

ROOT = Path(__file__).resolve().parents[2]
SEED = str(ROOT / "shaders" / "hologram.psh")
SCENE = str(ROOT / "shaders" / "hologram.scene.toml")
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def small_inputs(tmp_path):
    rng = np.random.default_rng(0)
    path = tmp_path / "in.npz"
    np.savez(path, t0=rng.random((8, 8, 2), dtype=np.float32),
             t1=rng.random((8, 8, 1), dtype=np.float32))
    return str(path)


def test_accuracy_on_a_shader_writes_json_and_plot(tmp_path, small_inputs, capsys):
    js, png = tmp_path / "acc.json", tmp_path / "acc.png"
    rc = main(["report", "accuracy", SEED, "-i", small_inputs, "-c", "c0=3", "-c", "c1=1",
               "-t", "s0=builtin:atlas3x3:linear:clamp", "--repeat", "1",
               "--json", str(js), "--plot", str(png)])
    assert rc == 0
    report = json.loads(js.read_text())
    names = [r["engine"] for r in report["engines"]]
    assert names[0] == "interp ref" and "interp fp16" in names and "gl llvmpipe" in names
    assert any(n.startswith("interp profile ") for n in names)
    ref = report["engines"][0]
    assert ref["worst"]["ulp_fp32"]["max"] == 0 and report["lanes"] == 64
    for r in report["engines"]:
        assert "skipped" in r or r["seconds_per_mpx"] > 0
    assert png.read_bytes()[:8] == PNG
    assert "error against interp ref" in capsys.readouterr().out


def test_accuracy_on_the_scene_one_view(tmp_path):
    js = tmp_path / "scene.json"
    assert main(["report", "accuracy", SCENE, "--view", "0", "--no-gl", "--repeat", "1",
                 "--json", str(js)]) == 0
    report = json.loads(js.read_text())
    assert report["lanes"] > 1000
    fp16 = next(r for r in report["engines"] if r["engine"] == "interp fp16")
    fp32 = next(r for r in report["engines"] if r["engine"] == "interp fp32")
    assert fp16["worst"]["abs"]["max"] >= fp32["worst"]["abs"]["max"]
    assert all(r.get("skipped") for r in report["engines"] if r["family"] == "gl")


def test_stability_quick_writes_json_and_heatmap(tmp_path, capsys):
    js, png = tmp_path / "st.json", tmp_path / "st.png"
    assert main(["report", "stability", "--quick", "--n", "2,3", "--half-width", "2",
                 "--json", str(js), "--heatmap", str(png)]) == 0
    data = json.loads(js.read_text())
    assert data["stability"]["config"]["ns"] == [2, 3]
    assert data["extremes"]["crashes"] == []
    assert png.read_bytes()[:8] == PNG
    assert "stiff cases" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["report", "accuracy", "no/such/shader.psh"],
    ["report", "accuracy", SEED, "--plot", "out.jpg"],
    ["report", "accuracy", SEED, "--repeat", "0"],
    ["report", "accuracy", SCENE, "--view", "nope"],
    ["report", "accuracy", SCENE, "-c", "c0=3"],
    ["report", "stability", "--n", "1"],
    ["report", "stability", "--n", "two"],
    ["report", "stability", "--heatmap", "map.gif"],
    ["report", "stability", "--shader", "no/such.psh"],
])
def test_bad_arguments_exit_1_without_traceback(argv, capsys):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [["report", "--help"], ["report", "accuracy", "--help"],
                                  ["report", "stability", "--help"]])
def test_help(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    assert "usage" in capsys.readouterr().out


def test_run_compare_ref(tmp_path, small_inputs, capsys):
    rc = main(["run", SEED, "-i", small_inputs, "-c", "c0=3", "-t", "s0=builtin:atlas3x3",
               "--precision", "fp16", "-o", str(tmp_path / "o.npz"), "--compare", "ref"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "compare: interp fp16 against interp ref (64 lanes)" in out and "s/Mpx" in out
