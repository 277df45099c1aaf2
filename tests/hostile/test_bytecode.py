"""Hostile bytecode and containers through the real command line: exit 0/1, no traceback."""
from __future__ import annotations

import random

import pytest

from .conftest import assert_handled, run_cli

PS_WORDS = [0xFFFF0200, 0x0200001F, 0x80000000, 0xB00F0000, 0x0200001F, 0x90000000,
            0xA00F0800, 0x03000042, 0x800F0000, 0xB0E40000, 0xA0E40800, 0x02000001,
            0x800F0800, 0x80E40000, 0x0000FFFF]


def le(words) -> bytes:
    return b"".join((w & 0xFFFFFFFF).to_bytes(4, "little") for w in words)


rng = random.Random(10)
CASES = {
    "empty": b"",
    "three bytes": b"\x00\x02\xff",
    "version only": le([0xFFFF0200]),
    "comment overruns": le([0xFFFF0200, 0x7FFFFFFE, 0xFFFF]),
    "length overruns": le([0xFFFF0200, 0x0F000001, 0xFFFF]),
    "unknown opcode": le([0xFFFF0200, 0x000000EE, 0xFFFF]),
    "random tail": le([0xFFFF0300] + [rng.getrandbits(32) for _ in range(64)]),
    "truncated": le(PS_WORDS)[:-6],
    "fx_2_0 binary": le([0xFEFF0901, 0, 0]),
    "bad header": b"const BYTE g[] = { 0, 2, 255, 255, 999 };\n",
    "header with junk": b"const DWORD g[] = { 0xffff0200, zz };\n",
    "hex text, bad token": b"0xffff0200 0x12345678 0x0000ffff\n",
    "ctab outside": le([0xFFFF0200, 0x0003FFFE, 0x42415443, 28, 0x7FFFFFFF, 0xFFFF]),
}


@pytest.mark.parametrize("command", ["disasm", "check", "asm", "fmt"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_bytecode_is_handled(tmp_path, command, name):
    path = tmp_path / "shader.cso"
    path.write_bytes(CASES[name])
    args = [command, path] + (["-o", tmp_path / "out.cso"] if command == "asm" else [])
    outcome = run_cli(args)
    assert_handled(outcome)
    if command == "disasm" and name not in ("hex text, bad token",):
        assert outcome.returncode == 1, outcome.stdout
    assert not (tmp_path / "out.cso").exists() or outcome.returncode == 0


def test_asm_onto_a_directory_is_an_error(tmp_path):
    src = tmp_path / "a.psh"
    src.write_text("ps_2_0\nmov oC0, c0\n")
    outcome = run_cli(["asm", src, "-o", tmp_path])
    assert_handled(outcome)
    assert outcome.returncode == 1
