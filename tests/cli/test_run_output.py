"""Without ``-o``, ``ps2asm run`` writes nothing and prints what each output holds."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from ps2asm.cli import main
from ps2asm.cli.run_summary import channel_stats


def files_under(path):
    return sorted(p.relative_to(path) for p in path.rglob("*"))


def summary_rows(text: str, register: str) -> dict:
    """channel letter -> (min, max, mean, nan, inf) of one register's block."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{register}  shape"))
    rows = {}
    for line in lines[start + 2:]:
        parts = line.split()
        if len(parts) != 6 or not line.startswith("  "):
            break
        rows[parts[0]] = tuple(parts[1:])
    return rows


def test_no_output_flag_writes_nothing_anywhere(root, tmp_path):
    work = tmp_path / "cwd"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(root))
    for shader in ("hologram.psh", "hologram.vsh"):
        res = subprocess.run([sys.executable, "-m", "ps2asm", "run",
                              str(root / "shaders" / shader)],
                             cwd=work, env=env, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        assert "nothing written" in res.stdout and "wrote" not in res.stdout
    assert files_under(work) == []


def test_summary_of_the_default_uv_grid(tmp_path, capsys):
    src = tmp_path / "uv.psh"
    src.write_text("ps_2_0\ndcl t0\nmov oC0, t0\n")
    assert main(["run", str(src)]) == 0
    out = capsys.readouterr().out
    assert "oC0  shape (256, 256, 4)" in out and "killed lanes: 0 of 65536" in out
    rows = summary_rows(out, "oC0")
    # u = (x + 0.5) / 256: min 0.5/256, max 255.5/256, mean 0.5
    assert rows["r"] == (f"{0.5 / 256:.7g}", f"{255.5 / 256:.7g}", "0.5", "0", "0")
    assert rows["g"] == rows["r"]
    assert rows["b"] == ("0", "0", "0", "0", "0") and rows["a"] == ("1", "1", "1", "0", "0")


def test_summary_counts_nan_inf_and_killed_lanes(tmp_path, capsys):
    t0 = np.array([[np.nan, 1.0, 0.5, 1], [np.inf, 2.0, 0.5, 1], [-np.inf, 3.0, 0.5, 1],
                   [4.0, -1.0, 0.5, 1], [np.nan, 5.0, 0.5, 1]], np.float32)
    np.save(tmp_path / "t0.npy", t0)
    src = tmp_path / "k.psh"
    src.write_text("ps_2_0\ndcl t0\ntexkill t0\nmov oC0, t0\n")
    assert main(["run", str(src), "-i", f"t0={tmp_path / 't0.npy'}"]) == 0
    out = capsys.readouterr().out
    # lane 3 has y = -1 and lane 2 x = -inf: texkill drops both; the rest are live
    assert "killed lanes: 2 of 5" in out
    rows = summary_rows(out, "oC0")
    assert rows["r"] == ("-", "-", "-", "2", "1")          # NaN, inf, NaN: no finite value
    assert rows["g"] == ("1", "5", f"{8 / 3:.7g}", "0", "0")


def test_channel_stats_against_numpy():
    vals = np.array([1.0, np.nan, -2.0, np.inf, 7.0, -np.inf])
    assert channel_stats(vals) == {"min": -2.0, "max": 7.0, "mean": 2.0, "nan": 1, "inf": 2}


def test_scalar_outputs_show_one_channel(tmp_path, capsys):
    src = tmp_path / "d.psh"
    src.write_text("ps_2_0\ndef c0, 0.25, 0, 0, 1\nmov r0, c0\nmov oDepth, r0.x\nmov oC0, c0\n")
    assert main(["run", str(src)]) == 0
    rows = summary_rows(capsys.readouterr().out, "oDepth")
    assert list(rows) == ["x"] and rows["x"][:3] == ("0.25", "0.25", "0.25")


def test_with_output_flag_the_file_is_written(tmp_path, capsys):
    src = tmp_path / "uv.psh"
    src.write_text("ps_2_0\ndcl t0\nmov oC0, t0\n")
    out = tmp_path / "o.npy"
    assert main(["run", str(src), "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out and np.load(out).shape == (256, 256, 4)
