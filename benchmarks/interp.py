"""Interpreter speed and memory on the hologram shader, side by side with hand-written numpy.

    python benchmarks/interp.py [--width 1920 --height 1080 --atlas 1024 --repeat 5]

For blend 0 and 1, point and bilinear filtering and each precision format it prints the median
seconds per frame, Mpixel/s and the peak of memory allocated during a run beyond its inputs
and outputs (tracemalloc, which sees numpy's buffers), and the same for the hologram's math
written directly in numpy (float32, whole-frame arrays, one pass per operation), the baseline
a user would write by hand.  All in one process, on the same inputs.

"interp P" runs the shader as written; "interp P specialised" runs what ``ps2asm render``
runs: the program specialised for the frame's constants, for oC0 and for an RGBA8 texture
(``ps2asm.passes.specialize``; with blend 0 its two zero-weight lookups fold away, which is
what the hand-written baseline leaves out too).  Both compute the same oC0 bit for bit.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import ps2asm  # noqa: E402
from ps2asm.assets import atlas  # noqa: E402
from ps2asm.passes import specialize  # noqa: E402


def hand_written(uv, dp, n, blend, texels, filt):
    """The hologram shader's math, written by hand in float32 numpy (clamp addressing)."""
    f32 = np.float32
    n = f32(n)
    inv_n = f32(1) / n
    dp = np.clip(dp, 0, 1)
    x = dp * n * n
    f = x - np.floor(x)
    k = x - f
    last = n * n - 1
    ks = np.stack([k, k - 1, k + 1])
    np.clip(ks, 0, last, out=ks)
    s = ks * inv_n
    col = s - np.floor(s)
    u = col + uv[..., 0] * inv_n
    r = dp * n + np.array([0, -1, 1], f32)[:, None, None] * inv_n
    row = r - (r - np.floor(r))
    np.clip(row, 0, n - 1, out=row)
    v = row * inv_n + uv[..., 1] * inv_n
    h, w = texels.shape
    words = texels

    def fetch(ix, iy):
        word = words[np.clip(iy, 0, h - 1), np.clip(ix, 0, w - 1)]
        return np.stack([(word >> s) & 0xFF for s in (0, 8, 16, 24)], -1).astype(f32) / f32(255)

    def sample(uu, vv):
        if filt == "point":
            return fetch(np.floor(uu * w).astype(np.int64), np.floor(vv * h).astype(np.int64))
        fx = uu * w - f32(0.5)
        fy = vv * h - f32(0.5)
        x0 = np.floor(fx)
        y0 = np.floor(fy)
        ax = (fx - x0)[..., None]
        ay = (fy - y0)[..., None]
        x0 = x0.astype(np.int64)
        y0 = y0.astype(np.int64)
        top = fetch(x0, y0) * (1 - ax) + fetch(x0 + 1, y0) * ax
        bot = fetch(x0, y0 + 1) * (1 - ax) + fetch(x0 + 1, y0 + 1) * ax
        return top * (1 - ay) + bot * ay

    wm = np.maximum((f32(0.5) - f) * blend, 0)
    wp = np.maximum((f - f32(0.5)) * blend, 0)
    wk = 1 - wm - wp
    out = sample(u[0], v[0]) * wk[..., None]
    if blend:
        out += sample(u[1], v[1]) * wm[..., None]
        out += sample(u[2], v[2]) * wp[..., None]
    return out


def measure(fn, repeat):
    """(median seconds of ``repeat`` timed runs, peak bytes of one more traced run).

    Timed runs go without tracemalloc: its hook on every allocation slows Python-heavy code
    (the interpreter) far more than whole-array numpy, which would skew the comparison."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
        del result
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    result = fn()
    top = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out_bytes = sum(a.nbytes for a in _arrays(result))
    return statistics.median(times), top - base - out_bytes


def _arrays(result):
    if isinstance(result, np.ndarray):
        return [result]
    return list(result.outputs.values()) + [result.killed]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--atlas", type=int, default=1024)
    ap.add_argument("--n", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--precisions", default="fp32,fp24,fp16,ref")
    args = ap.parse_args(argv)

    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    specialised = {}
    for blend in (0, 1):
        consts = {"c0": (args.n, 0, 0, 0), "c1": (blend, 0, 0, 0)}
        spec = specialize(shader, constants=consts, consume="oC0", textures={"s0": "unorm"})
        specialised[blend] = ps2asm.from_program(spec.program)
    rng = np.random.default_rng(1)
    h, w = args.height, args.width
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    uv = np.stack([(x + 0.5) / w, (y + 0.5) / h], -1).astype(np.float32)
    dp = rng.random((h, w, 1), dtype=np.float32)
    img = atlas(args.n, args.atlas)
    words = np.ascontiguousarray(img).view(np.uint32)[..., 0]
    mpix = h * w / 1e6
    print(f"hologram.psh, {w}x{h} lanes ({mpix:.2f} Mpixel), {args.atlas}^2 RGBA8 atlas, "
          f"N = {args.n}, median of {args.repeat} runs; memory = peak allocated beyond the "
          f"outputs")
    print(f"{'engine':<28}{'blend':>6}{'filter':>8}{'s/frame':>10}{'Mpix/s':>9}{'peak MiB':>10}"
          f"{'vs numpy':>10}")
    for blend in (0, 1):
        for filt in ("point", "linear"):
            tex = ps2asm.Texture(img, filter=filt, address="clamp")
            base_t, base_m = measure(lambda blend=blend, filt=filt: hand_written(
                uv, dp[..., 0], args.n, blend, words, filt), args.repeat)
            print(f"{'numpy by hand (fp32)':<28}{blend:>6}{filt:>8}{base_t:>10.3f}"
                  f"{mpix / base_t:>9.1f}{base_m / 2**20:>10.1f}{'1.00x':>10}")
            consts = {"c0": (args.n, 0, 0, 0), "c1": (blend, 0, 0, 0)}
            for label, sh in (("", shader), (" specialised", specialised[blend])):
                for prec in args.precisions.split(","):
                    def run(sh=sh, prec=prec, consts=consts, tex=tex):
                        return sh.run(inputs={"t0": uv, "t1": dp}, constants=consts,
                                      textures={"s0": tex}, precision=prec)
                    t, m = measure(run, args.repeat)
                    print(f"{'interp ' + prec + label:<28}{blend:>6}{filt:>8}{t:>10.3f}"
                          f"{mpix / t:>9.1f}{m / 2**20:>10.1f}{t / base_t:>9.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
