"""The compiled engine (ps2asm.interp.jit): bit for bit the numpy engine, or recorded as not run.

The reference is the numpy engine itself (the semantics under test are its own, kernels.py,
checked against float64 formulas and Wine elsewhere): the JIT must give the same bits, NaN
payloads and signed zeros included, on every lane (where two NaNs meet the payload may
differ: ``same_bits``).  Kernels compile in seconds, so the properties draw few programs,
each over many lanes with the special values in every input, and share one kernel cache
for the session (``jit_cache``, tests/conftest.py).

The every-model property is built from the tables, not from what the JIT takes today: every
model the interpreter runs, every register format that model has (None: the profile's own)
and every hardware profile.  Where the JIT declines a run, the result must be the numpy
engine's with the reason recorded; where it runs, the bits must be numpy's.  A model, format
or op the JIT learns is then covered here without a change (the session's tally, printed at
the end, shows what ran where).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from jit_settings import jit_settings

import ps2asm
from ps2asm.assets import atlas
from ps2asm.diagnostics import UsageError
from ps2asm.interp.jit import AUTO_WARM_LANES, JIT_ENGINE, store
from ps2asm.interp.jit.codegen import JIT_OPCODES
from ps2asm.interp.stages import PS_1_X
from ps2asm.ir import Profile
from ps2asm.numerics.formats import FORMATS, FixedFormat
from ps2asm.numerics.profiles import PROFILES
from ps2asm.shader import from_program
from ps2asm.testing.strategies import (
    DRAWN_PROFILES,
    engine_profiles,
    lane_shape,
    program_inputs,
    programs,
)

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]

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
    a number keeps its payload on both engines, and that is compared.  Words are float32,
    or float64 at precision 'ref'."""
    assert a.keys() == b.keys()
    for name in a.keys():
        x, y = a[name], b[name]
        assert x.dtype == y.dtype and x.dtype in (np.float32, np.float64) and x.shape == y.shape
        bits = np.dtype(f"u{x.dtype.itemsize}")
        bad = np.flatnonzero((x.view(bits) != y.view(bits)) & ~(np.isnan(x) & np.isnan(y)))
        assert bad.size == 0, f"{name}: {bad.size} words differ, first at {bad[0]}: " \
                              f"{x.reshape(-1)[bad[0]]!r} vs {y.reshape(-1)[bad[0]]!r}"
    assert np.array_equal(a.killed, b.killed)


def check_run(a: ps2asm.RunResult, b: ps2asm.RunResult) -> None:
    """``b`` (engine="jit") against ``a`` (engine="numpy", same arguments): the same bits,
    and what ran where recorded: the JIT's steps, each step it left to numpy with its
    reason, or the reason it declined the whole run."""
    assert a.engine == "interp"
    if b.engine == JIT_ENGINE:
        assert b.extra["jit_steps"] > 0 and len(b.extra["jit_key"]) == 32
        for line, opcode, why in b.extra["numpy_steps"]:
            # line: the source line (None for a program built in memory, no spans)
            assert (line is None or line > 0) and opcode and isinstance(why, str) and why
        assert "jit_declined" not in b.extra
    else:
        assert b.engine == "interp", b.engine
        why = b.extra.get("jit_declined")
        assert isinstance(why, str) and why, b.extra
        # a kernel that does not build is a generator bug, not a decline
        assert "did not build" not in why, why
    same_bits(a, b)


@pytest.fixture(autouse=True)
def _cache_dir(jit_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # one cache for the session's tests (kernels built once), never the user's
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(jit_cache))


_JIT_PROFILES = sorted(PROFILES)


def many_lanes(arr: np.ndarray, lead: tuple[int, ...]) -> np.ndarray:
    """A drawn input (a few lanes) tiled over the lead shape ``lead`` (at least 2,136 lanes),
    with every special value in every component: lanes [22c, 22c + 22) hold them in component
    c alone, lanes from 2048 on in all four components at once (rotated per component)."""
    width = arr.shape[-1]
    big = np.resize(arr.reshape(-1, width), (int(np.prod(lead)), width)).astype(np.float32)
    k = len(SPECIALS)
    for c in range(width):
        big[c * k:(c + 1) * k, c] = SPECIALS
        big[2048 + c * k:2048 + (c + 1) * k] = np.roll(SPECIALS, c)[:, None]
    return big.reshape(lead + (width,))


