"""``ps2asm glsl``: GLSL or interface JSON out, diagnostics and exit 1 on failure, and no
half-written -o file."""
from __future__ import annotations

import json

from ps2asm.cli import main


def run(argv):
    return main(["glsl"] + argv)  # the real command line: main prints errors and exits 1


def test_prints_glsl_and_interface(root, capsys):
    assert run([str(root / "shaders" / "hologram.psh"), "--target", "es300"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("#version 300 es\n") and "ps_oC0" in out
    assert run([str(root / "shaders" / "hologram.vsh"), "--interface"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stage"] == "vertex" and data["target"] == "glsl330"


def test_validate_and_write_atomically(root, tmp_path, capsys):
    out = tmp_path / "h.frag"
    assert run([str(root / "shaders" / "hologram.psh"), "-t", "glsl450", "--validate",
                "-o", str(out)]) == 0
    assert out.read_text().startswith("#version 450")
    assert capsys.readouterr().out == ""


def test_failures_are_diagnostics_and_write_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.psh"
    bad.write_text("ps_2_0\ndcl t0\ndcl_volume s0\ntexld r0, t0, s0\nmov oC0, r0\n")
    out = tmp_path / "x.frag"
    assert run([str(bad), "--target", "es100", "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "bad.psh:4:" in err and "cannot express volume textures" in err
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]
    assert run([str(tmp_path / "missing.psh")]) == 1
    assert "cannot read file" in capsys.readouterr().err
