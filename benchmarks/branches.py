"""What per-lane flow control costs in the interpreter: a uniform branch against the same
straight code, and a divergent one.

    python benchmarks/branches.py [--width 1024 --height 1024 --repeat 7 --body 16]
                                  [--engines numpy,jit]

Four ps_3_0 programs over the same (H, W) lanes, each computing the same ``--body``
arithmetic instructions on the path a lane takes:

* straight: the body alone;
* uniform: ``if_gt v0.x, c0.x`` around it with an else side of as many other instructions,
  and every lane takes the if side (c0.x below every input);
* divergent: the same program, half of the lanes on each side (a checkerboard of 8x8
  blocks): both sides run, with masked stores;
* loop: the body in ``rep i0`` (4 passes) with a ``break_ge`` that no lane takes, against
  the body written out four times.

and, for the SM2 path, the straight body as ps_2_0 (the static schedule).  Each is run
``--repeat`` times in this process on each of ``--engines`` (numpy, and the compiled engine:
jit, whose kernels are built or loaded before timing), the cases and engines taking turns in
each round; the median wall and CPU seconds per run and the ratios are printed.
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


def body(n: int, salt: int) -> str:
    """``n`` dependent mad/mul/add instructions over r0-r3 (``salt`` varies the pattern)."""
    ops = ["mad r{d}, r{a}, c1, r{b}", "mul r{d}, r{a}, c2", "add r{d}, r{a}, r{b}"]
    lines = []
    for k in range(n):
        d, a, b = (k + salt) % 4, (k + 1 + salt) % 4, (k + 3) % 4
        lines.append(ops[(k + salt) % 3].format(d=d, a=a, b=b))
    return "\n".join(lines) + "\n"


def program(model: str, code: str) -> ps2asm.Shader:
    head = f"{model}\n" + ("dcl_texcoord0 v0\n" if model == "ps_3_0" else "dcl t0\n")
    src = "v0" if model == "ps_3_0" else "t0"
    init = "".join(f"mov r{r}, {src}\n" for r in range(4))
    return ps2asm.parse(head + "def c1, 0.5, 0.25, 0.125, 1\ndef c2, 0.75, 1, 1.5, 0.5\n" +
                        init + code + "mov oC0, r0\n")


def medians(cases: list, repeat: int, engines: list[str]
            ) -> dict[tuple[str, str], tuple[float, float]]:
    """(case, engine) -> median (wall, CPU) seconds per run; the cases and engines take
    turns in each round, so that load from elsewhere on the machine falls on all alike."""
    times: dict[tuple[str, str], list[tuple[float, float]]] = {
        (name, e): [] for name, *_ in cases for e in engines}
    for _, shader, inputs, constants in cases:
        for e in engines:   # page in buffers once; build or load the kernels
            res = shader.run(inputs=inputs, constants=constants, engine=e)
            if e == "jit" and res.engine != "interp-jit":
                sys.exit(f"the JIT declined: {res.extra.get('jit_declined')}")
    for _ in range(repeat):
        for name, shader, inputs, constants in cases:
            for e in engines:
                t, c = time.perf_counter(), time.process_time()
                shader.run(inputs=inputs, constants=constants, engine=e)
                times[name, e].append((time.perf_counter() - t, time.process_time() - c))
    return {key: (statistics.median(t for t, _ in ts), statistics.median(c for _, c in ts))
            for key, ts in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--body", type=int, default=16)
    ap.add_argument("--engines", default="numpy",
                    help="comma-separated: numpy, jit (default numpy)")
    a = ap.parse_args()
    engines = a.engines.split(",")
    if not engines or any(e not in ("numpy", "jit") for e in engines):
        ap.error(f"--engines: expected numpy and/or jit, got {a.engines!r}")
    h, w = a.height, a.width
    rng = np.random.default_rng(1)
    uv = rng.uniform(0, 1, (h, w, 4)).astype(np.float32)
    checker = ((np.arange(h)[:, None] // 8 + np.arange(w)[None, :] // 8) % 2).astype(np.float32)
    split = uv.copy()
    split[..., 0] = checker  # x = 0 or 1: if_gt x, 0.5 splits the lanes in half
    n = a.body
    b, other = body(n, 0), body(n, 1)
    branch = f"if_gt v0.x, c0.x\n{b}else\n{other}endif\n"
    loop = f"rep i0\nbreak_ge v0.x, c3.x\n{b}endrep\n"
    cases = [
        ("ps_2_0 straight (static schedule)", program("ps_2_0", b), {"t0": uv}, {}),
        ("ps_3_0 straight", program("ps_3_0", b), {"v0": uv}, {}),
        ("ps_3_0 uniform if_gt/else", program("ps_3_0", branch), {"v0": uv},
         {"c0": (-10, 0, 0, 0)}),
        ("ps_3_0 divergent if_gt/else (half each)", program("ps_3_0", branch), {"v0": split},
         {"c0": (0.5, 0, 0, 0)}),
        ("ps_3_0 body x4 written out", program("ps_3_0", b * 4), {"v0": uv}, {}),
        ("ps_3_0 rep 4 + break_ge none takes", program("ps_3_0", loop), {"v0": uv},
         {"i0": (4, 0, 0, 0), "c3": (10, 0, 0, 0)}),
    ]
    print(f"{h}x{w} lanes, body of {n} instructions, median of {a.repeat} runs, "
          "wall / CPU ms")
    timed = medians(cases, a.repeat, engines)
    print(f"  {'':42s} " + " ".join(f"{e:>17s}" for e in engines) +
          ("   numpy/jit wall   CPU" if len(engines) == 2 else ""))
    for name, *_ in cases:
        cols = [timed[name, e] for e in engines]
        line = f"  {name:42s} " + " ".join(f"{t * 1e3:8.1f} {c * 1e3:8.1f}" for t, c in cols)
        if len(engines) == 2:
            (tn, cn), (tj, cj) = cols
            line += f"   {tn / tj:10.2f} {cn / cj:5.2f}"
        print(line)
    for e in engines:
        got = {name: timed[name, e][0] for name, *_ in cases}
        s2, s3 = got["ps_2_0 straight (static schedule)"], got["ps_3_0 straight"]
        uni = got["ps_3_0 uniform if_gt/else"]
        div = got["ps_3_0 divergent if_gt/else (half each)"]
        print(f"{e}, wall time:")
        print(f"  uniform branch / straight (ps_3_0):   {uni / s3:.3f}")
        print(f"  divergent branch / straight (ps_3_0): {div / s3:.3f}  (both sides, masked)")
        print(f"  ps_3_0 straight / ps_2_0 straight:    {s3 / s2:.3f}")
        rep, out = got["ps_3_0 rep 4 + break_ge none takes"], got["ps_3_0 body x4 written out"]
        print(f"  rep 4 with break / written out x4:    {rep / out:.3f}")


if __name__ == "__main__":
    main()