@jit_settings(5)
@given(data=st.data(), model=st.sampled_from(["ps_2_0", "vs_2_0"]),
       profile=st.sampled_from(_JIT_PROFILES))
def test_jit_and_numpy_agree_bit_for_bit_on_random_programs(data: st.DataObject, model: str,
                                                            profile: str, jit_tally) -> None:
    # the compiled subset's opcodes densely, with a few steps that stay on numpy between
    ops = sorted(op.value for op in JIT_OPCODES) + ["texld", "texkill", "sincos", "m4x4"]
    program = data.draw(programs(model, max_instructions=14, ops=ops))
    drawn = data.draw(program_inputs(program, lanes=8))
    shader = from_program(program)
    lanes = 4096
    inputs = {name: many_lanes(arr, (lanes,)) for name, arr in drawn["inputs"].items()}
    run = dict(inputs=inputs, constants=drawn["constants"], textures=drawn["textures"],
               profile=profile, shape=lanes)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    check_run(a, b)
    jit_tally(f"random programs, compiled subset, {model} fp32", b)


# every model the interpreter runs (and programs() draws), every format the model has (None:
# the hardware profile's own), every hardware profile
_MODELS = [m for m in engine_profiles("interpreter") if Profile(m) in DRAWN_PROFILES]


def _formats(model: str) -> list[str | None]:
    fixed_ok = Profile(model) in PS_1_X   # the fixed-point formats are ps_1_x registers only
    return [None] + [name for name, fmt in FORMATS.items()
                     if fixed_ok or not isinstance(fmt, FixedFormat)]


