"""Front-end speed on hologram.psh: parse, validate and GLSL emission of new text.

    python benchmarks/front_end.py [--runs 40] [--rounds 5] [--checkout PATH]
                                   [--baseline PATH] [--lanes 256]

Each step is timed alone, in one process, after a warm-up (the parser tables loaded, every
module imported); a figure is the median and the minimum over ``--runs`` runs, in CPU time
of the process (``time.process_time``: on a shared machine wall time also counts the other
processes that interrupt a run; the minimum is the steadier figure):

* ``parse``: ``ps2asm.parse(text, validate=False)`` of text the process has never seen (the
  memos of line trees, cuts and operand texts, ``ps2asm.parser.parse.forget_parsed_lines``,
  emptied before each run);
* ``validate``: ``Shader.validated()`` of the parsed program;
* ``emit glsl330``: ``ps2asm.glsl.emit`` of the validated shader;
* ``parse+validate+emit``: the three together, the front end's cost for a new shader
  (timed as one step, not summed);
* ``parse (lines seen)``: the parse again with the memos kept (a shader reloaded while
  editing), for reference;

and, for scale, one numpy-engine run of the shader on ``--lanes``² pixels at fp32.

``--checkout`` times the ps2asm of another checkout.  ``--baseline PATH`` compares two
checkouts side by side: each is timed in a subprocess of its own, the two alternating for
``--rounds`` rounds (so a change of load on the machine hits both alike), and the table
gives each step's best minimum for both and their ratio.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STEPS = ("parse", "validate", "emit glsl330", "parse+validate+emit", "parse (lines seen)")


def timed(step: Callable[[], object], runs: int) -> tuple[float, float]:
    """(median, min) CPU seconds of ``runs`` calls of ``step``: the process's own time,
    so that a run the scheduler interrupts on a shared machine does not count the others'
    work (a 20 ms Lark parse is interrupted far more often than a 1 ms one)."""
    times = []
    for _ in range(runs):
        start = time.process_time()
        step()
        times.append(time.process_time() - start)
    return statistics.median(times), min(times)


def measure(checkout: Path, runs: int) -> dict[str, tuple[float, float]]:
    """(median, min) seconds of each of ``STEPS``, with ps2asm imported from ``checkout``."""
    sys.path.insert(0, str(checkout.resolve()))
    import ps2asm
    import ps2asm.glsl
    from ps2asm.parser import parse as parse_module

    text = (ROOT / "shaders" / "hologram.psh").read_text(encoding="utf-8")
    forget = getattr(parse_module, "forget_parsed_lines", lambda: None)
    for _ in range(5):  # warm-up: tables, imports, lazily built caches
        shader = ps2asm.parse(text, validate=False)
        valid = shader.validated()
        ps2asm.glsl.emit(valid, "glsl330")

    def parse_fresh() -> object:
        forget()
        return ps2asm.parse(text, validate=False)

    def front_end() -> object:
        forget()
        return ps2asm.glsl.emit(ps2asm.parse(text, validate=False).validated(), "glsl330")

    steps: dict[str, Callable[[], object]] = {
        "parse": parse_fresh,
        "validate": shader.validated,
        "emit glsl330": lambda: ps2asm.glsl.emit(valid, "glsl330"),
        "parse+validate+emit": front_end,
        "parse (lines seen)": lambda: ps2asm.parse(text, validate=False),
    }
    return {name: timed(steps[name], runs) for name in STEPS}


def numpy_run(runs: int, side: int) -> tuple[float, float]:
    """(median, min) seconds of one numpy-engine run of hologram.psh on side² pixels."""
    import numpy as np

    import ps2asm
    from ps2asm.assets import atlas

    valid = ps2asm.parse((ROOT / "shaders" / "hologram.psh").read_text(encoding="utf-8"))
    y, x = np.mgrid[0:side, 0:side].astype(np.float32)
    uv = np.stack([(x + 0.5) / side, (y + 0.5) / side], -1).astype(np.float32)
    dp = np.random.default_rng(1).random((side, side, 1), dtype=np.float32)
    texture = ps2asm.Texture(atlas(3, 256), filter="linear", address="clamp")
    return timed(lambda: valid.run(
        inputs={"t0": uv, "t1": dp}, constants={"c0": (3, 0, 0, 0), "c1": (1, 0, 0, 0)},
        textures={"s0": texture}, precision="fp32"), runs)


def compare(checkout: Path, baseline: Path, runs: int, rounds: int) -> None:
    """The side-by-side table of ``baseline`` (before) and ``checkout`` (after)."""
    best: dict[Path, dict[str, float]] = {checkout: {}, baseline: {}}
    for _ in range(rounds):
        for tree in (baseline, checkout):
            out = subprocess.run([sys.executable, __file__, "--checkout", str(tree), "--runs",
                                  str(runs), "--json"], capture_output=True, text=True,
                                 check=True).stdout
            for name, (_median, least) in json.loads(out).items():
                best[tree][name] = min(best[tree].get(name, float("inf")), least)
    print(f"hologram.psh, CPU time: best minimum of {rounds} alternating rounds of {runs} "
          "runs (ms)")
    print(f"before: {baseline}\nafter:  {checkout}")
    print(f"{'step':<22}{'before':>9}{'after':>9}{'after/before':>14}")
    for name in STEPS:
        before, after = best[baseline][name] * 1e3, best[checkout][name] * 1e3
        print(f"{name:<22}{before:>9.2f}{after:>9.2f}{after / before:>14.3f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (--baseline)")
    ap.add_argument("--checkout", type=Path, default=ROOT,
                    help="the checkout whose ps2asm is timed (default: this one)")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="a checkout to compare with, side by side (the 'before')")
    ap.add_argument("--lanes", type=int, default=256, help="side of the numpy run, in pixels")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # compare's child
    args = ap.parse_args(argv)
    if args.baseline is not None:
        compare(args.checkout, args.baseline, args.runs, args.rounds)
        return 0
    figures = measure(args.checkout, args.runs)
    if args.json:
        print(json.dumps(figures))
        return 0
    print(f"hologram.psh, ps2asm from {args.checkout}, {args.runs} runs each")
    print(f"{'step (CPU time)':<22}{'median ms':>10}{'min ms':>9}")
    for name, (median, least) in figures.items():
        print(f"{name:<22}{median * 1e3:>10.2f}{least * 1e3:>9.2f}")
    median, least = numpy_run(max(3, args.runs // 10), args.lanes)
    label = f"numpy run {args.lanes}x{args.lanes} fp32"
    print(f"{label:<22}{median * 1e3:>10.2f}{least * 1e3:>9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
