"""Round trips over random valid programs of every profile the validator checks.

For each profile ``programs(profile)`` draws: the validator accepts the draw (asserted, not
filtered), ``parse(print_program(p)).program == p`` and
``from_bytecode(to_bytecode(p)).program == p``.  The drawn features themselves (result
shifts, co-issue, phases, source modifiers, the outputs) are checked to occur at all, so a
generator that quietly stopped drawing them fails here.  Example counts follow the Hypothesis
profile ("ci": 60 per profile); the counts are printed at the end of the run (``-s``).
"""
from __future__ import annotations

from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ps2asm
from ps2asm.ir import Opcode, Profile, RegisterFile, print_program
from ps2asm.ir.nodes import SourceModifier
from ps2asm.testing.strategies import DRAWN_PROFILES, engine_profiles, programs
from ps2asm.validate import validate

VALIDATED = [p for p in engine_profiles("validator") if Profile(p) in DRAWN_PROFILES]
COUNTS: Counter[str] = Counter()
_FAST = settings(suppress_health_check=[HealthCheck.too_slow], deadline=None)


def test_every_validator_profile_is_drawn():
    assert set(VALIDATED) == set(engine_profiles("validator")), \
        "programs() lacks a generator for a profile the validator checks"


@pytest.mark.parametrize("profile", VALIDATED)
def test_draws_validate_and_round_trip(profile):
    @given(programs(profile, max_instructions=12))
    @_FAST
    def check(program):
        COUNTS[profile] += 1
        validate(program)  # strict: a draw the validator refuses is a generator bug
        text = print_program(program)
        parsed = ps2asm.parse(text, "<printed>", validate=False).program
        assert parsed == program, text
        data = ps2asm.from_program(program, validate=False).to_bytecode()
        back = ps2asm.from_bytecode(data, validate=False).program
        assert back == program, text

    check()


def _features(program) -> set[str]:
    out = set()
    depth = 0
    for ins in program.instructions:
        if ins.opcode in (Opcode.REP, Opcode.LOOP, Opcode.IF):
            depth += 1
            if depth >= 2:
                out.add("nested")
        elif ins.opcode in (Opcode.ENDREP, Opcode.ENDLOOP, Opcode.ENDIF):
            depth -= 1
        if ins.predicate is not None:
            out.add("predicated")
        if ins.opcode in (Opcode.CALL, Opcode.CALLNZ, Opcode.LABEL, Opcode.SETP, Opcode.LOOP):
            out.add(ins.opcode.value)
        if ins.dst is not None and ins.dst.register.file is RegisterFile.RENDER_TARGET and \
                ins.dst.register.index > 0:
            out.add("oC1-3")
        if ins.shift:
            out.add("shift")
        if ins.coissue:
            out.add("coissue")
        if ins.opcode is Opcode.PHASE:
            out.add("phase")
        if ins.saturate:
            out.add("saturate")
        if ins.dst is not None:
            out.add(f"writes {ins.dst.register.file.name}")
        for src in ins.srcs:
            if src.modifier is not SourceModifier.NONE:
                out.add(f"modifier {src.modifier.name}")
            if src.relative is not None:
                out.add("relative")
        out.add(ins.info.kind.value)
    return out


# what each model's draws must show at least once in 150 derandomised examples
EXPECTED = {
    "ps_1_1": {"shift", "coissue", "saturate", "texture", "writes TEXCOORD", "modifier BIAS",
               "modifier SIGNED_SCALE", "modifier COMPLEMENT"},
    "ps_1_3": {"shift", "coissue", "texture", "writes TEXCOORD"},
    "ps_1_4": {"shift", "coissue", "phase", "texture", "modifier X2", "modifier DZ",
               "modifier DW"},
    "vs_1_1": {"relative", "writes ADDR", "writes TEXCOORD_OUT", "writes COLOR_OUT"},
    "ps_2_0": {"texture", "saturate", "writes RENDER_TARGET", "oC1-3", "writes DEPTH_OUT"},
    "vs_2_0": {"flow", "relative", "writes ADDR", "nested", "call", "callnz", "label",
               "writes FOG_OUT", "writes POINT_SIZE_OUT"},
    # checked once the SM3 validator lands (VALIDATED holds only what it checks)
    "vs_2_x": {"flow", "setp", "predicated"},
    "ps_2_x": {"flow", "texture", "setp", "predicated"},  # calls: the caps minimum has none
    "vs_3_0": {"writes OUTPUT", "nested", "loop", "setp", "predicated", "call"},
    "ps_3_0": {"texture", "loop", "nested", "setp", "predicated", "writes DEPTH_OUT"},
}


@pytest.mark.parametrize("profile", sorted(set(EXPECTED) & set(VALIDATED)))
def test_draws_cover_the_models_features(profile):
    seen: set[str] = set()

    @given(st.data())
    @settings(max_examples=150, derandomize=True, database=None, deadline=None,
              suppress_health_check=list(HealthCheck))
    def collect(data):
        seen.update(_features(data.draw(programs(profile, max_instructions=12))))

    collect()
    assert EXPECTED[profile] <= seen, EXPECTED[profile] - seen


def test_engines_draw_only_what_they_run():
    for engine in ("interpreter", "glsl"):
        assert set(engine_profiles(engine)) <= {p.value for p in DRAWN_PROFILES}


def teardown_module(module):
    if COUNTS:
        print("\nround-trip examples per profile: " +
              ", ".join(f"{p}={n}" for p, n in sorted(COUNTS.items())))