# few programs per model (each can be a kernel to compile), more under a larger profile
# ("thorough": 100 each), many lanes each
_PER_MODEL = max(3, settings().max_examples // 20)
_MANY = 3 * 8192   # over the JIT's 8192-lane part: a tile runs as three parts on threads


@pytest.mark.parametrize("model", _MODELS)
@jit_settings(_PER_MODEL)
@given(data=st.data())
def test_every_model_format_and_profile_is_numpy_bit_for_bit_or_declined(
        model: str, data: st.DataObject, jit_tally) -> None:
    precision = data.draw(st.sampled_from(_formats(model)), label="precision")
    profile = data.draw(st.sampled_from(_JIT_PROFILES), label="profile")
    program = data.draw(programs(model, max_instructions=12), label="program")
    drawn = data.draw(program_inputs(program, lanes=8), label="inputs")
    # the drawer's lane shape, widened: (lanes,), or (2, lanes / 2) of whole 2x2 quads for
    # derivatives (also where no input gives a shape: then ``shape`` does)
    lead = (_MANY,) if len(lane_shape(program)) == 1 else (2, _MANY // 2)
    inputs = {name: many_lanes(arr, lead) for name, arr in drawn["inputs"].items()}
    run = dict(inputs=inputs, constants=drawn["constants"], textures=drawn["textures"],
               precision=precision, profile=profile, shape=lead)
    shader = from_program(program)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    check_run(a, b)
    jit_tally(f"random programs, {model}", b)


def test_every_model_is_drawn() -> None:
    # the property above covers what the interpreter runs, not a list kept by hand
    assert set(_MODELS) == set(engine_profiles("interpreter"))
    assert {"vs_1_1", "ps_1_1", "ps_1_4", "vs_2_0", "ps_2_0", "vs_3_0", "ps_3_0"} <= set(_MODELS)
    assert _formats("ps_2_0")[:5] == [None, "fp32", "fp24", "fp16", "ref"]
    assert "fx8" in _formats("ps_1_1") and "fx8" not in _formats("vs_1_1")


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
def test_hologram_is_bit_identical_on_both_engines(filt: str, blend: float, jit_tally) -> None:
    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    run = _hologram_run(filt, blend)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE
    # the arithmetic and the three lookups are compiled (test_jit_sampling.py)
    assert b.extra["jit_steps"] == 43 and b.extra["numpy_steps"] == []
    check_run(a, b)
    jit_tally("hologram, fp32", b)
    # the output is not trivially equal: frames differ across the image
    assert len(np.unique(a["oC0"].reshape(-1, 4), axis=0)) > 10


@pytest.mark.parametrize("precision", ["fp24", "fp16", "ref", "fp24_ieee"])
def test_hologram_in_every_format_on_both_engines(precision: str, jit_tally) -> None:
    # the JIT's bits where it takes the format, the decline and numpy's bits where not
    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    for filt in ("point", "linear"):
        for blend in (0.0, 1.0):
            run = dict(_hologram_run(filt, blend, size=64), precision=precision)
            a = shader.run(**run, engine="numpy")
            b = shader.run(**run, engine="jit")
            check_run(a, b)
            jit_tally(f"hologram, {precision}", b)


def test_outside_the_subset_runs_on_numpy_and_says_why() -> None:
    sh = ps2asm.parse("ps_3_0\ndcl_texcoord0 v0\nif_gt v0.x, v0.y\nmov oC0, v0\nelse\n"
                      "mov oC0, -v0\nendif\n")
    r = sh.run(inputs={"v0": np.ones((64, 4), np.float32)}, engine="jit")
    # per-lane flow runs compiled (test_jit_flow.py); its lookups would stay on numpy
    assert r.engine == JIT_ENGINE and r.extra["numpy_steps"] == []
    # a trace and small auto runs are declined the same way (fp24 registers are compiled)
    sh2 = ps2asm.parse("ps_2_0\ndcl t0\nadd r0, t0, t0\nmov oC0, r0\n")
    uv = {"t0": np.full((64, 4), 0.25, np.float32)}
    assert sh2.run(inputs=uv, precision="fp24", engine="jit").engine == JIT_ENGINE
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


def test_partial_precision_steps_are_compiled_in_their_format() -> None:
    sh = ps2asm.parse("ps_2_0\ndcl t0\nmul r0, t0, t0\nrcp_pp r1.x, r0.x\n"
                      "mad r0, r0, r1.x, t0\nmov oC0, r0\n")
    uv = {"t0": np.resize(SPECIALS, (1024, 4)).astype(np.float32)}
    a = sh.run(inputs=uv, profile="nv40", engine="numpy")
    b = sh.run(inputs=uv, profile="nv40", engine="jit")
    assert b.engine == JIT_ENGINE
    assert b.extra["numpy_steps"] == [] and b.extra["jit_steps"] == 4
    same_bits(a, b)


def test_kernel_key_changes_with_program_format_and_version() -> None:
    base = store.kernel_key("source A", "fp32", "ieee", version="1.0")
    assert base == store.kernel_key("source A", "fp32", "ieee", version="1.0")
    assert base != store.kernel_key("source B", "fp32", "ieee", version="1.0")
    assert base != store.kernel_key("source A", "fp16", "ieee", version="1.0")
    assert base != store.kernel_key("source A", "fp32", "d3d9", version="1.0")
    assert base != store.kernel_key("source A", "fp32", "ieee", version="1.1")


def _kernel_files(cache: Path) -> dict[str, tuple[int, bytes]]:
    """Every file of the kernel cache (generated modules and the machine code beside
    them), name -> (modification time, contents)."""
    return {str(p.relative_to(cache)): (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted((cache / "jit").rglob("*")) if p.is_file()}


def _fresh_process_state(monkeypatch: pytest.MonkeyPatch) -> None:
    """Forget the kernels loaded in this process, as a new process would not have them."""
    import ps2asm.interp.jit as jit
    monkeypatch.setattr(store, "_loaded", {})
    jit._source_and_key.cache_clear()


_ADD = "ps_2_0\ndcl t0\nadd r0, t0, t0\nmov oC0, r0\n"
_UV = {"t0": np.full((64, 4), 0.5, np.float32)}


def test_the_cache_is_invalidated_when_the_program_or_version_changes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    _fresh_process_state(monkeypatch)
    one = ps2asm.parse(_ADD)
    other = ps2asm.parse("ps_2_0\ndcl t0\nsub r0, t0, t0\nmov oC0, r0\n")
    r1 = one.run(inputs=_UV, engine="jit")
    assert r1.engine == JIT_ENGINE and r1["oC0"][0, 0] == 1.0 and not r1.extra["jit_file_cached"]
    k1 = r1.extra["jit_key"]
    files = {p.name for p in (tmp_path / "jit").glob("k_*.py")}
    assert files == {f"k_{k1}.py"}
    # numba compiled it and the store keeps the machine code beside the module
    assert (tmp_path / "jit" / f"k_{k1}.kernel").is_file()
    r2 = other.run(inputs=_UV, engine="jit")     # another program: another kernel
    k2 = r2.extra["jit_key"]
    assert k2 != k1 and r2["oC0"][0, 0] == 0.0 and not r2.extra["jit_file_cached"]
    before = _kernel_files(tmp_path)
    monkeypatch.setattr(store, "ps2asm_version", lambda: "999.0")   # a new ps2asm
    r3 = one.run(inputs=_UV, engine="jit")
    k3 = r3.extra["jit_key"]
    assert k3 not in (k1, k2) and not r3.extra["jit_file_cached"]
    assert r3["oC0"][0, 0] == 1.0
    # a new module file and new machine code, the old module not reused, the old files as
    # they were (another process of the old version still finds its kernel)
    assert store._loaded[k3] is not store._loaded[k1]
    assert store._loaded[k3].function is not store._loaded[k1].function
    after = _kernel_files(tmp_path)
    assert {k: v for k, v in after.items() if k in before} == before
    added = set(after) - set(before)
    assert f"jit/k_{k3}.py" in added
    assert f"jit/k_{k3}.kernel" in added
    assert len(list((tmp_path / "jit").glob("k_*.py"))) == 3


def test_a_changed_profile_builds_another_kernel(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    _fresh_process_state(monkeypatch)
    sh = ps2asm.parse("ps_2_0\ndcl t0\nrcp r0, t0.x\nmov oC0, r0\n")
    uv = {"t0": np.zeros((64, 4), np.float32)}
    keys = {}
    for profile in ("ieee", "d3d9"):   # rcp of 0: inf against FLT_MAX
        before = _kernel_files(tmp_path)
        res = sh.run(inputs=uv, profile=profile, engine="jit")
        assert res.engine == JIT_ENGINE and not res.extra["jit_file_cached"]
        keys[profile] = res.extra["jit_key"]
        assert f"jit/k_{keys[profile]}.py" in set(_kernel_files(tmp_path)) - set(before)
        same_bits(sh.run(inputs=uv, profile=profile, engine="numpy"), res)
    assert keys["ieee"] != keys["d3d9"]
    assert store._loaded[keys["ieee"]] is not store._loaded[keys["d3d9"]]


@pytest.mark.parametrize("precision", ["fp24", "fp16", "ref"])
def test_a_changed_format_builds_another_kernel_or_is_declined(
        precision: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    _fresh_process_state(monkeypatch)
    sh = ps2asm.parse(_ADD)
    base = sh.run(inputs=_UV, engine="jit")
    assert base.engine == JIT_ENGINE
    before = _kernel_files(tmp_path)
    res = sh.run(inputs=_UV, precision=precision, engine="jit")
    check_run(sh.run(inputs=_UV, precision=precision, engine="numpy"), res)
    if res.engine == JIT_ENGINE:   # a format the JIT compiles: its own kernel, a new file
        assert res.extra["jit_key"] != base.extra["jit_key"]
        assert not res.extra["jit_file_cached"]
        assert f"jit/k_{res.extra['jit_key']}.py" in set(_kernel_files(tmp_path)) - set(before)
    else:                          # declined: nothing written, the reason names the format
        assert precision in res.extra["jit_declined"]
        assert _kernel_files(tmp_path) == before


def test_an_unchanged_kernel_is_loaded_not_rebuilt(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    _fresh_process_state(monkeypatch)
    sh = ps2asm.parse(_ADD)
    first = sh.run(inputs=_UV, engine="jit")
    before = _kernel_files(tmp_path)
    _fresh_process_state(monkeypatch)   # as a second process: the module comes from disk
    again = sh.run(inputs=_UV, engine="jit")
    assert again.extra["jit_key"] == first.extra["jit_key"] and again.extra["jit_file_cached"]
    # neither the module nor its machine code was written again: loaded, not compiled
    assert _kernel_files(tmp_path) == before
    same_bits(first, again)


def test_a_written_kernel_file_is_found_again(tmp_path: pytest.TempPathFactory,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # the kernel store itself: built and written once, then loaded from its files
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(store, "_loaded", {})
    sh = ps2asm.parse("ps_2_0\ndcl t0\nmul r0, t0, t0\nmov oC0, r0\n")
    uv = {"t0": np.full((64, 4), 3, np.float32)}
    first = sh.run(inputs=uv, engine="jit")
    assert first.engine == JIT_ENGINE and not first.extra["jit_file_cached"]
    store._loaded.clear()   # as in a new process
    again = sh.run(inputs=uv, engine="jit")
    assert again.extra["jit_file_cached"] and again["oC0"][0, 0] == 9.0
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
