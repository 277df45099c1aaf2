"""``ps2asm asm`` and ``ps2asm disasm``, and the other commands on bytecode input."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from ps2asm.cli import main

ROOT = Path(__file__).resolve().parents[2]
VECTORS = json.loads((ROOT / "tests/conformance/wine_asm/cases.json").read_text("utf-8"))[
    "assemble"]
PS = "ps_2_0\ndcl t0\ndcl_2d s0\ntexld r0, t0, s0\nmov oC0, r0\n"
PS_WORDS = [0xFFFF0200, 0x0200001F, 0x80000000, 0xB00F0000, 0x0200001F, 0x90000000,
            0xA00F0800, 0x03000042, 0x800F0000, 0xB0E40000, 0xA0E40800, 0x02000001,
            0x800F0800, 0x80E40000, 0x0000FFFF]


def le(words) -> bytes:
    return b"".join(w.to_bytes(4, "little") for w in words)


@pytest.fixture
def psh(tmp_path):
    path = tmp_path / "a.psh"
    path.write_text(PS)
    return path


def test_asm_writes_the_dwords_wine_writes(psh, tmp_path):
    out = tmp_path / "a.cso"
    assert main(["asm", str(psh), "-o", str(out)]) == 0
    assert out.read_bytes() == le(PS_WORDS)


def test_asm_hex_and_header_forms_read_back(psh, tmp_path, capsys):
    assert main(["asm", str(psh)]) == 0
    hex_text = capsys.readouterr().out
    assert hex_text.splitlines()[0] == "0xffff0200,"
    (tmp_path / "a.txt").write_text(hex_text)
    assert main(["asm", str(psh), "--format", "header", "--name", "g_ps", "-o",
                 str(tmp_path / "a.h")]) == 0
    assert "const DWORD g_ps[]" in (tmp_path / "a.h").read_text()
    for name in ("a.txt", "a.h"):
        assert main(["disasm", str(tmp_path / name)]) == 0
        assert capsys.readouterr().out.startswith(PS)


def test_disasm_prints_canonical_text_and_the_slot_count(tmp_path, capsys):
    cso = tmp_path / "a.cso"
    cso.write_bytes(le(PS_WORDS))
    assert main(["disasm", str(cso)]) == 0
    assert capsys.readouterr().out == (
        PS + "\n// approximately 2 instruction slots used (1 texture, 1 arithmetic)\n")


@pytest.mark.parametrize("vector", [v for v in VECTORS if v["id"] in (
    "vs_1_1-0", "ps_1_4-0", "ps_1_3-18", "vs_3_0-14", "ps_3_0-12", "vs_2_x-3")],
    ids=lambda v: v["id"])
def test_disasm_reads_every_model(vector, tmp_path, capsys):
    path = tmp_path / "v.bin"
    path.write_bytes(le(int(w, 16) for w in vector["dwords"]))
    assert main(["disasm", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(vector["profile"] + "\n") and "instruction slot" in out


def test_check_and_run_take_bytecode(tmp_path, capsys):
    cso = tmp_path / "a.cso"
    cso.write_bytes(le(PS_WORDS))
    assert main(["check", str(cso)]) == 0
    assert capsys.readouterr().out.startswith(f"{cso}: ok (ps_2_0, 2 instructions")


def test_bad_bytecode_exits_1_located(tmp_path, capsys):
    cso = tmp_path / "bad.cso"
    cso.write_bytes(le(PS_WORDS[:9]))
    assert main(["disasm", str(cso)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{cso}: error: DWORD 7 (byte 28):") and "[bytecode-length]" in err


def test_asm_without_output_or_with_a_bad_name_is_a_usage_error(psh, capsys):
    assert main(["asm", str(psh), "--format", "raw"]) == 1
    assert "give -o" in capsys.readouterr().err
    assert main(["asm", str(psh), "--format", "header", "--name", "1x"]) == 1
    assert "not a C identifier" in capsys.readouterr().err


def test_run_takes_ctab_names(tmp_path, capsys):
    import ps2asm
    from ps2asm.bytecode.ctab import Constant, ConstantTable

    shader = ps2asm.parse("ps_2_0\nmov oC0, c2\n")
    table = ConstantTable((Constant("g_fTime", "float4", 2, 1, "scalar", "float", 1, 1),))
    cso = tmp_path / "time.pso"
    cso.write_bytes(shader.to_bytecode(ctab=table))
    assert main(["disasm", str(cso)]) == 0
    listing = capsys.readouterr().out
    assert "//   float g_fTime;" in listing and "//   g_fTime      c2" in listing
    assert main(["run", str(cso), "-c", "g_fTime=1.5,0.25"]) == 0
    by_name = capsys.readouterr().out.splitlines()[1:]  # the first line has the run time
    assert main(["run", str(cso), "-c", "c2=1.5,0.25"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == by_name
    assert "1.5" in "\n".join(by_name) and "0.25" in "\n".join(by_name)


def test_the_interface_json_names_ctab_constants(tmp_path, capsys):
    import ps2asm
    from ps2asm.bytecode.ctab import Constant, ConstantTable

    shader = ps2asm.parse("ps_2_0\nmov oC0, c2\n")
    table = ConstantTable((Constant("g_fTime", "float4", 2, 1, "scalar", "float", 1, 1),))
    cso = tmp_path / "time.pso"
    cso.write_bytes(shader.to_bytecode(ctab=table))
    assert main(["glsl", str(cso), "--target", "glsl330", "--interface"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["named_constants"] == [
        {"name": "g_fTime", "register": "c2", "register_count": 1, "glsl": "ps_c[2]"}]
    from ps2asm.glsl import emit
    assert emit(ps2asm.load(cso)).interface.name_of("g_fTime") == "ps_c[2]"


def test_run_takes_ctab_sampler_names(tmp_path, capsys):
    import ps2asm
    from ps2asm.bytecode.ctab import Constant, ConstantTable

    shader = ps2asm.parse(PS)
    table = ConstantTable((Constant("g_tex", "sampler", 0, 1, "object", "sampler2d", 1, 1),))
    cso = tmp_path / "tex.pso"
    cso.write_bytes(shader.to_bytecode(ctab=table))
    assert main(["run", str(cso), "-t", "g_tex=builtin:cube"]) == 1  # s0 is a 2D sampler
    assert "s0" in capsys.readouterr().err
    assert main(["run", str(cso), "-t", "g_tex=builtin:atlas3x3"]) == 0
