"""Shader model 1 on the compiled engine (jit/sm1.py): bit for bit the numpy engine.

The reference is the numpy engine (its SM1 semantics, sm1_arith.py and kernels.py, are
checked against Wine, exact fixed-point arithmetic and llvmpipe elsewhere): every output
word of the JIT must be the numpy engine's, NaN payloads aside (test_jit.same_bits says
why), on random ps_1_1-1_4 programs in every SM1 profile and fixed-point format and on
random vs_1_1 programs in every profile.  Where a run or a step stays on numpy the result
must say so; where a program has compiled arithmetic the JIT must really have run it.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import test_sm1_arith_wine as wine_arith
import test_wine_visual_sm1 as wine_visual
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_jit import SPECIALS, same_bits

import ps2asm
from ps2asm.interp.jit import JIT_ENGINE
from ps2asm.interp.jit.sm1 import PIXEL_OPCODES, VERTEX_OPCODES
from ps2asm.ir import INSTRUCTIONS, Kind, Opcode, Profile, RegisterFile
from ps2asm.ir.registers import register_count
from ps2asm.numerics.formats import FixedFormat
from ps2asm.numerics.profiles import PROFILES
from ps2asm.shader import from_program
from ps2asm.testing.strategies import program_inputs, programs

pytest.importorskip("numba")

PIXEL = ("ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4")
# every profile (their ps_1_x formats: fx8, fx9_nv2x, fx_r200, fx12, fp24, fp32 ...), and
# the fixed-point formats as precisions on top of the fp32 profiles
PIXEL_NUMERICS = [(name, None) for name in sorted(PROFILES)] + \
    [(base, fx) for base in ("ieee", "d3d9") for fx in ("fx8", "fx9_nv2x", "fx_r200", "fx12")]


@pytest.fixture
def _tmp_cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    # random programs: one cache for the session's draws, never the user's (the Wine cases,
    # the same programs every run, keep theirs in the user's cache, as test_jit_wine does)
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "jit-cache"))


def _compiled_arithmetic(shader: ps2asm.Shader) -> bool:
    """Whether some instruction is one the SM1 writer takes (what a run must compile)."""
    ops = PIXEL_OPCODES if shader.profile.is_pixel else VERTEX_OPCODES
    for ins in shader.program.instructions:
        if ins.opcode not in ops or ins.opcode is Opcode.NOP:
            continue
        if ins.dst is not None and ins.dst.register.file is RegisterFile.ADDR:
            continue
        if any(s.relative is not None for s in ins.srcs):
            continue
        return True
    return False


def _pixel_arguments(profile: str, rng: np.random.Generator, lanes: int) -> dict[str, Any]:
    """t# coordinates of both signs (away from 0 in z and w: the projective divides), v#
    colours beyond [0, 1] (clamped on input), constants beyond [-1, 1] (clamped), random
    rgba32f textures with random stage state, and the special values in every input."""
    stages = register_count(Profile(profile), RegisterFile.TEXCOORD)
    inputs = {f"t{k}": rng.uniform(-2, 2, (lanes, 4)).astype(np.float32) for k in range(stages)}
    for k in range(stages):
        for c in (2, 3):
            col = inputs[f"t{k}"][:, c]
            col[np.abs(col) < 0.25] = 0.5
    inputs.update({f"v{k}": rng.uniform(-0.25, 1.25, (lanes, 4)).astype(np.float32)
                   for k in range(2)})
    # fixed-point steps: values k / 256 hit the rounding ties and the range ends
    inputs["v1"][: lanes // 4] = rng.integers(-300, 300, (lanes // 4, 4)) / 256
    n = len(SPECIALS)
    for name, arr in inputs.items():
        if name.startswith("v"):
            arr[-n:] = SPECIALS[:, None]
    constants = {f"c{k}": rng.uniform(-1.5, 1.5, 4).astype(np.float32) for k in range(8)}
    textures = {}
    for stage in range(stages):
        data = rng.uniform(-1, 1, (8, 8, 4)).astype(np.float32)
        bump = tuple(float(v) for v in rng.integers(-8, 9, 4) / 8)
        lum = (float(rng.integers(0, 9) / 8), float(rng.integers(-4, 5) / 8))
        textures[f"s{stage}"] = ps2asm.Texture(data, format="rgba32f", bump_matrix=bump,
                                               luminance=lum,
                                               projected=bool(rng.integers(0, 4) == 0))
    return dict(inputs=inputs, constants=constants, textures=textures)


def _check(a: ps2asm.RunResult, b: ps2asm.RunResult, shader: ps2asm.Shader) -> None:
    assert a.engine == "interp"
    assert "did not build" not in b.extra.get("jit_declined", ""), b.extra
    if b.engine != JIT_ENGINE:
        # declined as a whole: the run says why (fp24/fp16/... registers, or nothing left)
        why = b.extra["jit_declined"]
        assert "compiled in fp32 and the fixed-point formats only" in why or \
            why.startswith("no instruction"), why
    same_bits(a, b)


@pytest.mark.usefixtures("_tmp_cache")
@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data(), model=st.sampled_from(PIXEL),
       numerics=st.sampled_from(PIXEL_NUMERICS), seed=st.integers(0, 2**32 - 1))
def test_random_ps_1_x_programs_agree_bit_for_bit(data: st.DataObject, model: str,
                                                  numerics: tuple[str, str | None],
                                                  seed: int) -> None:
    program = data.draw(programs(model, max_instructions=10), label="program")
    shader = from_program(program)
    profile, precision = numerics
    run = dict(_pixel_arguments(model, np.random.default_rng(seed), 2048), profile=profile,
               precision=precision)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    _check(a, b, shader)
    fmt = ps2asm.numerics.profiles.get_profile(profile, precision).model_format("ps", True)
    if (isinstance(fmt, FixedFormat) or fmt.name == "fp32") and _compiled_arithmetic(shader):
        assert b.engine == JIT_ENGINE and b.extra["jit_steps"] > 0, b.extra


@pytest.mark.usefixtures("_tmp_cache")
@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data(), profile=st.sampled_from(sorted(PROFILES)))
def test_random_vs_1_1_programs_agree_bit_for_bit(data: st.DataObject, profile: str) -> None:
    program = data.draw(programs("vs_1_1", max_instructions=14), label="program")
    drawn = data.draw(program_inputs(program, lanes=8), label="inputs")
    shader = from_program(program)
    lanes = 4096
    inputs = {}
    for name, arr in drawn["inputs"].items():
        big = np.resize(arr.reshape(-1, 4), (lanes, 4)).astype(np.float32)
        k = len(SPECIALS)
        for c in range(4):
            big[c * k:(c + 1) * k, c] = SPECIALS
            big[2048 + c * k:2048 + (c + 1) * k] = np.roll(SPECIALS, c)[:, None]
        inputs[name] = big
    run = dict(inputs=inputs, constants=drawn["constants"], profile=profile, shape=lanes)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    _check(a, b, shader)
    if PROFILES[profile].vertex.name == "fp32" and _compiled_arithmetic(shader):
        assert b.engine == JIT_ENGINE and b.extra["jit_steps"] > 0, b.extra


def test_the_sm1_writer_covers_the_models_arithmetic() -> None:
    """Every arithmetic instruction of ps_1_x and vs_1_1 is compiled or named as a numpy
    step here: bem (stage state, sm1_texture.py), and mov a0.x (the address register)."""
    for prof, ops in ((Profile.PS_1_4, PIXEL_OPCODES), (Profile.PS_1_1, PIXEL_OPCODES),
                      (Profile.VS_1_1, VERTEX_OPCODES)):
        missing = {op for op, info in INSTRUCTIONS.items()
                   if info.available(prof) and info.kind is Kind.ARITHMETIC} - ops
        assert missing <= {Opcode.BEM, Opcode.PHASE}, (prof, missing)


# -- the Wine SM1 cases on both engines ---------------------------------------------------

def _both_engines(monkeypatch: pytest.MonkeyPatch) -> list[tuple[ps2asm.Shader, Any]]:
    """Every ``Shader.run`` of a case runs on both engines, the results compared bit for
    bit; the case goes on with the JIT's.  Returns the (shader, JIT result) list."""
    runs: list[tuple[ps2asm.Shader, Any]] = []

    def run(self: ps2asm.Shader, *args: Any, **kw: Any) -> ps2asm.RunResult:
        kw.pop("engine", None)
        want = _run(self, *args, engine="numpy", **kw)
        got = _run(self, *args, engine="jit", **kw)
        same_bits(want, got)
        runs.append((self, got))
        return got

    monkeypatch.setattr(ps2asm.Shader, "run", run)
    return runs


