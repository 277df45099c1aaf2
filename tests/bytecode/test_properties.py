"""Properties: bytecode round trip over valid random programs, and a fuzz over random and
mutated bytecode where ``ShaderError`` is the only exception the reader may raise."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ps2asm
from ps2asm.diagnostics import ShaderError, UsageError
from ps2asm.ir import Profile
from ps2asm.testing.strategies import programs

DATA = Path(__file__).resolve().parents[1] / "conformance"
SEEDS = [[int(w, 16) for w in v["dwords"]] for v in json.loads(
    (DATA / "wine_asm" / "cases.json").read_text("utf-8"))["assemble"]]


def _drawn(profile: Profile) -> bool:
    """Whether ``programs`` draws this profile yet (it grows with the front end)."""
    try:
        programs(profile)
    except UsageError:
        return False
    return True


DRAWN_PROFILES = [p.value for p in Profile if _drawn(p)]


@pytest.mark.parametrize("profile", DRAWN_PROFILES)
def test_from_bytecode_of_to_bytecode_is_the_identity(profile):
    @given(programs(profile, max_instructions=12))
    @settings(suppress_health_check=[HealthCheck.too_slow], deadline=None)
    def check(program):
        data = ps2asm.from_program(program, validate=False).to_bytecode()
        assert len(data) % 4 == 0
        back = ps2asm.from_bytecode(data, validate=False)
        assert back.program == program
        assert back.to_bytecode() == data

    check()


def _only_shader_errors(data) -> None:
    try:
        shader = ps2asm.from_bytecode(data, "<fuzz>", validate=False)
    except ShaderError as exc:
        text = str(exc)
        assert "DWORD" in text or "CTAB" in text, text  # located at the DWORD (or the CTAB)
        return
    # what decodes re-encodes to the same DWORDs
    words = data if isinstance(data, list) else None
    if words is not None:
        assert shader.to_bytecode() == b"".join(w.to_bytes(4, "little") for w in words)


_versions = st.sampled_from([p.version_token for p in Profile])


@given(st.binary(max_size=200))
@settings(max_examples=300)
def test_random_bytes_raise_only_shader_errors(data):
    _only_shader_errors(data)


@given(_versions, st.lists(st.integers(0, 0xFFFFFFFF), max_size=40))
@settings(max_examples=300)
def test_random_dwords_after_a_version_token_raise_only_shader_errors(version, tail):
    _only_shader_errors([version, *tail])


@given(st.sampled_from(SEEDS), st.data())
@settings(max_examples=500)
def test_mutated_wine_bytecode_raises_only_shader_errors(seed, data):
    words = list(seed)
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(words) - 1)) if words else 0
        action = data.draw(st.sampled_from(["flip", "word", "drop", "insert", "cut"]))
        if not words:
            break
        if action == "flip":
            words[at] ^= 1 << data.draw(st.integers(0, 31))
        elif action == "word":
            words[at] = data.draw(st.integers(0, 0xFFFFFFFF))
        elif action == "drop":
            del words[at]
        elif action == "insert":
            words.insert(at, data.draw(st.integers(0, 0xFFFFFFFF)))
        else:
            words = words[:at]
    _only_shader_errors(words)
