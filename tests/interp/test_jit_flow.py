"""vs_2_x, ps_2_x, vs_3_0 and ps_3_0 on the compiled engine (ps2asm.interp.jit.flow).

The reference is the numpy engine (its flow semantics are tested against the per-lane
float64 reference in test_flow_dynamic.py and against Wine): the JIT must give the same
bits on every lane (NaN payloads aside, test_jit.same_bits), raise the same errors, and run
compiled where it can (``engine == "interp-jit"``, ``jit_steps > 0``).  The hand-worked
cases state the documented values (0 / -0 for indices outside a file, mova's rounding)
independently of either engine.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_flow_dynamic import flow_programs
from test_jit import SPECIALS, same_bits

import ps2asm
from ps2asm.diagnostics import ShaderError
from ps2asm.interp.flow import MAX_EXECUTED
from ps2asm.interp.jit import JIT_ENGINE
from ps2asm.interp.jit import flow as jit_flow
from ps2asm.numerics.profiles import PROFILES
from ps2asm.shader import from_program
from ps2asm.testing.strategies import program_inputs, programs

pytest.importorskip("numba")


@pytest.fixture(autouse=True)
def _cache_dir(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    # one cache for the module's tests (kernels built once), never the user's
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "jit-cache"))


def both(sh: ps2asm.Shader, **run: Any) -> tuple[ps2asm.RunResult, ps2asm.RunResult]:
    """(numpy, jit) runs, compared bit for bit; the jit one ran compiled code."""
    a = sh.run(**run, engine="numpy")
    b = sh.run(**run, engine="jit")
    assert a.engine == "interp"
    assert b.engine == JIT_ENGINE, b.extra
    assert b.extra["jit_steps"] > 0
    same_bits(a, b)
    return a, b


class _Splits:
    """Counts the compiled runs the walker ran for all lanes and for a split's mask."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.all = self.split = 0
        run = jit_flow.CompiledRun.run

        def spy(unit: jit_flow.CompiledRun, st: Any, mask: Any) -> None:
            if mask is True:
                self.all += 1
            else:
                assert 0 < np.count_nonzero(mask) < st.n   # a real split
                self.split += 1
            run(unit, st, mask)
        monkeypatch.setattr(jit_flow.CompiledRun, "run", spy)