_run = ps2asm.Shader.run


def _really_compiled(runs: list[tuple[ps2asm.Shader, Any]]) -> None:
    """A run whose program has arithmetic the JIT takes, in fp32 or fixed point, ran it."""
    assert runs   # the case ran its shaders through Shader.run
    for shader, res in runs:
        fmt = ps2asm.numerics.formats.get_format(res.precision)
        if (isinstance(fmt, FixedFormat) or fmt.name == "fp32") and \
                _compiled_arithmetic(shader):
            assert res.engine == JIT_ENGINE and res.extra["jit_steps"] > 0, \
                (shader.text(), res.extra)
        elif res.engine != JIT_ENGINE:
            why = res.extra["jit_declined"]
            assert "fixed-point formats only" in why or why.startswith("no instruction"), why


_VISUAL = wine_visual
_ARITH = wine_arith


@pytest.mark.parametrize("profile", _VISUAL.PROFILES)
@pytest.mark.parametrize("case", _VISUAL.CASES, ids=lambda c: c["id"])
def test_wine_visual_sm1_case_on_both_engines(case: dict[str, Any], profile: str,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """Each probe as test_wine_visual_sm1 checks it (Wine's colour), every run of it on
    both engines bit for bit."""
    if case["id"] in _VISUAL.SKIPPED:
        pytest.skip(_VISUAL.SKIPPED[case["id"]])
    runs = _both_engines(monkeypatch)
    checked = 0
    for index in range(len(case["probes"])):
        try:
            _VISUAL.test_wine_visual_sm1_probe(case, index, profile)
        except pytest.skip.Exception:
            continue
        checked += 1
    if not checked:
        pytest.skip("every probe is pending in this profile (test_wine_visual_sm1)")
    _really_compiled(runs)


@pytest.mark.parametrize("profile", _ARITH.PROFILES)
@pytest.mark.parametrize("case", _ARITH.ARITH_CASES, ids=lambda c: c["id"])
def test_wine_sm1_arithmetic_case_on_both_engines(case: dict[str, Any], profile: str,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    runs = _both_engines(monkeypatch)
    for index in range(len(case["probes"])):
        _ARITH.test_wine_sm1_arithmetic_probe(case, index, profile)
    _really_compiled(runs)
