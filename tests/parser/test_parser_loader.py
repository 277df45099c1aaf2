"""The grammar is found in a checkout and inside an installed wheel (ps2asm/grammars/)."""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import pytest

from ps2asm.parser import grammar_path, sm2_parser
from ps2asm.parser.grammar import grammar_candidates


def test_checkout_grammar_is_found(root):
    assert grammar_path() == root / "grammars" / "sm2.lark"
    assert grammar_path() in grammar_candidates()


def test_parser_is_built_once():
    assert sm2_parser() is sm2_parser()


def test_wheel_ships_the_grammar_and_parses_from_it(root, tmp_path):
    wheels, target, elsewhere = tmp_path / "wheels", tmp_path / "site", tmp_path / "cwd"
    elsewhere.mkdir()
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", str(root), "--no-deps",
                            "--no-build-isolation", "-q", "-w", str(wheels)],
                           capture_output=True, text=True, timeout=300)
    if build.returncode != 0 and "hatchling" in build.stderr:
        pytest.fail("building the wheel needs hatchling: pip install -e '.[test]'")
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("ps2asm-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        assert "ps2asm/grammars/sm2.lark" in names
        assert zf.read("ps2asm/grammars/sm2.lark") == (root / "grammars" / "sm2.lark").read_bytes()
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                              "--target", str(target), str(wheel)], capture_output=True, text=True,
                             timeout=300)
    assert install.returncode == 0, install.stderr
    script = ("import ps2asm, ps2asm.parser as p\n"
              "print(ps2asm.__file__)\nprint(p.grammar_path())\n"
              "sh = ps2asm.parse('ps_2_0\\ndcl_2d s0\\ntexld r0, t0, s0\\nmov oC0, r0\\n',"
              " validate=False)\nprint(len(sh.program.statements))\n")
    env = dict(os.environ, PYTHONPATH=str(target))
    run = subprocess.run([sys.executable, "-c", script], cwd=elsewhere, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    module, grammar, count = run.stdout.split()
    assert module.startswith(str(target)) and grammar == str(target / "ps2asm" / "grammars" /
                                                             "sm2.lark")
    assert count == "3"
