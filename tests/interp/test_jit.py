"""The compiled engine (ps2asm.interp.jit): bit for bit the numpy engine, or recorded as not run.

The reference is the numpy engine itself (the semantics under test are its own, kernels.py,
checked against float64 formulas and Wine elsewhere): the JIT must give the same bits, NaN
payloads and signed zeros included, on every lane.  Kernels compile in seconds, so the
property draws few programs, each over many lanes with the special values in every input.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ps2asm
from ps2asm.assets import atlas
from ps2asm.diagnostics import UsageError
from ps2asm.interp.jit import AUTO_WARM_LANES, JIT_ENGINE, store
from ps2asm.interp.jit.codegen import JIT_OPCODES
from ps2asm.numerics.profiles import PROFILES
from ps2asm.shader import from_program
from ps2asm.testing.strategies import program_inputs, programs

pytest.importorskip("numba")

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]

# every float32 class the arithmetic treats apart: zeros, subnormals, normals at both ends,
# infinities, NaN (two payloads), values near the rounding-sensitive points of frc/cmp
SPECIALS = np.array([0.0, -0.0, 1e-45, -1e-45, 1.2e-38, -3e-39, 1.0, -1.0, 0.5, -0.5,
                     3.4028235e38, -3.4028235e38, np.inf, -np.inf, np.nan, 0.99999994,
                     -0.99999994, 1.0000001, 2.0, 16777216.0, 1e20, -7.25], np.float32)
SPECIALS_BITS = SPECIALS.view(np.uint32).copy()
SPECIALS_BITS[14] = 0x7FC00001   # a NaN with a payload beside the default one
SPECIALS = SPECIALS_BITS.view(np.float32)


def same_bits(a: ps2asm.RunResult, b: ps2asm.RunResult) -> None:
    """Every output word identical, except that where both are NaN their payloads may
    differ: IEEE 754 leaves unspecified which NaN an operation on two NaNs returns, x86
    returns its first operand's, and LLVM (numba) may swap a product's operands, so
    NaN(a) * NaN(b) can give either payload (or sign) in the compiled code.  A NaN meeting
    a number keeps its payload on both engines, and that is compared."""
    assert a.keys() == b.keys()
    for name in a.keys():
        x, y = a[name], b[name]
        assert x.dtype == y.dtype == np.float32
        bad = np.flatnonzero((x.view(np.uint32) != y.view(np.uint32))
                             & ~(np.isnan(x) & np.isnan(y)))
        assert bad.size == 0, f"{name}: {bad.size} words differ, first at {bad[0]}: " \
                              f"{x.reshape(-1)[bad[0]]!r} vs {y.reshape(-1)[bad[0]]!r}"
    assert np.array_equal(a.killed, b.killed)


@pytest.fixture(autouse=True)
def _cache_dir(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    # one cache for the module's tests (kernels built once), never the user's
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "jit-cache"))


_JIT_PROFILES = sorted(PROFILES)


@settings(max_examples=5, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data(), model=st.sampled_from(["ps_2_0", "vs_2_0"]),
       profile=st.sampled_from(_JIT_PROFILES))
def test_jit_and_numpy_agree_bit_for_bit_on_random_programs(data: st.DataObject, model: str,
                                                            profile: str) -> None:
    ops = sorted(op.value for op in JIT_OPCODES) + ["texld", "texkill", "sincos", "m4x4"]
    program = data.draw(programs(model, max_instructions=14, ops=ops))
    drawn = data.draw(program_inputs(program, lanes=8))
    shader = from_program(program)
    lanes = 4096
    inputs = {}
    for name, arr in drawn["inputs"].items():
        # the drawn lanes tiled over many lanes, the special values in every component
        big = np.resize(arr.reshape(-1, 4), (lanes, 4)).astype(np.float32)
        k = len(SPECIALS)
        for c in range(4):
            big[c * k:(c + 1) * k, c] = SPECIALS
            big[2048 + c * k:2048 + (c + 1) * k] = np.roll(SPECIALS, c)[:, None]
        inputs[name] = big
    run = dict(inputs=inputs, constants=drawn["constants"], textures=drawn["textures"],
               profile=profile, shape=lanes)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert a.engine == "interp"
    assert b.engine == JIT_ENGINE or "jit_declined" in b.extra
    assert "did not build" not in b.extra.get("jit_declined", "")
    same_bits(a, b)


def _hologram_run(filt: str, blend: float, size: int = 96) -> dict:
    rng = np.random.default_rng(7)
    t0 = np.zeros((size, size, 4), np.float32)
    t0[..., :2] = rng.random((size, size, 2), dtype=np.float32)
    t1 = np.zeros((size, size, 4), np.float32)
    t1[..., 0] = rng.random((size, size), dtype=np.float32)
    t1[0, :8, 0] = SPECIALS[:8]   # DP outside [0, 1], NaN, inf: the _sat and clamps
    return dict(inputs={"t0": t0, "t1": t1},
                constants={"c0": (3, 0, 0, 0), "c1": (blend, 0, 0, 0)},
                textures={"s0": ps2asm.Texture(atlas(3, 192), filter=filt, address="clamp")})


@pytest.mark.parametrize("filt", ["point", "linear"])
@pytest.mark.parametrize("blend", [0.0, 1.0])
def test_hologram_is_bit_identical_on_both_engines(filt: str, blend: float) -> None:
    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    run = _hologram_run(filt, blend)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE
    # the arithmetic is compiled; the three lookups run on the numpy sampler, and say so
    assert b.extra["jit_steps"] == 40
    assert [s[1] for s in b.extra["numpy_steps"]] == ["texld"] * 3
    same_bits(a, b)
    # the output is not trivially equal: frames differ across the image
    assert len(np.unique(a["oC0"].reshape(-1, 4), axis=0)) > 10


def test_outside_the_subset_runs_on_numpy_and_says_why() -> None:
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\nif_gt v0.x, v0.y\nmov oC0, v0\nelse\n"
                      "mov oC0, -v0\nendif\n")
    r = sh.run(inputs={"v0": np.ones((64, 4), np.float32)}, engine="jit")
    # per-lane flow runs compiled (test_jit_flow.py); its lookups would stay on numpy
    assert r.engine == JIT_ENGINE and r.extra["numpy_steps"] == []
    # fp24 registers, a trace, and small auto runs are declined the same way
    sh2 = ps2asm.parse("ps_2_0\ndcl t0\nadd r0, t0, t0\nmov oC0, r0\n")
    uv = {"t0": np.full((64, 4), 0.25, np.float32)}
    assert "fp24" in sh2.run(inputs=uv, precision="fp24", engine="jit").extra["jit_declined"]
    assert "trace" in sh2.run(inputs=uv, trace=0, engine="jit").extra["jit_declined"]
    small = sh2.run(inputs=uv, engine="auto")
    assert small.engine == "interp" and small.extra["jit_declined"].startswith("auto")
    assert sh2.run(inputs=uv).extra == {}   # the default engine is numpy, nothing recorded


def test_auto_takes_the_jit_for_a_loaded_kernel_and_enough_lanes() -> None:
    sh = ps2asm.parse("ps_2_0\ndcl t0\nmad r0, t0, t0, t0\nmov oC0, r0\n")
    uv = {"t0": np.resize(SPECIALS, (AUTO_WARM_LANES, 4)).astype(np.float32)}
    cold = sh.run(inputs=uv, engine="auto")
    assert cold.engine == "interp" and cold.extra["jit_declined"].startswith("auto")
    sh.run(inputs={"t0": uv["t0"][:64]}, engine="jit")   # a small run loads the kernel
    warm = sh.run(inputs=uv, engine="auto")
    assert warm.engine == JIT_ENGINE
    same_bits(cold, warm)


def test_an_unknown_engine_is_a_usage_error() -> None:
    sh = ps2asm.parse("ps_2_0\ndcl t0\nmov oC0, t0\n")
    with pytest.raises(UsageError, match="engine"):
        sh.run(inputs={"t0": np.zeros((4, 4), np.float32)}, engine="gpu")


def test_partial_precision_steps_run_on_numpy_between_kernels() -> None:
    sh = ps2asm.parse("ps_2_0\ndcl t0\nmul r0, t0, t0\nrcp_pp r1.x, r0.x\n"
                      "mad r0, r0, r1.x, t0\nmov oC0, r0\n")
    uv = {"t0": np.resize(SPECIALS, (1024, 4)).astype(np.float32)}
    a = sh.run(inputs=uv, profile="nv40", engine="numpy")
    b = sh.run(inputs=uv, profile="nv40", engine="jit")
    assert b.engine == JIT_ENGINE
    assert [s[1] for s in b.extra["numpy_steps"]] == ["rcp"]
    assert "fp16" in b.extra["numpy_steps"][0][2]
    same_bits(a, b)


def test_kernel_key_changes_with_program_format_and_version() -> None:
    base = store.kernel_key("source A", "fp32", "ieee", version="1.0")
    assert base == store.kernel_key("source A", "fp32", "ieee", version="1.0")
    assert base != store.kernel_key("source B", "fp32", "ieee", version="1.0")
    assert base != store.kernel_key("source A", "fp16", "ieee", version="1.0")
    assert base != store.kernel_key("source A", "fp32", "d3d9", version="1.0")
    assert base != store.kernel_key("source A", "fp32", "ieee", version="1.1")


def test_the_cache_is_invalidated_when_the_program_or_version_changes(
        tmp_path: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    uv = {"t0": np.full((64, 4), 0.5, np.float32)}
    one = ps2asm.parse("ps_2_0\ndcl t0\nadd r0, t0, t0\nmov oC0, r0\n")
    other = ps2asm.parse("ps_2_0\ndcl t0\nsub r0, t0, t0\nmov oC0, r0\n")
    r1 = one.run(inputs=uv, engine="jit")
    assert r1.engine == JIT_ENGINE and r1["oC0"][0, 0] == 1.0
    files = {p.name for p in (tmp_path / "jit").glob("k_*.py")}
    assert files == {f"k_{r1.extra['jit_key']}.py"}
    r2 = other.run(inputs=uv, engine="jit")     # another program: another kernel
    assert r2.extra["jit_key"] != r1.extra["jit_key"] and r2["oC0"][0, 0] == 0.0
    assert not r2.extra["jit_file_cached"]
    monkeypatch.setattr(store, "ps2asm_version", lambda: "999.0")   # a new ps2asm
    r3 = one.run(inputs=uv, engine="jit")
    assert r3.extra["jit_key"] not in (r1.extra["jit_key"], r2.extra["jit_key"])
    assert len(list((tmp_path / "jit").glob("k_*.py"))) == 3
    assert r3["oC0"][0, 0] == 1.0


def test_a_written_kernel_file_is_found_again(tmp_path: pytest.TempPathFactory,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # the module loader itself, on a source without numba: written once, then reused
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    source = "VALUE = 42\n"
    key = store.kernel_key(source, "fp32", "ieee")
    module, existed = store.load_module(source, key)
    assert module.VALUE == 42 and not existed
    store._loaded.clear()
    module, existed = store.load_module(source, key)
    assert module.VALUE == 42 and existed
    assert not list((tmp_path / "jit").glob(".k_*"))   # no temporary left behind


def test_a_kernel_that_does_not_build_is_recorded_and_runs_on_numpy(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import ps2asm.interp.jit as jit

    def broken(source: str, key: str) -> None:
        raise RuntimeError("numba says no\nmore detail")
    monkeypatch.setattr(jit, "load_module", broken)
    sh = ps2asm.parse("ps_2_0\ndcl t0\nadd r0, t0, t0\nmov oC0, r0\n")
    uv = {"t0": np.full((64, 4), 0.25, np.float32)}
    r = sh.run(inputs=uv, engine="jit")
    assert r.engine == "interp"
    assert r.extra["jit_declined"] == "the kernel did not build: RuntimeError: numba says no"
    assert r["oC0"][0, 0] == 0.5
