"""The compiled engine's kernel store and loop layout (ps2asm.interp.jit.store, codegen).

A kernel is built once (numba) and its machine code written to the cache; a later process
links that object with llvmlite and calls it through ctypes, without importing numba.
These tests check the store's behaviour from outside (fresh processes, the files on disk,
damaged files) and, where the generated layout has paths of its own (stages around libm
calls, several parts of a tile on threads, temps read after a segment), that the results
are the numpy engine's bit for bit (test_jit.same_bits).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_jit import SPECIALS, same_bits

import ps2asm
from ps2asm.interp.jit import JIT_ENGINE, store

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]
PROGRAM = "ps_2_0\ndcl t0\nmul r0, t0, c0\nadd r1, r0, t0\nmov oC0, r1\n"


@pytest.fixture()
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(store, "_loaded", {})   # nothing loaded in this process yet
    return tmp_path / "jit"


def _run(program: str = PROGRAM, lanes: int = 256) -> ps2asm.RunResult:
    t0 = np.resize(SPECIALS, (lanes, 4)).astype(np.float32)
    return ps2asm.parse(program).run(inputs={"t0": t0}, constants={"c0": (2, -3, 0.5, 7)},
                                     engine="jit")


def _numpy(program: str = PROGRAM, lanes: int = 256) -> ps2asm.RunResult:
    t0 = np.resize(SPECIALS, (lanes, 4)).astype(np.float32)
    return ps2asm.parse(program).run(inputs={"t0": t0}, constants={"c0": (2, -3, 0.5, 7)},
                                     engine="numpy")


_CHILD = """
import json, sys
sys.path.insert(0, {root!r})
import numpy as np, ps2asm
sh = ps2asm.parse({program!r})
r = sh.run(inputs={{"t0": np.full((64, 4), 3, np.float32)}}, constants={{"c0": (2, 2, 2, 2)}},
           engine="jit")
print(json.dumps({{"engine": r.engine, "cached": r.extra.get("jit_file_cached"),
                  "value": float(r["oC0"][0, 0]), "numba": "numba" in sys.modules}}))
