"""Peak memory (resident set) of large runs, each measured in a fresh subprocess.

    python benchmarks/memory.py [--texture 8192] [--scene 4096] [--views 9]

* texture: building a ``Texture`` from an N x N RGBA8 array with a full mip chain
  (``mipmaps=True``, linear filtering) and sampling it once; the input array itself is
  N*N*4 bytes and is included in the peak.
* scene: ``ps2asm render`` of the shipped hologram scene at N x N with that many views on the
  interpreter alone (``--no-gl``), which writes the contact sheet and the GIF.

Each line gives the peak RSS (``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss``, so the child
alone) and the peak per texel or per pixel.  ``PS2ASM_ROOT=/path/to/checkout`` measures another
version of the package (the "before" figure).

Measured (peak RSS, 24 GB machine): texture 8192 x 8192 RGBA8 with mips, 5.55 GiB (88.8 bytes
per texel) before, 0.68 GiB (10.8, of which 4 are the input array) after; scene 4096 x 4096
with 9 views and no GL, 4.50 GiB (287.8 bytes per pixel) before, 1.62 GiB (103.9) after.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(os.environ.get("PS2ASM_ROOT", Path(__file__).resolve().parent.parent))

TEXTURE = """
import numpy as np
from ps2asm.interp.textures import Texture
n = {n}
data = np.random.default_rng(0).integers(0, 256, (n, n, 4), dtype=np.uint8)
tex = Texture(data, filter="linear", mipmaps=True, mip_filter="linear")
tex.sample(np.random.default_rng(1).uniform(0, 1, (1 << 16, 2)), lod=np.full(1 << 16, 0.5))
"""


def peak_of(cmd, env) -> int:
    """Peak RSS in bytes of one child process (run from a scratch folder, so that the
    package comes from PYTHONPATH and not from the working directory)."""
    code = (f"import resource, subprocess, sys; subprocess.run({cmd!r}, check=True, "
            f"stdout=subprocess.DEVNULL); "
            f"print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    with tempfile.TemporaryDirectory() as scratch:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, cwd=scratch, check=False)
    if out.returncode:
        raise SystemExit(out.stderr)
    return int(out.stdout.split()[-1]) * 1024   # Linux reports KiB


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--texture", type=int, default=8192, help="texture size (0: skip)")
    ap.add_argument("--scene", type=int, default=4096, help="scene size (0: skip)")
    ap.add_argument("--views", type=int, default=9)
    args = ap.parse_args(argv)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    print(f"package: {ROOT}")
    if args.texture:
        n = args.texture
        peak = peak_of([sys.executable, "-c", TEXTURE.format(n=n)], env)
        print(f"texture {n}x{n} RGBA8 + mips: peak {peak / 2**30:.2f} GiB, "
              f"{peak / (n * n):.1f} bytes per texel of level 0")
    if args.scene:
        n = args.scene
        with tempfile.TemporaryDirectory() as tmp:
            text = (ROOT / "shaders" / "hologram.scene.toml").read_text()
            text = re.sub(r"(?m)^width = \d+", f"width = {n}", text)
            text = re.sub(r"(?m)^height = \d+", f"height = {n}", text)
            text = re.sub(r"(?m)^steps = \d+", f"steps = {args.views}", text)
            for name in ("hologram.vsh", "hologram.psh"):
                text = text.replace(f'"{name}"', f'"{(ROOT / "shaders" / name).as_posix()}"')
            scene = Path(tmp) / "big.scene.toml"
            scene.write_text(text)
            peak = peak_of([sys.executable, "-m", "ps2asm", "render", str(scene), "-o",
                            str(Path(tmp) / "out"), "--no-gl", "--quiet"], env)
        print(f"scene {n}x{n}, {args.views} views, no GL: peak {peak / 2**30:.2f} GiB, "
              f"{peak / (n * n):.1f} bytes per pixel")


if __name__ == "__main__":
    main()