def _lanes(drawn: dict[str, np.ndarray], lanes: int, seed: int) -> dict[str, np.ndarray]:
    """The drawn lanes first, then halves in [-2, 2] (branches both ways), then rows of the
    special float32 values (NaN compares, signed zeros, infinities)."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, arr in drawn.items():
        arr = np.asarray(arr, np.float32).reshape(-1, arr.shape[-1])
        big = (rng.integers(-4, 5, (lanes, arr.shape[-1])) / 2).astype(np.float32)
        big[:len(arr)] = arr
        k = len(SPECIALS)
        for c in range(min(4, arr.shape[-1])):
            big[lanes - (c + 1) * k:lanes - c * k, c] = SPECIALS
        out[name] = big
    return out


# -- random programs --------------------------------------------------------------------------

@settings(max_examples=6, deadline=None, suppress_health_check=list(HealthCheck))
@pytest.mark.parametrize("stage", ["ps", "vs"])
@given(data=st.data(), profile=st.sampled_from(["ieee", "d3d9", "nv40", "warp"]),
       precision=st.sampled_from(["fp32", "fp24", "fp16", "ref"]), seed=st.integers(0, 2**16))
def test_random_sm3_flow_programs_agree_bit_for_bit(stage: str, data: st.DataObject,
                                                    profile: str, precision: str, seed: int,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    # divergent if_comp / if p0, loops with break_comp / breakp, callnz on p0, predicated
    # writes, c[aL], v[aL] (ps), o[aL] (vs)
    text, inputs, constants = data.draw(flow_programs(stage))
    sh = ps2asm.parse(text)
    splits = _Splits(monkeypatch)
    run = dict(inputs=_lanes(inputs, 2048, seed), constants=constants, profile=profile,
               precision=precision, shape=2048)
    a = sh.run(**run, engine="numpy")
    b = sh.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE, (b.extra, text, precision)
    # every instruction of these programs is in the compiled subset
    assert b.extra["numpy_steps"] == [], text
    same_bits(a, b)
    event(f"compiled runs under a split: {'yes' if splits.split else 'no'}")


_FLOW_MODELS = ["ps_2_x", "vs_2_x", "ps_3_0", "vs_3_0"]


@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data(), model=st.sampled_from(_FLOW_MODELS),
       profile=st.sampled_from(sorted(PROFILES)), seed=st.integers(0, 2**16))
def test_random_programs_of_every_flow_model_agree_bit_for_bit(
        data: st.DataObject, model: str, profile: str, seed: int) -> None:
    # the project's program drawer: every opcode of the model (lookups, sincos, dsx... run
    # on numpy between the compiled runs), flow blocks and subroutines
    program = data.draw(programs(model, max_instructions=14))
    drawn = data.draw(program_inputs(program, lanes=8))
    shader = from_program(program)
    # pixel programs over an image (dsx/dsy and implicit LODs take 2x2 quads)
    shape: tuple[int, ...] = (32, 64) if program.profile.is_pixel else (2048,)
    lanes = int(np.prod(shape))
    inputs = {k: v.reshape(shape + v.shape[-1:]) for k, v in _lanes(
        {k: np.asarray(v) for k, v in drawn["inputs"].items()}, lanes, seed).items()}
    run = dict(inputs=inputs, constants=drawn["constants"], textures=drawn["textures"],
               profile=profile, shape=shape)
    try:
        a = shader.run(**run, engine="numpy")
    except ShaderError as exc:   # the executed-instruction cap: the JIT must say the same
        with pytest.raises(ShaderError) as jit_exc:
            shader.run(**run, engine="jit")
        assert str(jit_exc.value) == str(exc)
        return
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE or "jit_declined" in b.extra
    assert "did not build" not in b.extra.get("jit_declined", "")
    same_bits(a, b)


# -- hand-worked cases --------------------------------------------------------------------------

VS = "vs_3_0\ndcl_position v0\ndcl_texcoord0 v1\ndcl_texcoord1 v2\ndcl_position o0\n"


def test_a_divergent_if_runs_compiled_runs_under_the_split(
        monkeypatch: pytest.MonkeyPatch) -> None:
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\ndef c0, 0.5, 10, 20, 0\n"
                      "mov r0, c0.w\nif_gt v0.x, c0.x\nmad r0, v0, c0.y, c0.z\nelse\n"
                      "mul r0, v0, c0.z\nendif\nmov oC0, r0\n")
    x = np.zeros((4096, 4), np.float32)
    x[:, 0] = np.linspace(0, 1, 4096)
    splits = _Splits(monkeypatch)
    a, b = both(sh, inputs={"v0": x})
    assert splits.split == 2 and splits.all == 2   # both sides split; before and after not
    assert b.extra["numpy_steps"] == []
    want = np.where(x[:, 0] > 0.5, x[:, 0] * np.float32(10) + np.float32(20),
                    x[:, 0] * np.float32(20))
    assert np.array_equal(b["oC0"][:, 0], want.astype(np.float32))


def test_uniform_flow_needs_no_masks(monkeypatch: pytest.MonkeyPatch) -> None:
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\ndefi i0, 3, 0, 0, 0\ndefb b0, true\n"
                      "mov r0, v0\nrep i0\nadd r0, r0, r0\nendrep\nif b0\nmul r0, r0, v0\n"
                      "endif\nmov oC0, r0\n")
    x = np.resize(SPECIALS, (1024, 4)).astype(np.float32)
    splits = _Splits(monkeypatch)
    a, b = both(sh, inputs={"v0": x})
    assert splits.split == 0 and splits.all > 0
    with np.errstate(all="ignore"):
        want = (x * 8) * x
    assert np.array_equal(a["oC0"].view(np.uint32)[~np.isnan(want)],
                          want.view(np.uint32)[~np.isnan(want)])


def test_predicated_writes_and_setp_per_component() -> None:
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\ndcl_texcoord1 v1\ndef c0, 1, 2, 3, 4\n"
                      "mov r0, c0\nsetp_gt p0, v0, v1\n(p0) add r0, r0, v0\n"
                      "(!p0.yxzw) mul r0.xy, r0, c0.w\nsetp_ne p0.xz, v0, v0\n"
                      "(p0.z) mov r0.w, c0.x\nmov oC0, r0\n")
    rng = np.random.default_rng(3)
    v0 = rng.integers(-2, 3, (2048, 4)).astype(np.float32)
    v1 = rng.integers(-2, 3, (2048, 4)).astype(np.float32)
    v0[:len(SPECIALS), 2] = SPECIALS       # NaN: every comparison but ne false
    a, b = both(sh, inputs={"v0": v0, "v1": v1})
    assert b.extra["numpy_steps"] == []
    # by hand: r0 = c0, then + v0 where v0 > v1, then xy * 4 where !(v0 > v1) (yxzw)
    with np.errstate(invalid="ignore"):
        p = v0 > v1
    r = np.tile(np.float32([1, 2, 3, 4]), (2048, 1))
    r = np.where(p, r + v0, r)
    q = ~p[:, [1, 0, 2, 3]]
    r[:, :2] = np.where(q[:, :2], r[:, :2] * np.float32(4), r[:, :2])
    r[:, 3] = np.where(np.isnan(v0[:, 2]), 1, r[:, 3])
    assert np.array_equal(b["oC0"], r)


def test_mova_rounds_half_away_from_zero_nan_to_zero_and_saturates() -> None:
    # c[a0.x + 128] with c# = # + 0.5 (c0-c255 defined): the value read names the index
    xs = np.float32([0.5, -0.5, 1.49999988, 2.5, -2.5, 0.49999997, -1.5, np.nan, np.inf,
                     -np.inf, 3e9, -3e9, 127.5, -128.5, -0.0, 126.5])
    consts = {f"c{k}": (k + 0.5, 0, 0, 0) for k in range(256)}
    sh = ps2asm.parse(VS + "mova a0.x, v1.x\nmov r0, c[a0.x + 128]\nmov r1, -c[a0.x + 128]\n"
                      "mov o0, r0\nmov o0.y, r1.x\n")
    v1 = np.zeros((len(xs), 4), np.float32)
    v1[:, 0] = xs
    a, b = both(sh, inputs={"v0": np.ones((len(xs), 4), np.float32), "v1": v1},
                constants=consts)
    rounded = [1, -1, 1, 3, -3, 0, -2, 0, 2**31 - 1, -2**31, 2**31 - 1, -2**31, 128, -129,
               0, 127]
    idx = np.array(rounded, np.int64) + 128
    inside = (idx >= 0) & (idx < 256)
    want = np.where(inside, idx + 0.5, 0.0).astype(np.float32)
    assert np.array_equal(b["o0"][:, 0], want)
    # outside the file: 0, and -0 when negated (the negation follows the read)
    assert np.array_equal(np.signbit(b["o0"][:, 1]), np.ones(len(xs), bool))


def test_constants_by_aL_outside_the_file_read_plus_zero() -> None:
    # loop aL from 250 by 3: c[aL + 2] reads c252, c255, then 258 and 261 (outside: +0)
    sh = ps2asm.parse(VS + "dcl_texcoord0 o1\ndefi i0, 4, 250, 3, 0\nmov r0, v1\n"
                      "mov r1, v1\nloop aL, i0\nadd r0, r0, c[aL + 2]\nadd r1, r1, -c[aL + 2]\n"
                      "endloop\nmov o0, r0\nmov o1, r1\n")
    consts = {"c252": (1, 2, 3, 4), "c255": (10, 20, 30, 40)}
    zero = np.zeros((64, 4), np.float32)
    minus = np.full((64, 4), -0.0, np.float32)
    a, b = both(sh, inputs={"v0": zero, "v1": minus}, constants=consts)
    assert np.array_equal(b["o0"][0], [11, 22, 33, 44])
    assert np.array_equal(b["o1"][0], [-11, -22, -33, -44])
    # the sign of a read outside: -0 + (+0) = +0, where -0 + (-0) would stay -0
    sh2 = ps2asm.parse(VS + "defi i0, 1, 255, 1, 0\nmov r0, v1\nloop aL, i0\n"
                       "add r0, r0, -c[aL + 10]\nendloop\nmov o0, r0\n")
    a2, b2 = both(sh2, inputs={"v0": zero, "v1": minus})
    assert not np.signbit(b2["o0"]).any()


def test_inputs_and_outputs_by_a0_in_vs_3_0() -> None:
    # v[a0.x + 1] picks v1 or v2 per lane, +0 where the index names no input;
    # o[a0.y + 1] writes o1 or o2 per lane, nothing where it names no output
    sh = ps2asm.parse(VS + "dcl_texcoord0 o1\ndcl_texcoord1 o2\ndef c0, 7, 8, 9, 5\n"
                      "mova a0.xy, v0\nmov r0, -v[a0.x + 1]\nmov o0, r0\n"
                      "mov o[a0.y + 1], c0\n")
    n = 8
    v0 = np.zeros((n, 4), np.float32)
    v0[:, 0] = [0, 1, 2, -1, 0, 1, 5, -7]
    v0[:, 1] = [0, 1, 2, 3, 1, 0, 3, 0]   # (-1 would name o0)
    v1 = np.tile(np.float32([1, 2, 3, 4]), (n, 1))
    v2 = np.tile(np.float32([5, 6, 7, 8]), (n, 1))
    a, b = both(sh, inputs={"v0": v0, "v1": v1, "v2": v2})
    # indices 1, 2, 3, 0, 1, 2, 6, -6: v1, v2, none, v0 (x = -1), v1, v2, none, none
    assert b["o0"][:, 0].tolist() == [-1, -5, 0, 1, -1, -5, 0, 0]
    assert np.signbit(b["o0"][:, 0]).tolist() == [True, True, False, False] * 2
    got1 = b["o1"].tolist()
    got2 = b["o2"].tolist()
    c0 = [7, 8, 9, 5]
    z = [0, 0, 0, 0]
    assert got1 == [c0, z, z, z, z, c0, z, c0]
    assert got2 == [z, c0, z, z, c0, z, z, z]


def test_relative_input_and_output_by_aL() -> None:
    ps = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\ndcl_texcoord1 v1\ndcl_texcoord2 v2\n"
                      "defi i0, 4, 0, 1, 0\nmov r0, v0\nloop aL, i0\n"
                      "add r0, r0, v[aL + 0]\nendloop\nmov oC0, r0\n")
    rng = np.random.default_rng(5)
    ins = {f"v{k}": rng.standard_normal((512, 4)).astype(np.float32) for k in range(3)}
    a, b = both(ps, inputs=ins)
    want = ((ins["v0"] + ins["v0"]) + ins["v1"]) + ins["v2"] + np.float32(0)  # aL = 3: +0
    assert np.array_equal(b["oC0"], want)
    vs = ps2asm.parse(VS + "dcl_texcoord0 o1\ndcl_texcoord1 o2\ndefi i0, 4, 0, 1, 0\n"
                      "def c0, 1, 1, 1, 1\nmov r0, v1\nloop aL, i0\nmov o[aL + 0], r0\n"
                      "add r0, r0, c0\nendloop\n")
    x = np.zeros((64, 4), np.float32)
    a, b = both(vs, inputs={"v0": x, "v1": x, "v2": x})
    assert b["o0"][0].tolist() == [0] * 4 and b["o1"][0].tolist() == [1] * 4
    assert b["o2"][0].tolist() == [2] * 4   # aL = 3: no o3, nothing written


def test_sm3_pixel_inputs_and_outputs_compile() -> None:
    # vPos, vFace, MRT oC0/oC1 and oDepth, all in compiled code
    sh = ps2asm.parse("ps_3_0\ndcl vPos.xy\ndcl vFace\ndcl_texcoord0 v0\ndef c0, 0.5, 2, 0, 1\n"
                      "mul r0, vPos.xyxy, c0.x\nif_lt vFace.x, c0.z\nmov r0.zw, -v0\nendif\n"
                      "mov oC0, r0\nadd oC1, r0, v0\nmul oDepth, v0.x, c0.y\n")
    h, w = 32, 64
    rng = np.random.default_rng(9)
    face = np.where(rng.random((h, w, 1)) < 0.5, -1, 1).astype(np.float32)
    a, b = both(sh, inputs={"vFace": face,
                            "v0": rng.standard_normal((h, w, 4)).astype(np.float32)},
                shape=(h, w))
    assert b.extra["numpy_steps"] == []
    ys, xs = np.mgrid[0:h, 0:w]
    assert np.array_equal(b["oC0"][..., 0], xs * 0.5)   # vPos: the pixel (D3D9: no +0.5)
    assert set(b.keys()) >= {"oC0", "oC1", "oDepth"}


def test_lookups_between_compiled_runs_under_a_split() -> None:
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\ndcl_2d s0\ndef c0, 0.5, 2, 0, 1\n"
                      "mov r1, c0.z\nif_gt v0.x, c0.x\nmul r0, v0, c0.y\ntexld r1, r0, s0\n"
                      "add r1, r1, v0\nendif\nmov oC0, r1\n")
    rng = np.random.default_rng(2)
    tex = ps2asm.Texture(rng.random((16, 16, 4)).astype(np.float32), filter="linear")
    a, b = both(sh, inputs={"v0": rng.random((32, 32, 4)).astype(np.float32)},
                textures={"s0": tex}, shape=(32, 32))
    assert [s[1] for s in b.extra["numpy_steps"]] == ["texld"]


def test_the_executed_cap_and_call_depth_are_the_numpy_engines() -> None:
    # 256 * 256 passes of one add for the lanes that take the if: over the cap there only
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\ndefi i0, 255, 0, 0, 0\ndef c0, 0.5, 1, 0, 0\n"
                      "mov r0, c0.z\nif_gt v0.x, c0.x\nrep i0\nrep i0\nadd r0, r0, c0.y\n"
                      "endrep\nendrep\nendif\nmov oC0, r0\n")
    x = np.zeros((64, 4), np.float32)
    a, b = both(sh, inputs={"v0": x})   # no lane takes the if: nothing counted
    x[7, 0] = 1
    errors = []
    for engine in ("numpy", "jit"):
        with pytest.raises(ShaderError, match=str(MAX_EXECUTED)) as exc:
            sh.run(inputs={"v0": x}, engine=engine)
        errors.append(str(exc.value))
    assert errors[0] == errors[1]
    rec = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\nmov r0, v0\ncall l0\nmov oC0, r0\nret\n"
                       "label l0\nadd r0, r0, v0\ncall l0\nret\n")
    errors = []
    for engine in ("numpy", "jit"):
        with pytest.raises(ShaderError, match="calls nest deeper") as exc:
            rec.run(inputs={"v0": x}, engine=engine)
        errors.append(str(exc.value))
    assert errors[0] == errors[1]


def test_break_variants_calls_and_nested_aL() -> None:
    sh = ps2asm.parse(
        "ps_3_0\ndcl_texcoord0 v0\ndcl_texcoord1 v1\ndefi i0, 3, 1, 2, 0\ndefi i1, 4, 0, 1, 0\n"
        "def c0, 1, 0.5, 0, 0\ndef c5, 1, 2, 3, 4\ndef c7, 5, 6, 7, 8\n"
        "mov r0, c0.z\nmov r1, c0.z\nsetp_gt p0, v1, c0.y\n"
        "loop aL, i0\n  add r0, r0, c[aL + 4]\n  loop aL, i1\n    break_ge r1.x, v0.y\n"
        "    add r1, r1, c[aL + 5]\n    (p0.y) add r1.y, r1, c0.x\n  endloop\n"
        "  breakp p0.x\n  add r0, r0, c[aL + 4]\n  callnz l0, !p0.z\nendloop\n"
        "mov oC0, r0\nmov oC1, r1\nret\nlabel l0\nmul r0, r0, c0.y\nret\n")
    rng = np.random.default_rng(4)
    ins = {k: (rng.integers(-4, 12, (4096, 4)) / 2).astype(np.float32) for k in ("v0", "v1")}
    a, b = both(sh, inputs=ins)
    assert b.extra["numpy_steps"] == []


# -- the Wine SM3 visual cases ----------------------------------------------------------------

def _wine_checks() -> list[Any]:
    from test_wine_visual_sm3 import CHECKS
    return CHECKS


_RUN = ps2asm.Shader.run
# what may keep a whole run of these cases on numpy: a program with nothing compiled (a lone
# texld, say), shader model 1 stages (not compiled yet)
_DECLINES_OK = ("no instruction", "vs_1_1", "ps_1_")


@pytest.mark.parametrize("check", _wine_checks(),
                         ids=lambda c: f"{c[0]['id']}#{c[1]}@{c[2]}")
def test_wine_sm3_case_on_both_engines(check: tuple[dict[str, Any], int, str],
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Every Shader.run of the case on both engines, bit for bit; the case's Wine colour is
    then checked on the JIT's result (test_wine_visual_sm3 checks it on numpy's)."""
    import test_wine_visual_sm3 as wine
    case, probe_index, profile = check
    runs: list[tuple[str, dict[str, Any]]] = []

    def on_both(self: ps2asm.Shader, *args: Any, **kw: Any) -> ps2asm.RunResult:
        a = _RUN(self, *args, engine="numpy", **kw)
        b = _RUN(self, *args, engine="jit", **kw)
        same_bits(a, b)
        runs.append((str(self.profile), b.extra | {"engine": b.engine}))
        return b
    monkeypatch.setattr(ps2asm.Shader, "run", on_both)
    wine.test_wine_visual_sm3_probe(case, probe_index, profile)
    assert runs
    for model, extra in runs:
        if extra["engine"] == JIT_ENGINE:
            assert extra["jit_steps"] > 0
        else:
            assert extra["jit_declined"].startswith(_DECLINES_OK) or \
                model.startswith(("vs_1", "ps_1")), (model, extra)
    # an SM3 stage of the case with arithmetic ran compiled code
    assert any(e["engine"] == JIT_ENGINE for m, e in runs if m.endswith("3_0")) or all(
        e.get("jit_declined", "").startswith("no instruction")
        for m, e in runs if m.endswith("3_0")), runs
