"""``ps2asm specialize`` on the command line."""
from __future__ import annotations

from ps2asm.cli import main

TEXT = ("ps_2_0\ndcl t0\ndcl_2d s0\ndcl_2d s1\ntexld r0, t0, s0\ntexld r1, t0, s1\n"
        "mul r1, r1, c1.x\nadd r0, r0, r1\nmov oC0, r0\n")


def test_specialize_prints_asm_and_table(tmp_path, capsys):
    path = tmp_path / "a.psh"
    path.write_text(TEXT)
    rc = main(["specialize", str(path), "-c", "c1=0,0,0,0", "--consume", "oC0.rgb",
               "--texture", "s1=unorm"])
    out = capsys.readouterr().out
    assert rc == 0
    assert out.count("texld") == 1 and "texture slots" in out


def test_specialize_errors_exit_nonzero(tmp_path, capsys):
    path = tmp_path / "a.psh"
    path.write_text(TEXT)
    assert main(["specialize", str(path), "-c", "c1"]) == 1
    assert "cN=x,y,z,w" in capsys.readouterr().err
    assert main(["specialize", str(tmp_path / "missing.psh")]) == 1
    bad = tmp_path / "bad.psh"
    bad.write_text("ps_2_0\nmov oC0, r7\n")
    assert main(["specialize", str(bad)]) == 1


def test_scene_option_takes_constants_outputs_and_texture_ranges(root, capsys):
    # the shipped scene: blend 0 and an RGBA8 atlas, so the two neighbour lookups go away
    assert main(["specialize", str(root / "shaders" / "hologram.psh"), "--scene",
                 str(root / "shaders" / "hologram.scene.toml")]) == 0
    out = capsys.readouterr().out
    asm = out.split("\n\n")[0]
    assert sum(line.startswith("texld") for line in asm.splitlines()) == 1
    assert "texture slots            3       1      -2" in out
