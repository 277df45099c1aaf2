"""The numpy engine, the JIT engine and llvmpipe on the hologram, in one run.

    python benchmarks/jit.py [--size 1024 | --size 1920x1080] [--repeat 5 --atlas 1024]
                             [--formats fp32 fp24 fp16 ref] [--no-gl --no-build --no-memory]
    python benchmarks/jit.py --quick      # a smoke run at tiny sizes (tests/benchmarks)

For each blend x filter row (blend 0 / 1, point / bilinear) of hologram.psh (N = 3, an
atlas x atlas RGBA8 atlas, clamp addressing) and each register format it times

- ``numpy``: ``Shader.run(engine="numpy")``;
- ``jit``: ``Shader.run(engine="jit")`` (the kernel loaded once before timing).  Where the
  JIT declines a format the run is the numpy engine's, and the table says so (``numpy*``,
  with the recorded reason below it): the ratios of such a row are not the JIT's;
- ``llvmpipe``: the emitted glsl330 as a plain moderngl full-screen draw with the same DP/uv
  arrays read by ``texelFetch``, then read back (benchmarks/gl_runner.py's ``PlainDraw``).
  GL computes in fp32 only, so it is timed once per row, beside fp32;

as the median CPU seconds (every thread of the process, llvmpipe's too: ``process_time``) and
wall seconds of ``--repeat`` calls, all of a row's calls alternating so that a load that comes
and goes on a shared machine weighs on each alike.  Before timing, each format's JIT result is
checked bit-identical to the numpy engine's (NaN payloads aside where both are NaN; the
hologram makes none) and the lanes compared are tallied.  The markdown table gives the
ratios jit/llvmpipe (target <= 1.5, fp32), jit fpXX / jit fp32 (target <= 1.5) and numpy
fpXX / numpy fp32, all in CPU time.

Then, each in fresh processes:

- **compile**: the hologram's kernel built cold (an empty PS2ASM_CACHE_DIR) and loaded from
  the disk cache (a second process on that directory), median of ``--build-repeat`` pairs,
  numba's import timed apart (it is not in either figure): wall seconds of the build (the
  run's ``jit_load_s``), and the CPU seconds of that first run, build included, which a
  loaded machine inflates less;
- **memory**: one run per engine, format and ``--memory-sizes`` frame, its extra memory over
  its inputs and outputs two ways: the tracemalloc peak (numpy's buffers; numba's own
  allocations are not traced) and the resident-set high-water (VmHWM, reset through
  /proc/self/clear_refs after the inputs are made and the kernel is loaded, so it covers the
  run alone) less the RSS before the run and the result's bytes.  Target: <= 64 MiB extra,
  at any size.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import ps2asm  # noqa: E402
from ps2asm.assets import atlas  # noqa: E402

FORMATS = ("fp32", "fp24", "fp16", "ref")
ROWS = ((0.0, "point"), (0.0, "linear"), (1.0, "point"), (1.0, "linear"))
TARGET = 1.5            # jit/llvmpipe and jit fpXX / jit fp32
MEMORY_TARGET_MIB = 64
SHADER = ROOT / "shaders" / "hologram.psh"
MIB = float(1 << 20)

# a fresh process: numba's import, then the hologram's kernel for one format (cold or from the
# cache, as PS2ASM_CACHE_DIR finds it)
_BUILD_CHILD = """
import json, sys, time
t = time.perf_counter(); import numba; imp = time.perf_counter() - t
sys.path.insert(0, {root!r}); sys.path.insert(0, {bench!r})
import numpy as np, ps2asm
from gl_runner import frame_inputs
sh = ps2asm.load({shader!r})
tex = ps2asm.Texture(np.zeros((16, 16, 4), np.uint8))
t, c = time.perf_counter(), time.process_time()
r = sh.run(frame_inputs(64), {{"c0": (3, 0, 0, 0)}}, {{"s0": tex}}, precision={fmt!r},
           engine="jit")