"""


def _fresh_process(cache_dir: Path) -> dict:
    env = dict(os.environ, PS2ASM_CACHE_DIR=str(cache_dir))
    done = subprocess.run([sys.executable, "-c", _CHILD.format(root=str(ROOT), program=PROGRAM)],
                          env=env, check=True, capture_output=True, text=True, timeout=300)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _listing(folder: Path) -> dict[str, tuple[int, int]]:
    return {p.name: (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.iterdir()}


def test_a_cached_kernel_loads_in_a_new_process_without_numba_or_new_files(
        tmp_path: Path) -> None:
    cold = _fresh_process(tmp_path)
    assert cold == {"engine": JIT_ENGINE, "cached": False, "value": 9.0, "numba": True}
    before = _listing(tmp_path / "jit")
    assert sorted(Path(n).suffix for n in before) == [".kernel", ".py"]
    warm = _fresh_process(tmp_path)
    # loaded from the object file: nothing compiled, numba never imported, nothing written
    assert warm == {"engine": JIT_ENGINE, "cached": True, "value": 9.0, "numba": False}
    assert _listing(tmp_path / "jit") == before


@pytest.mark.parametrize("damage", ["truncated", "flipped", "garbage", "empty", "header"])
def test_a_damaged_kernel_file_is_built_again(cache: Path, damage: str) -> None:
    key = _run().extra["jit_key"]
    path = store.object_path(key)
    good = path.read_bytes()
    if damage == "truncated":        # a write cut short (by a crash, a full disk)
        path.write_bytes(good[: len(good) // 2])
    elif damage == "flipped":        # one bit of machine code changed
        bad = bytearray(good)
        bad[-100] ^= 0x10
        path.write_bytes(bytes(bad))
    elif damage == "garbage":
        path.write_bytes(b"\x7fELF not a kernel at all")
    elif damage == "empty":
        path.write_bytes(b"")
    else:                            # a header naming a symbol nothing defines
        obj, header = store.read_kernel_file(path)
        header["undefined"] = header["undefined"] + ["ps2asm_no_such_symbol"]
        path.write_bytes(good.split(b"\n")[0] + b"\n" + json.dumps(header).encode() + b"\n" + obj)
    store._loaded.clear()
    r = _run()
    assert r.engine == JIT_ENGINE and not r.extra["jit_file_cached"]
    same_bits(_numpy(), r)
    store.read_kernel_file(path)     # written again, and it checks out


def test_an_unresolvable_symbol_is_refused_before_linking(cache: Path) -> None:
    key = _run().extra["jit_key"]
    obj, header = store.read_kernel_file(store.object_path(key))
    # MCJIT would abort the whole process on it: the store refuses it first
    with pytest.raises(store.KernelFileError, match="ps2asm_no_such_symbol"):
        store._link(obj, dict(header, undefined=["ps2asm_no_such_symbol"]))


def test_a_left_over_temporary_file_is_ignored(cache: Path) -> None:
    cache.mkdir(parents=True, exist_ok=True)
    (cache / ".k_half.tmp").write_bytes(b"half a kernel")   # a writer killed mid-write
    r = _run()
    assert r.engine == JIT_ENGINE
    same_bits(_numpy(), r)


def test_kernel_arguments_are_checked_before_the_call(cache: Path) -> None:
    kernel = store._loaded[_run().extra["jit_key"]]
    n = 64
    temps = np.zeros((2, 4, n), np.float32)
    ins = np.zeros((1, 4, n), np.float32)
    consts = np.zeros((1, 4), np.float32)
    outs = np.zeros((1, 4, n), np.float32)
    block = np.zeros((kernel.slots, 1024), np.float32)
    kernel(0, 0, n, temps, ins, consts, outs, block)
    # a wrong dtype, a strided view, a short block buffer, lanes out of range, a short
    # input: errors, not writes through a bad pointer
    for args in ((temps.astype(np.float64), ins, consts, outs, block, n),
                 (temps, ins[:, :, ::2], consts, outs, block, n),
                 (temps, ins, consts, outs, block[:, :512], n),
                 (temps, ins, consts, outs, block, n + 1),
                 (temps, ins[:, :, :32], consts, outs, block, n)):
        with pytest.raises(ValueError):
            kernel(0, 0, args[-1], *args[:-1])


# values crossing the lane loops around libm calls (log, exp, pow), written again after
# one, and read by a numpy step (rcp_pp: fp16 on nv40) then by the next segment
STAGES = """ps_2_0
dcl t0
mul r0, t0, t0
log r1.x, r0.x
add r2, r0, r1.x
exp r3.y, r2.w
mad r0, r3.y, r2, r0
pow r4.z, r0.y, r1.x
rcp_pp r5.x, r0.z
add r6, r4.z, r5.x
mad r6, r6, r3.y, r0
mov oC0, r6
"""


@pytest.mark.parametrize("profile", ["ieee", "d3d9", "nv40", "r600"])
def test_values_cross_the_lane_loops_and_numpy_steps_bit_for_bit(cache: Path,
                                                                  profile: str) -> None:
    t0 = np.resize(SPECIALS, (4096, 4)).astype(np.float32)
    t0[2048:] = np.random.default_rng(3).normal(0, 4, (2048, 4)).astype(np.float32)
    sh = ps2asm.parse(STAGES)
    a = sh.run(inputs={"t0": t0}, profile=profile, engine="numpy")
    b = sh.run(inputs={"t0": t0}, profile=profile, engine="jit")
    assert b.engine == JIT_ENGINE
    same_bits(a, b)
    assert np.isfinite(a["oC0"]).sum() > 1000   # not all NaN: the comparison means something


def test_a_tile_in_several_parts_on_threads_is_bit_identical(cache: Path) -> None:
    lanes = 70_001   # several parts of 8192+ lanes, the last one ragged
    a, b = _numpy(STAGES, lanes), _run(STAGES, lanes)
    assert b.engine == JIT_ENGINE
    same_bits(a, b)


def test_sampling_array_types_become_c_arguments() -> None:
    from ps2asm.interp.jit.codegen import array_type
    assert array_type("uint8[::1]") == ("uint8", 1)
    assert array_type("float64[:, ::1]") == ("float64", 2)
    assert array_type("Array(uint32, 1, 'C', readonly=True)") == ("uint32", 1)
    assert array_type("Array(int64, 2, 'C', readonly=True)") == ("int64", 2)
