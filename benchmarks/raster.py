"""Rasteriser throughput: triangles per second on a grid mesh of small triangles.

    python benchmarks/raster.py [--triangles 200000 --width 1024 --height 1024 --repeat 3]

The mesh is an n x n grid of quads (two triangles each) seen in perspective (w varies), with
one oT0 varying, covering the whole target, so every pixel is drawn once and most triangles
cover a few pixels: the case of a finely tessellated model.  It prints the median seconds of
``ps2asm.scene.raster.rasterize`` and the triangles and pixels per second.  To measure another
version of the package, put its checkout first: ``PS2ASM_ROOT=/path/to/checkout``.

Measured on the 2-core machine, 1024 x 1024: 100,352 triangles, 9,235 triangles/s with the
per-triangle rasteriser (10.9 s) and 246,204 triangles/s vectorised (0.41 s); 999,698
triangles vectorised in 1.6 s (620,038 triangles/s).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(os.environ.get("PS2ASM_ROOT", Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(ROOT))

from ps2asm.scene.raster import rasterize  # noqa: E402


def grid_mesh(triangles: int):
    n = max(1, round((triangles / 2) ** 0.5))
    u, v = np.meshgrid(np.linspace(-1, 1, n + 1), np.linspace(-1, 1, n + 1))
    w = 1.0 + 0.5 * (u + 1)               # perspective: w from 1 to 2 across the screen
    pos = np.stack([u * w, v * w, 0.5 * w, w], -1).reshape(-1, 4)
    idx = np.arange((n + 1) * (n + 1)).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                           np.stack([c, b, d], -1).reshape(-1, 3)])
    uv = np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size), np.ones(u.size)])
    return pos, tris, {"oT0": uv}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=200_000)
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    pos, tris, vary = grid_mesh(args.triangles)
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        frags = rasterize(pos, tris, vary, args.width, args.height)
        times.append(time.perf_counter() - t0)
    s = statistics.median(times)
    print(f"{ROOT}: {len(tris)} triangles into {args.width}x{args.height}: {s:.3f} s, "
          f"{len(tris) / s:,.0f} triangles/s, {frags.covered.sum() / s / 1e6:.2f} Mpixel/s "
          f"(median of {args.repeat})")


if __name__ == "__main__":
    main()
