"""Start-up time of the command line: `ps2asm check shaders/hologram.psh` against `python -c pass`.

Both run as fresh processes of the same interpreter, alternately (so a load change on the
machine hits both alike), after one warm-up run of each (the parser tables are then in the
user cache, as on every run but the first; the modules' bytecode is in __pycache__, as pip
leaves an installed package, so PYTHONDONTWRITEBYTECODE is dropped).  Prints the median of
each and the ratio.

    python benchmarks/cli_startup.py [--runs 15]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# the console script pip installs beside the interpreter (what a user runs); `python -m
# ps2asm` where there is none.  Either imports ps2asm from this checkout (PYTHONPATH below).
SCRIPT = Path(sys.executable).with_name("ps2asm")
PS2ASM = [sys.executable, str(SCRIPT)] if SCRIPT.is_file() else [sys.executable, "-m", "ps2asm"]
COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "ps2asm check shaders/hologram.psh": PS2ASM + ["check", str(ROOT / "shaders" / "hologram.psh")],
}


def wall_time(argv, env) -> float:
    start = time.perf_counter()
    subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--runs", type=int, default=15, help="runs of each (at least 7)")
    runs = max(7, parser.parse_args().runs)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    times = {name: [] for name in COMMANDS}
    for argv in COMMANDS.values():
        wall_time(argv, env)  # warm-up: file cache, parser-table cache
    for _ in range(runs):
        for name, argv in COMMANDS.items():
            times[name].append(wall_time(argv, env))
    medians = {name: statistics.median(t) for name, t in times.items()}
    for name, median in medians.items():
        print(f"{name:<36} median {median * 1e3:7.1f} ms  (min {min(times[name]) * 1e3:.1f}, "
              f"{runs} runs)")
    base, check = medians.values()
    print(f"ratio {check / base:.2f}x  (ps2asm run as: {' '.join(PS2ASM[1:])})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