print(json.dumps({{"import_s": imp, "run_s": time.perf_counter() - t, "engine": r.engine,
                  "run_cpu_s": time.process_time() - c,
                  "load_s": r.extra.get("jit_load_s"), "cached": r.extra.get("jit_file_cached"),
                  "declined": r.extra.get("jit_declined")}}))
"""

# a fresh process: one run's extra memory (see the module docstring)
_MEMORY_CHILD = """
import json, re, sys, tracemalloc
sys.path.insert(0, {root!r}); sys.path.insert(0, {bench!r})
if {engine!r} == "jit":
    import numba  # noqa: F401  (its import is not the run's memory)
import numpy as np, ps2asm
from ps2asm.assets import atlas
from gl_runner import frame_inputs

def status(field):
    text = open("/proc/self/status").read()
    return int(re.search(field + r":\\s+(\\d+) kB", text).group(1)) * 1024

sh = ps2asm.load({shader!r})
tex = {{"s0": ps2asm.Texture(atlas(3, {atlas}), filter="linear", address="clamp")}}
consts = {{"c0": (3, 0, 0, 0), "c1": (1.0, 0, 0, 0)}}
run = dict(precision={fmt!r}, engine={engine!r})
warm = sh.run(frame_inputs(64), consts, tex, **run)   # imports, kernel, texture levels
inputs = frame_inputs(({width}, {height}))
before = status("VmRSS")
try:
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")   # VmHWM := VmRSS: the high-water from here on is the run's
    reset = True
except OSError:
    reset = False
r = sh.run(inputs, consts, tex, **run)
hwm = status("VmHWM")
result_bytes = sum(r[k].nbytes for k in r.keys()) + r.killed.nbytes
engine = r.engine
del r
tracemalloc.start()
r = sh.run(inputs, consts, tex, **run)
peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
print(json.dumps({{"engine": engine, "warm_engine": warm.engine, "reset": reset,
                  "rss_extra": hwm - before - result_bytes,
                  "traced_extra": peak - result_bytes, "result_bytes": result_bytes,
                  "input_bytes": sum(a.nbytes for a in inputs.values())}}))
