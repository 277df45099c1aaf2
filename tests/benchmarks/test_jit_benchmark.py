"""benchmarks/jit.py --quick: the script runs end to end and prints its tables whole.

Timings are not checked (tests never time: the benchmark is where speed is measured); what
is checked is that every blend x filter row comes out for every format, that the JIT's fp32
rows ran on the JIT and were bit-identical to numpy (the script refuses to time otherwise),
that a format the JIT declines says why, and that the compile and memory tables have their
rows.
"""
from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("benchmark_jit", ROOT / "benchmarks" / "jit.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _table(text: str, header_start: str) -> list[list[str]]:
    """The body rows (cells) of the markdown table whose header begins ``header_start``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    width = lines[start].count("|")
    assert re.fullmatch(r"\|(-+:?\|)+", lines[start + 1]) and lines[start + 1].count("|") \
        == width
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        assert line.count("|") == width, line
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_quick_run_prints_every_row_format_and_measurement(
        jit_cache: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(jit_cache))
    bench = _script()
    report = bench.main(["--quick"])
    out = capsys.readouterr().out
    rows = _table(out, "| blend | filter | format |")
    formats = list(bench.FORMATS)
    assert [(r[0], r[1], r[2]) for r in rows] == [
        (f"{b:g}", f, fmt) for b, f in bench.ROWS for fmt in formats]
    assert len(report["rows"]) == len(rows)
    for cells, row in zip(rows, report["rows"]):
        numpy_cpu, numpy_wall = (float(v) for v in cells[3].split(" / "))
        assert numpy_cpu >= 0 and numpy_wall > 0
        assert cells[5] == row["jit_ran"] in ("jit", "numpy*")
        if row["jit_ran"] == "numpy*":   # declined: the reason is printed below the table
            assert row["format"] in report["declined"]
            assert f"* {row['format']}: the JIT declined (" in out
        if row["format"] == "fp32":
            assert row["jit_ran"] == "jit"   # the hologram's fp32 arithmetic is compiled
            gl = report["renderer"] is not None
            assert (cells[6] != "—") == gl and (cells[7] != "—") == gl
        else:
            assert cells[6] == cells[7] == "—"   # llvmpipe computes fp32 only
            assert cells[9] != "—" and cells[10] != "—"
    ran = {r["format"] for r in report["rows"] if r["jit_ran"] == "jit"}
    lanes = 64 * 64 * len(bench.ROWS)
    assert report["identical_lanes"] == {f: lanes if f in ran else 0 for f in formats}
    build = _table(out, "| format | cold s |")
    assert [r[0] for r in build] == ["fp32"]
    assert len(build[0]) == 6 and all(float(v) > 0 for v in build[0][1:])
    assert report["build"]["fp32"]["runs"] == 1
    memory = _table(out, "| format | engine | size |")
    assert [(r[0], r[1], r[2]) for r in memory] == [
        ("fp32", e, s) for e in ("numpy", "jit") for s in ("32x32", "64x64")]
    for m in report["memory"]:
        assert m["engine"] == ("interp-jit" if m["requested"] == "jit" else "interp")
        # the result alone is 16 bytes a lane: the run's own memory is measured beside it
        assert m["result_bytes"] >= 16 * int(m["size"].split("x")[0]) ** 2
        assert m["traced_extra"] > 0


@pytest.mark.parametrize("text,size", [("64", (64, 64)), ("1920x1080", (1920, 1080)),
                                       ("8X6", (8, 6))])
def test_size_argument(text: str, size: tuple[int, int]) -> None:
    assert _script().parse_size(text) == size


@pytest.mark.parametrize("text", ["", "x", "64x", "7", "1920x1080x3", "0"])
def test_a_bad_size_is_a_usage_error(text: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _script().main(["--size", text, "--no-gl", "--no-build", "--no-memory"])
    assert exc.value.code == 2 and "--size" in capsys.readouterr().err
