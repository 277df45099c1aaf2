"""Shader model 1 on the numpy engine and the JIT (jit/sm1.py), side by side.

    python benchmarks/jit_sm1.py [--lanes 2073600 --repeat 5]

One ps_1_4 shader of arithmetic only (benchmarks/sm1_fixed.py's lighting term with a
co-issued alpha added: dp3 of two _bx2 colour vectors, mul_x2, mad, lrp_sat, add_d2) and
one vs_1_1 transform (m4x4, dp3, lit-free arithmetic), over random 8-bit colours and
positions, in each SM1 register format: fx8 (ps1_min), fx8 truncating (nv2x), fx8 in
[-8, 8] (r200), fx12 (nv30), fp24 (r300), fp32 (ieee).  Per row: the median CPU seconds
(``process_time``: every thread) and wall seconds of ``--repeat`` runs on each engine, the
calls alternating, the JIT's kernel built before timing, and the ratios numpy / jit.  Each
row's JIT result is first checked bit-identical to the numpy engine's.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import ps2asm  # noqa: E402

PIXEL = """ps_1_4
def c0, 0.8, 0.7, 0.5, 0.25
def c1, 0.1, 0.1, 0.15, 0.0
dp3_sat r0, v0_bx2, v1_bx2
mul_x2 r1, r0, c0
mad r2, r1, v0, c1
lrp_sat r3, r0.w, r2, c1
add_d2 r0.rgb, r3, r1
+mad_sat r0.a, 1-v1.b, c0.a, v0_bias.a
"""
VERTEX = """vs_1_1
dcl_position v0
dcl_normal v1
m4x4 oPos, v0, c0
dp3 r0.x, v1, c4
max r0.x, r0.x, c5.x
mad oD0, r0.x, c6, c7
mul oT0.xy, v0.xy, c5.yz
"""
PIXEL_PROFILES = ("ps1_min", "nv2x", "r200", "nv30", "r300", "ieee")


def _time(run: Any, repeat: int) -> tuple[list[float], list[float]]:
    cpu, wall = [], []
    for _ in range(repeat):
        c, w = time.process_time(), time.perf_counter()
        run()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return cpu, wall


def _row(name: str, shader: ps2asm.Shader, kw: dict[str, Any], repeat: int) -> None:
    a = shader.run(**kw, engine="numpy")
    b = shader.run(**kw, engine="jit")   # builds (or loads) the kernel
    assert b.engine == "interp-jit", b.extra
    for reg in a.keys():
        x, y = a[reg], b[reg]
        same = (x.view(np.uint32) == y.view(np.uint32)) | (np.isnan(x) & np.isnan(y))
        assert same.all(), f"{name} {reg}: the engines differ"
    times: dict[str, tuple[list[float], list[float]]] = {"numpy": ([], []), "jit": ([], [])}
    for _ in range(repeat):   # alternating: a passing load weighs on both alike
        for engine in times:
            cpu, wall = _time(lambda e=engine: shader.run(**kw, engine=e), 1)
            times[engine][0].extend(cpu)
            times[engine][1].extend(wall)
    med = {e: (statistics.median(c), statistics.median(w)) for e, (c, w) in times.items()}
    print(f"| {name:18} | {b.precision:9} | {med['numpy'][0]:7.3f} | {med['jit'][0]:7.3f} | "
          f"{med['numpy'][0] / med['jit'][0]:6.2f} | {med['numpy'][1]:7.3f} | "
          f"{med['jit'][1]:7.3f} | {med['numpy'][1] / med['jit'][1]:6.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lanes", type=int, default=1920 * 1080)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(12)
    colours = {f"v{i}": rng.integers(0, 256, (args.lanes, 4)).astype(np.float32) / 255
               for i in range(2)}
    print(f"{args.lanes} lanes, median of {args.repeat} alternating runs (seconds)\n")
    print("| program            | registers | numpy CPU | jit CPU | ratio | numpy wall | "
          "jit wall | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    pixel = ps2asm.parse(PIXEL)
    for profile in PIXEL_PROFILES:
        _row(f"ps_1_4 {profile}", pixel, dict(inputs=colours, profile=profile), args.repeat)
    vertex = ps2asm.parse(VERTEX)
    pos = rng.standard_normal((args.lanes, 4)).astype(np.float32)
    consts = {f"c{i}": rng.standard_normal(4).astype(np.float32) for i in range(8)}
    _row("vs_1_1 ieee", vertex, dict(inputs={"v0": pos, "v1": colours["v1"]},
                                     constants=consts, profile="ieee"), args.repeat)


if __name__ == "__main__":
    main()
