"""The JIT's kernel build for hologram.psh in fresh processes: cold and from the disk cache.

    python benchmarks/jit_compile.py [--repeat 3] [--root CHECKOUT]...

Each measurement is a new Python process running one small ``Shader.run(engine="jit")``
of hologram.psh (64 x 64 lanes, so the run itself is negligible):

- ``cold``: a fresh, empty ``PS2ASM_CACHE_DIR`` each time (the kernel is generated and
  compiled);
- ``cached``: the same directory again, warmed once before (the kernel is loaded);
- ``numba import``: ``import numba`` alone, which a cold build pays and (since the kernels
  are loaded without numba) a cached load does not.

It prints the median over ``--repeat`` processes of the kernel load as the run records it
(``extra["jit_load_s"]``, wall seconds), of the whole ``run`` call's wall and CPU seconds
(``time.process_time``: every thread of the process, so a loaded machine inflates it less
than wall time), and whether numba was imported.  ``--root`` runs another checkout's
ps2asm, and several ``--root`` alternate in one invocation (for a before/after figure: a
``git archive`` of the older commit unpacked somewhere).  Timings on a shared machine are
noisy: compare figures from one invocation.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_CHILD = """
import json, sys, time
sys.path.insert(0, {root!r})
import numpy as np, ps2asm
sh = ps2asm.load({shader!r})
uv = np.zeros((64, 64, 4), np.float32)
c, w = time.process_time(), time.perf_counter()
r = sh.run(inputs={{"t0": uv, "t1": uv}}, constants={{"c0": (3, 0, 0, 0)}},
           textures={{"s0": ps2asm.Texture(np.zeros((16, 16, 4), np.uint8))}}, engine="jit")
print(json.dumps({{"wall": time.perf_counter() - w, "cpu": time.process_time() - c,
                  "load": r.extra.get("jit_load_s", float("nan")), "engine": r.engine,
                  "cached": r.extra.get("jit_file_cached"), "numba": "numba" in sys.modules}}))
"""
_IMPORT = """
import json, time
c, w = time.process_time(), time.perf_counter()
import numba
print(json.dumps({"wall": time.perf_counter() - w, "cpu": time.process_time() - c}))
"""


def _child(code: str, cache: str) -> dict:
    env = dict(os.environ, PS2ASM_CACHE_DIR=cache)
    done = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--root", type=Path, action="append",
                        help="a checkout to time (repeatable; default this one)")
    args = parser.parse_args()
    roots = args.root or [ROOT]
    codes = [_CHILD.format(root=str(root), shader=str(ROOT / "shaders" / "hologram.psh"))
             for root in roots]
    rows: list[dict[str, list[dict]]] = [{"cold": [], "cached": []} for _ in roots]
    imports: list[dict] = []
    with tempfile.TemporaryDirectory() as scratch:
        for j, code in enumerate(codes):
            _child(code, str(Path(scratch) / f"warm{j}"))
        for k in range(args.repeat):   # interleaved: a load that comes and goes hits all
            for j, code in enumerate(codes):
                rows[j]["cold"].append(_child(code, str(Path(scratch) / f"cold{j}_{k}")))
                rows[j]["cached"].append(_child(code, str(Path(scratch) / f"warm{j}")))
            imports.append(_child(_IMPORT, scratch))
    print(f"hologram.psh kernel build, median of {args.repeat} fresh processes "
          f"({os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end)")
    print(f"{'':>8} {'load s':>8} {'run wall s':>11} {'run CPU s':>10}  numba imported")
    for root, table in zip(roots, rows):
        print(root)
        for name, runs in table.items():
            if not all(r["engine"] == "interp-jit" for r in runs):
                raise SystemExit(f"{root} {name}: the JIT did not run: {runs}")
            load, wall, cpu = (statistics.median(r[k] for r in runs)
                               for k in ("load", "wall", "cpu"))
            print(f"{name:>8} {load:>8.3f} {wall:>11.3f} {cpu:>10.3f}  "
                  f"{sum(r['numba'] for r in runs)} of {len(runs)}")
    wall, cpu = (statistics.median(r[k] for r in imports) for k in ("wall", "cpu"))
    print(f"import numba alone: {wall:.3f} s wall, {cpu:.3f} s CPU")


if __name__ == "__main__":
    main()
