"""Shader model 1 on the compiled engine (jit/sm1.py): bit for bit the numpy engine.

The reference is the numpy engine (its SM1 semantics, sm1_arith.py and kernels.py, are
checked against Wine, exact fixed-point arithmetic and llvmpipe elsewhere): every output
word of the JIT must be the numpy engine's, NaN payloads aside (test_jit.same_bits says
why), on random ps_1_1-1_4 programs in every SM1 profile and fixed-point format and on
random vs_1_1 programs in every profile.  Where a run or a step stays on numpy the result
must say so; where a program has compiled arithmetic the JIT must really have run it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import test_sm1_arith_wine as wine_arith
import test_wine_visual_sm1 as wine_visual
from hypothesis import given
from hypothesis import strategies as st
from jit_settings import jit_settings
from test_jit import SPECIALS, same_bits

import ps2asm
from ps2asm.interp.jit import JIT_ENGINE
from ps2asm.interp.jit.trace import UNTRACED, traced_opcodes
from ps2asm.ir import INSTRUCTIONS, Kind, Opcode, Profile, RegisterFile
from ps2asm.ir.registers import register_count
from ps2asm.numerics.profiles import PROFILES
from ps2asm.shader import from_program
from ps2asm.testing.strategies import program_inputs, programs

pytest.importorskip("numba")

PIXEL = ("ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4")
# every profile (their ps_1_x formats: fx8, fx9_nv2x, fx_r200, fx12, fp24, fp32 ...), and
# the fixed-point formats as precisions on top of the fp32 profiles
PIXEL_NUMERICS = [(name, None) for name in sorted(PROFILES)] + \
    [(base, fx) for base in ("ieee", "d3d9") for fx in ("fx8", "fx9_nv2x", "fx_r200", "fx12")] + \
    [("d3d9", "fp24"), ("ieee", "fp16"), ("ieee", "ref")]
# vs_1_1: every profile's vertex format (fp32, r500's fp32 without NaN) and the others
VERTEX_NUMERICS = [(name, None) for name in sorted(PROFILES)] + \
    [("d3d9", "fp24"), ("ieee", "fp16"), ("ieee", "ref")]


@pytest.fixture
def _tmp_cache(jit_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # random programs: the suite's kernel cache, never the user's (the Wine cases, the same
    # programs every run, keep theirs in the user's cache, as test_jit_wine does)
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(jit_cache))


def _compiled_arithmetic(shader: ps2asm.Shader) -> bool:
    """Whether some instruction is one the JIT must compile: traced arithmetic (the
    kernels.py kernels trace.py follows) that writes no a0 and reads no c[a0.x + n]."""
    for ins in shader.program.instructions:
        if ins.opcode not in traced_opcodes() or ins.opcode is Opcode.NOP:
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


def _same_words(a: ps2asm.RunResult, b: ps2asm.RunResult) -> None:
    """test_jit.same_bits for float32 results; float64 ones ('ref') word for word too."""
    if all(a[k].dtype == np.float32 for k in a.keys()):
        same_bits(a, b)
        return
    assert a.keys() == b.keys()
    for name in a.keys():
        x, y = a[name], b[name]
        assert x.dtype == y.dtype == np.float64
        bad = (x.view(np.uint64) != y.view(np.uint64)) & ~(np.isnan(x) & np.isnan(y))
        assert not bad.any(), f"{name}: {np.count_nonzero(bad)} words differ"
    assert np.array_equal(a.killed, b.killed)


def _check(a: ps2asm.RunResult, b: ps2asm.RunResult, shader: ps2asm.Shader) -> None:
    assert a.engine == "interp"
    assert "did not build" not in b.extra.get("jit_declined", ""), b.extra
    if b.engine != JIT_ENGINE:   # declined as a whole: only a program with nothing to compile
        assert b.extra["jit_declined"].startswith("no instruction"), b.extra
        assert not _compiled_arithmetic(shader), b.extra
    else:
        assert b.extra["jit_steps"] > 0
    _same_words(a, b)


@pytest.mark.usefixtures("_tmp_cache")
@jit_settings(12)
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


@pytest.mark.usefixtures("_tmp_cache")
@jit_settings(8)
@given(data=st.data(), numerics=st.sampled_from(VERTEX_NUMERICS))
def test_random_vs_1_1_programs_agree_bit_for_bit(data: st.DataObject,
                                                  numerics: tuple[str, str | None]) -> None:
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
    profile, precision = numerics
    run = dict(inputs=inputs, constants=drawn["constants"], profile=profile,
               precision=precision, shape=lanes)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    _check(a, b, shader)


def test_every_sm1_arithmetic_instruction_traces_but_bem() -> None:
    """Every arithmetic instruction of ps_1_x and vs_1_1 is compiled (its kernel traces)
    but bem, which reads texture-stage state (trace.UNTRACED says so), and phase, a marker
    (a numpy step of sm1_texture.py, recorded in numpy_steps)."""
    for prof in (Profile.PS_1_1, Profile.PS_1_3, Profile.PS_1_4, Profile.VS_1_1):
        missing = {op for op, info in INSTRUCTIONS.items()
                   if info.available(prof) and info.kind is Kind.ARITHMETIC} - traced_opcodes()
        assert missing <= {Opcode.BEM, Opcode.PHASE}, (prof, missing)
        assert Opcode.BEM in UNTRACED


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
    """A run whose program has arithmetic the JIT takes ran it, in every format."""
    assert runs   # the case ran its shaders through Shader.run
    for shader, res in runs:
        if _compiled_arithmetic(shader):
            assert res.engine == JIT_ENGINE and res.extra["jit_steps"] > 0, \
                (shader.text(), res.extra)
        else:
            assert res.engine == JIT_ENGINE or \
                res.extra["jit_declined"].startswith("no instruction"), res.extra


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


# -- chosen programs against exact references ---------------------------------------------

def _fixed(x: np.ndarray, bits: int, low: int, high: int, truncate: bool) -> np.ndarray:
    """Integer steps k of x * 2**bits rounded (ties to even) or truncated, clamped to
    [low, high] steps: the register value is k / 2**bits (an exact reference in int64)."""
    v = np.asarray(x, np.float64) * (1 << bits)   # exact: a power-of-two scaling
    k = np.trunc(v) if truncate else np.rint(v)
    return np.clip(k, low, high).astype(np.int64)


@pytest.mark.usefixtures("_tmp_cache")
@pytest.mark.parametrize("profile,bits,low,high,truncate", [
    ("ps1_min", 8, -256, 256, False), ("nv2x", 8, -256, 256, True),
    ("r200", 8, -2048, 2048, False), ("nv30", 10, -2048, 2047, False)])
def test_fixed_point_modifiers_shift_and_sat_match_integer_arithmetic(
        profile: str, bits: int, low: int, high: int, truncate: bool) -> None:
    """``mad_x2_sat r0.rgb, v0_bx2, c0, -v1`` + ``mov_d2 r0.a, 1 - v0.b`` on the JIT,
    against the same steps in integers: inputs and constants quantised, the modified
    source rounded and clamped, the product rounded, the sum, the shift, _sat, the write
    rounded (the co-issued alpha reads v0 as the colour half does)."""
    sh = ps2asm.parse("ps_1_4\ndef c0, 0.75, -0.5, 1.25, 0.3\n"
                      "mad_x2_sat r0.rgb, v0_bx2, c0, -v1\n+mov_d2 r0.a, 1-v0.b\n",
                      lenient=True)   # c0.z = 1.25 beyond [-1, 1]: clamped on read
    rng = np.random.default_rng(5)
    lanes = 4096
    v0 = rng.integers(0, 257, (lanes, 4)) / 256 + rng.choice([0, 1 / 1024], (lanes, 4))
    v1 = rng.uniform(0, 1, (lanes, 4))
    res = sh.run(inputs={"v0": v0.astype(np.float32), "v1": v1.astype(np.float32)},
                 profile=profile, engine="jit")
    assert res.engine == JIT_ENGINE and res.extra["jit_steps"] == 2, res.extra
    one = 1 << bits
    q = lambda x: _fixed(x, bits, low, high, truncate)   # noqa: E731
    # colour inputs: 8-bit UNORM on these profiles, then the register format
    k0 = q(np.rint(np.clip(v0.astype(np.float32), 0, 1) * 255) / 255)
    k1 = q(np.rint(np.clip(v1.astype(np.float32), 0, 1) * 255) / 255)
    kc = q(np.clip(np.array([0.75, -0.5, 1.25, 0.3]), -1, 1))
    bx2 = q((2 * (k0 - one / 2)) / one)                   # v0_bx2, clamped to the range
    prod = q(bx2 * kc / one / one)                        # round(s0 * s1), exact in int64
    val = (prod - k1) * 2                                 # + (-v1), then _x2 (exact)
    val = np.clip(val, 0, one)                            # _sat
    rgb = q(val / one)
    alpha = q((one - k0[:, 2]) / one / 2)                 # 1 - v0.b (rounded), _d2
    want = np.concatenate([rgb[:, :3], alpha[:, None]], axis=1) / one
    got = res["oC0"].astype(np.float64)
    assert np.array_equal(got, want), np.argwhere(got != want)[:3]
    same_bits(sh.run(inputs={"v0": v0.astype(np.float32), "v1": v1.astype(np.float32)},
                     profile=profile, engine="numpy"), res)


@pytest.mark.usefixtures("_tmp_cache")
def test_vs_1_1_address_register_steps_stay_on_numpy_and_say_so() -> None:
    """``mov a0.x`` (floor, Wine's test_mova) and ``c[a0.x + n]`` run as numpy steps on
    the same state between the compiled arithmetic; the result is the numpy engine's."""
    sh = ps2asm.parse("vs_1_1\ndcl_position v0\ndef c1, 10, 11, 12, 13\ndef c2, 20, 21, 22, 23\n"
                      "def c3, 30, 31, 32, 33\nmul r0, v0, c1\nmov a0.x, v0.x\n"
                      "add oPos, c[a0.x + 2], r0\n")
    v0 = np.zeros((4096, 4), np.float32)
    v0[:, 0] = np.tile(np.float32([-1.6, -0.4, 0.4, 1.6, 0.0, -1.0, 2.5, -7.0]), 512)
    v0[:, 1:] = 1
    a = sh.run(inputs={"v0": v0}, engine="numpy")
    b = sh.run(inputs={"v0": v0}, engine="jit")
    assert b.engine == JIT_ENGINE and b.extra["jit_steps"] == 1
    assert [s[1] for s in b.extra["numpy_steps"]] == ["mov", "add"]
    assert "address register" in b.extra["numpy_steps"][0][2]
    same_bits(a, b)
    # floor(-1.6) = -2 reads c0 (never set: 0), floor(-0.4) = -1 reads c1, 0.4 -> c2,
    # 1.6 -> c3; .y adds r0.y = 1 * 11
    want = {-1.6: 0.0, -0.4: 11.0, 0.4: 21.0, 1.6: 31.0}
    for x, cy in want.items():
        row = np.flatnonzero(v0[:, 0] == np.float32(x))[0]
        assert b["oPos"][row, 1] == np.float32(cy + 11), (x, b["oPos"][row])


@pytest.mark.usefixtures("_tmp_cache")
def test_ps_1_1_arithmetic_reads_the_texture_result_a_numpy_step_wrote() -> None:
    """``tex t0`` (numpy) replaces t0's rows; the compiled ``mul`` after it must read the
    texel, not the coordinate: a one-colour texture makes r0 that colour times c0."""
    sh = ps2asm.parse("ps_1_1\ndef c0, 0.5, 0.25, 1, 1\ntex t0\nmul r0, t0, c0\n")
    tex = ps2asm.Texture(np.full((4, 4, 4), 0.5, np.float32), format="rgba32f")
    uv = np.random.default_rng(2).uniform(0, 1, (4096, 4)).astype(np.float32)
    for profile in ("ps1_min", "ieee"):
        res = sh.run(inputs={"t0": uv}, textures={"s0": tex}, profile=profile, engine="jit")
        assert res.engine == JIT_ENGINE and res.extra["jit_steps"] == 1
        assert (res["oC0"] == np.float32([0.25, 0.125, 0.5, 0.5])).all(), profile