"""


def parse_size(text: str) -> tuple[int, int]:
    """'1024' -> (1024, 1024); '1920x1080' -> (1920, 1080): (width, height)."""
    parts = text.lower().split("x")
    try:
        values = [int(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N or WxH, got {text!r}") from None
    if len(values) == 1:
        values *= 2
    if len(values) != 2 or min(values) < 2 or any(v % 2 for v in values):
        raise argparse.ArgumentTypeError(f"expected N or WxH (even, >= 2), got {text!r}")
    return values[0], values[1]


def timed(fns: Sequence[Callable[[], object]], repeat: int) -> list[tuple[float, float]]:
    """(median CPU s, median wall s) of each function, called in turn ``repeat`` times after
    one call each that is not timed (allocation, first use)."""
    for fn in fns:
        fn()
    cpu: list[list[float]] = [[] for _ in fns]
    wall: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, c, w in zip(fns, cpu, wall):
            c0, w0 = time.process_time(), time.perf_counter()
            fn()
            c.append(time.process_time() - c0)
            w.append(time.perf_counter() - w0)
    return [(statistics.median(c), statistics.median(w)) for c, w in zip(cpu, wall)]


def differing_words(a: np.ndarray, b: np.ndarray) -> int:
    """Words that differ in their bits, where not both NaN (their payloads may differ:
    tests/interp/test_jit.py's same_bits)."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return a.size
    bits = np.dtype(f"u{a.dtype.itemsize}")
    return int(((a.view(bits) != b.view(bits)) & ~(np.isnan(a) & np.isnan(b))).sum())


def _fresh(code: str, env: dict[str, str]) -> dict[str, Any]:
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=False)
    if done.returncode:
        raise SystemExit(f"a measuring process failed:\n{done.stderr[-2000:]}")
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def build_times(formats: Sequence[str], repeat: int) -> dict[str, dict[str, Any]]:
    """Per format: median cold and cached kernel build seconds and numba's import seconds,
    each pair of processes on a new cache directory; or the reason the JIT declined."""
    out: dict[str, dict[str, Any]] = {}
    for fmt in formats:
        cold: list[float] = []
        cached: list[float] = []
        cold_cpu: list[float] = []     # the whole first run's CPU seconds, the build in it
        cached_cpu: list[float] = []
        imports: list[float] = []
        declined = None
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as cache:
                env = dict(os.environ, PS2ASM_CACHE_DIR=cache)
                code = _BUILD_CHILD.format(root=str(ROOT), bench=str(ROOT / "benchmarks"),
                                           shader=str(SHADER), fmt=fmt)
                first, second = _fresh(code, env), _fresh(code, env)
            if first["load_s"] is None:
                declined = first["declined"]
                break
            if first["cached"] or not second["cached"]:
                raise SystemExit(f"{fmt}: the kernel cache did not behave (cold run found a "
                                 f"file: {first['cached']}, second: {second['cached']})")
            cold.append(first["load_s"])
            cached.append(second["load_s"])
            cold_cpu.append(first["run_cpu_s"])
            cached_cpu.append(second["run_cpu_s"])
            imports += [first["import_s"], second["import_s"]]
        out[fmt] = {"declined": declined} if declined is not None else {
            "cold_s": statistics.median(cold), "cached_s": statistics.median(cached),
            "cold_cpu_s": statistics.median(cold_cpu),
            "cached_cpu_s": statistics.median(cached_cpu),
            "import_s": statistics.median(imports), "runs": len(cold)}
    return out


def memory(formats: Sequence[str], sizes: Sequence[tuple[int, int]],
           atlas_size: int) -> list[dict[str, Any]]:
    """One fresh process per engine, format and size (one cache directory for them all)."""
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, PS2ASM_CACHE_DIR=cache)
        for fmt in formats:
            for engine in ("numpy", "jit"):
                for width, height in sizes:
                    code = _MEMORY_CHILD.format(
                        root=str(ROOT), bench=str(ROOT / "benchmarks"), shader=str(SHADER),
                        fmt=fmt, engine=engine, width=width, height=height, atlas=atlas_size)
                    got = _fresh(code, env)
                    rows.append(dict(got, format=fmt, requested=engine,
                                     size=f"{width}x{height}"))
    return rows


def _cell(cpu_wall: tuple[float, float]) -> str:
    return f"{cpu_wall[0]:.4g} / {cpu_wall[1]:.4g}"


