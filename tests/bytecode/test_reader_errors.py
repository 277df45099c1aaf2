"""Bad bytecode gets one diagnostic located at the DWORD, with a rule, never a crash."""
from __future__ import annotations

import pytest

import ps2asm
from ps2asm.diagnostics import ShaderError

MOV = [0xFFFE0200, 0x02000001, 0x800F0000, 0x80E40001, 0x0000FFFF]  # vs_2_0: mov r0, r1


def error_of(data) -> tuple[str, str]:
    with pytest.raises(ShaderError) as info:
        ps2asm.from_bytecode(data, "bad.vso", validate=False)
    (diag,) = info.value.diagnostics
    return diag.rule, str(info.value)


@pytest.mark.parametrize("data, rule, where", [
    (b"", "bytecode-version", "DWORD 0 (byte 0)"),
    ([0x12345678, 0xFFFF], "bytecode-version", "DWORD 0 (byte 0)"),
    ([0xFFFF0205, 0xFFFF], "bytecode-version", "DWORD 0"),  # ps_2_5 is no model
    (b"\x00\x02\xfe\xff\x01\x00", "bytecode-truncated", "DWORD 1 (byte 4)"),
    (MOV[:3], "bytecode-length", "DWORD 1"),  # cut inside the instruction
    (MOV[:4], "bytecode-truncated", "DWORD 4"),  # no end token
    ([0xFFFE0200, 0x05000001, 0x800F0000, 0xFFFF], "bytecode-length", "DWORD 1"),
    ([0xFFFE0200, 0x01000001, 0x800F0000, 0x80E40001, 0xFFFF], "bytecode-length", "DWORD 3"),
    ([0xFFFE0200, 0x0000007F, 0xFFFF], "bytecode-opcode", "DWORD 1"),
    ([0xFFFF0200, 0x00000001 | 3 << 24, 0x800F0000, 0x80E40001, 0x0, 0xFFFF],
     "bytecode-length", "DWORD 1"),
    ([0xFFFE0200, 0x0000FFFE | 9 << 16, 0x1, 0xFFFF], "bytecode-length", "DWORD 1"),
    ([*MOV, 0x0], "bytecode-trailing", "DWORD 5"),
    ([0xFFFE0200, 0x02000001, 0x800F0000, 0x00E40001, 0xFFFF], "bytecode", "DWORD 3"),
    ([0xFFFE0200, 0x02000001, 0x800F0000, 0x80E4C001, 0xFFFF], "bytecode", "DWORD 3"),
    ([0xFFFE0200, 0x02000001, 0x800F0000, 0x80E41801 | 6 << 28, 0xFFFF], "bytecode-register",
     "DWORD 3"),  # register type 30 does not exist
    ([0xFFFE0101, 0x00000042, 0xB00F0000, 0xFFFF], "bytecode-opcode", "DWORD 1"),  # tex in vs
])
def test_bad_bytecode_is_located_at_its_dword(data, rule, where):
    got_rule, text = error_of(data)
    assert got_rule == rule, text
    assert text.startswith("bad.vso: error: ") and where in text, text
    assert "Traceback" not in text


def test_a_ps_1_x_length_field_is_refused():
    rule, text = error_of([0xFFFF0101, 0x02000001, 0x800F0000, 0x80E40001, 0xFFFF])
    assert rule == "bytecode" and "no length field" in text


def test_bytes_and_dwords_give_the_same_shader():
    data = b"".join(w.to_bytes(4, "little") for w in MOV)
    shader = ps2asm.from_bytecode(data, validate=False)
    assert shader.program == ps2asm.from_bytecode(MOV, validate=False).program
    assert shader.text() == "vs_2_0\nmov r0, r1\n"


def test_validation_errors_of_bytecode_name_the_file(tmp_path):
    path = tmp_path / "unwritten.vso"
    path.write_bytes(b"".join(w.to_bytes(4, "little") for w in MOV))  # reads r1, no oPos
    with pytest.raises(ShaderError) as info:
        ps2asm.load(path)
    rules = {d.rule for d in info.value.diagnostics}
    assert rules == {"uninitialized-temp", "missing-output"}
    assert all(line.startswith(f"{path}: error: ") for line in str(info.value).splitlines())
