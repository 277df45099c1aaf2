"""What each register format costs against fp32, on the numpy engine and on the JIT.

    python benchmarks/formats.py [--size 1024 --repeat 5 --engines numpy,jit
                                  --precisions fp32,fp24,fp16,ref --blend 1 --filter linear]

The hologram shader over size x size lanes (N = 3, a 1024^2 RGBA8 atlas), in one process.
For each engine the formats run round-robin (one run of each, then the next round), so
that drifting machine load falls on all alike; each cell is the median CPU time of
``--repeat`` runs (``time.process_time``: every thread's time, which is what a shared
machine pays) and its ratio to fp32 on the same engine.  The JIT's kernels are built and
run once before the timed rounds (compile time is benchmarks/jit.py's).  Every format's
output is checked bit for bit between the two engines when both run.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import ps2asm  # noqa: E402
from ps2asm.assets import atlas  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--engines", default="numpy,jit")
    ap.add_argument("--precisions", default="fp32,fp24,fp16,ref")
    ap.add_argument("--blend", type=float, default=1.0)
    ap.add_argument("--filter", default="linear", choices=("point", "linear"))
    args = ap.parse_args(argv)

    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    n = args.size
    rng = np.random.default_rng(1)
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    uv = np.stack([(x + 0.5) / n, (y + 0.5) / n], -1).astype(np.float32)
    dp = rng.random((n, n, 1), dtype=np.float32)
    tex = ps2asm.Texture(atlas(3, 1024), filter=args.filter, address="clamp")
    consts = {"c0": (3, 0, 0, 0), "c1": (args.blend, 0, 0, 0)}
    precisions = args.precisions.split(",")
    engines = args.engines.split(",")

    def run(engine: str, prec: str) -> ps2asm.RunResult:
        return shader.run(inputs={"t0": uv, "t1": dp}, constants=consts, textures={"s0": tex},
                          precision=prec, engine=engine)

    print(f"hologram.psh, {n}x{n} lanes, blend {args.blend}, {args.filter}; median CPU "
          f"seconds of {args.repeat} round-robin runs")
    outputs: dict[tuple[str, str], np.ndarray] = {}
    for engine in engines:
        times: dict[str, list[float]] = {p: [] for p in precisions}
        ran = {}
        for p in precisions:   # warm: kernels built and loaded, buffers allocated
            r = run(engine, p)
            ran[p] = r.engine
            outputs[engine, p] = r["oC0"]
        for _ in range(args.repeat):
            for p in precisions:
                t0 = time.process_time()
                run(engine, p)
                times[p].append(time.process_time() - t0)
        base = statistics.median(times["fp32"]) if "fp32" in times else None
        for p in precisions:
            t = statistics.median(times[p])
            ratio = f"{t / base:6.2f}x fp32" if base else ""
            print(f"  {engine:<6} {p:<10} {t:8.3f} s   {ratio}   (ran on {ran[p]})")
    if len(engines) > 1:
        for p in precisions:
            a, b = (outputs[e, p] for e in engines[:2])
            u = np.uint32 if a.dtype == np.float32 else np.uint64
            same = np.array_equal(a.view(u), b.view(u)) or bool(
                np.all((a.view(u) == b.view(u)) | (np.isnan(a) & np.isnan(b))))
            print(f"  {p}: {engines[0]} and {engines[1]} "
                  f"{'bit-identical' if same else 'DIFFER'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