def _ratio(a: float, b: float, target: float | None = None, jit_ran: bool = True) -> str:
    """a/b, marked against the target where there is one; a row the JIT declined gets a *
    instead (its "jit" figure is the numpy engine's, so no JIT target applies)."""
    if not (b > 0 and np.isfinite(a) and np.isfinite(b)):
        return "—"
    r = a / b
    if not jit_ran:
        return f"{r:.2f}*"
    return f"{r:.2f}" + ("" if target is None else (" ✓" if r <= target else " ✗"))


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--size", type=parse_size, default=(1024, 1024),
                        help="frame size N or WxH (default 1024)")
    parser.add_argument("--repeat", type=int, default=5, help="timed calls each (median)")
    parser.add_argument("--atlas", type=int, default=1024, help="atlas size (RGBA8, square)")
    parser.add_argument("--formats", nargs="+", default=list(FORMATS), choices=FORMATS)
    parser.add_argument("--build-repeat", type=int, default=3,
                        help="cold/cached process pairs per format (median)")
    parser.add_argument("--memory-sizes", type=parse_size, nargs="+",
                        default=[(512, 512), (2048, 2048)])
    parser.add_argument("--no-gl", action="store_true", help="leave llvmpipe out")
    parser.add_argument("--no-build", action="store_true", help="leave the compile times out")
    parser.add_argument("--no-memory", action="store_true", help="leave the memory runs out")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: 64x64, atlas 64, one timed call; fp32 alone for "
                             "one build pair and the memory at 32x32 and 64x64")
    args = parser.parse_args(argv)
    if args.quick:
        args.size, args.repeat, args.atlas, args.build_repeat = (64, 64), 1, 64, 1
        args.memory_sizes = [(32, 32), (64, 64)]
    if args.repeat < 1 or args.build_repeat < 1 or args.atlas < 2:
        parser.error("--repeat and --build-repeat must be >= 1, --atlas >= 2")
    formats = list(dict.fromkeys(["fp32"] + list(args.formats)))   # fp32: the ratios' base
    measured = ["fp32"] if args.quick else formats   # the fresh-process measurements
    from gl_runner import PlainDraw, frame_inputs

    shader = ps2asm.load(SHADER)
    image = atlas(3, args.atlas)
    inputs = frame_inputs(args.size)
    width, height = args.size
    module = renderer = None
    if not args.no_gl:
        from ps2asm.gl import available
        from ps2asm.gl import renderer as gl_renderer
        ok, what = available()
        if ok:
            from ps2asm.glsl import emit
            module, renderer = emit(shader, "glsl330"), gl_renderer()
        else:
            print(f"(no llvmpipe: {what})")
    print(f"hologram.psh, {width}x{height} lanes, atlas {args.atlas}^2 RGBA8, N = 3, "
          f"median of {args.repeat}; {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
          + (f"; GL: {renderer}" if renderer else ""))
    print("CPU s / wall s per frame; ratios in CPU time; llvmpipe computes in fp32 only "
          "(its column is the fp32 row's)\n")
    print("| blend | filter | format | numpy | jit | jit ran | llvmpipe | jit/llvmpipe "
          "(≤ 1.5) | jit/numpy | jit fmt/fp32 (≤ 1.5) | numpy fmt/fp32 |")
    print("|---|---|---|---:|---:|---|---:|---:|---:|---:|---:|")
    rows: list[dict[str, Any]] = []
    declined: dict[str, str] = {}
    tally: dict[str, int] = {f: 0 for f in formats}
    for blend, filt in ROWS:
        tex = {"s0": ps2asm.Texture(image, filter=filt, address="clamp")}
        consts = {"c0": (3, 0, 0, 0), "c1": (blend, 0, 0, 0)}
        fns: list[Callable[[], object]] = []
        ran: dict[str, str] = {}
        for fmt in formats:
            a = shader.run(inputs, consts, tex, precision=fmt, engine="numpy")
            b = shader.run(inputs, consts, tex, precision=fmt, engine="jit")
            if b.engine == "interp-jit":
                bad = differing_words(a["oC0"], b["oC0"])
                if bad or not np.array_equal(a.killed, b.killed):
                    raise SystemExit(f"blend {blend} {filt} {fmt}: the JIT and numpy differ "
                                     f"in {bad} words")
                tally[fmt] += a["oC0"].shape[0] * a["oC0"].shape[1]
                ran[fmt] = "jit"
            else:
                ran[fmt] = "numpy*"
                declined[fmt] = str(b.extra.get("jit_declined", "no reason recorded"))
            fns += [lambda f=fmt, c=consts, t=tex: shader.run(inputs, c, t, precision=f,
                                                               engine="numpy"),
                    lambda f=fmt, c=consts, t=tex: shader.run(inputs, c, t, precision=f,
                                                               engine="jit")]
        if module is not None:
            plain = PlainDraw(module, args.size, image, 3, blend)
            nearest = plain.atlas.ctx.NEAREST
            linear = plain.atlas.ctx.LINEAR
            plain.atlas.filter = (linear, linear) if filt == "linear" else (nearest, nearest)
            fns.append(lambda p=plain: p.run(inputs))
        times = timed(fns, args.repeat)
        gl = times[-1] if module is not None else (float("nan"), float("nan"))
        base_np, base_jit = times[0], times[1]
        for k, fmt in enumerate(formats):
            np_t, jit_t = times[2 * k], times[2 * k + 1]
            on_jit = ran[fmt] == "jit"
            per_fp32 = _ratio(jit_t[0], base_jit[0], TARGET, on_jit and ran["fp32"] == "jit")
            row = {"blend": blend, "filter": filt, "format": fmt, "numpy": np_t,
                   "jit": jit_t, "jit_ran": ran[fmt],
                   "llvmpipe": gl if fmt == "fp32" else None}
            rows.append(row)
            print(f"| {blend:g} | {filt} | {fmt} | {_cell(np_t)} | {_cell(jit_t)} | "
                  f"{ran[fmt]} | {_cell(gl) if fmt == 'fp32' and module else '—'} | "
                  f"{_ratio(jit_t[0], gl[0], TARGET, on_jit) if fmt == 'fp32' else '—'} | "
                  f"{_ratio(jit_t[0], np_t[0], None, on_jit)} | "
                  f"{per_fp32 if fmt != 'fp32' else '—'} | "
                  f"{_ratio(np_t[0], base_np[0]) if fmt != 'fp32' else '—'} |")
    if declined:
        print()
    for fmt, why in declined.items():
        print(f"* {fmt}: the JIT declined ({why}): its jit column is the numpy engine's")
    lanes = width * height
    print("\nbit identity (jit against numpy, oC0 words): " + ", ".join(
        f"{fmt} {n // lanes} of {len(ROWS)} rows" for fmt, n in tally.items()))
    report: dict[str, Any] = {"rows": rows, "declined": declined, "identical_lanes": tally,
                              "size": args.size, "renderer": renderer}
    if not args.no_build:
        build = build_times(measured, args.build_repeat)
        report["build"] = build
        print(f"\nkernel build, fresh processes, median of {args.build_repeat} "
              f"(target: cold ≤ 3 s, cache ≤ 0.2 s; numba's import apart):\n")
        print("| format | cold s | from the cache s | numba import s | cold run CPU s | "
              "cached run CPU s |")
        print("|---|---:|---:|---:|---:|---:|")
        for fmt, b in build.items():
            if "declined" in b:
                print(f"| {fmt} | — | — | — | — | — (declined: {b['declined']}) |")
            else:
                print(f"| {fmt} | {b['cold_s']:.2f} | {b['cached_s']:.3f} | "
                      f"{b['import_s']:.2f} | {b['cold_cpu_s']:.2f} | {b['cached_cpu_s']:.3f} |")
    if not args.no_memory:
        mem = memory(measured, args.memory_sizes, args.atlas)
        report["memory"] = mem
        print(f"\nextra memory of one run over its inputs and outputs, fresh process each "
              f"(target ≤ {MEMORY_TARGET_MIB} MiB at any size):\n")
        print("| format | engine | size | tracemalloc MiB | RSS high-water MiB | "
              "inputs + result MiB |")
        print("|---|---|---|---:|---:|---:|")
        for m in mem:
            # a high-water a few pages under the start plus the result is nothing measurable
            rss = f"{max(m['rss_extra'], 0) / MIB:.1f}" if m["reset"] else "— (no clear_refs)"
            ran_on = m["requested"] if m["engine"] == "interp-jit" or m["requested"] == "numpy" \
                else "numpy*"
            print(f"| {m['format']} | {ran_on} | {m['size']} | {m['traced_extra'] / MIB:.1f} | "
                  f"{rss} | {(m['input_bytes'] + m['result_bytes']) / MIB:.1f} |")
    return report


if __name__ == "__main__":
    main()
