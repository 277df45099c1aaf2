"""``run_glsl`` against a plain moderngl draw with readback of the same shader.

    python benchmarks/gl_runner.py [--sizes 64 256 512 1024 --repeat 7 --atlas 512]

For the hologram pixel shader (glsl330) at a few square frame sizes it prints the median
seconds of:

- ``run_glsl``: ``ps2asm.gl.run_glsl`` on the emitted module, per call everything the runner
  does (constants, the sampler's texture upload, input upload, one full-screen draw, one
  readback per attachment, the RunResult), the program coming from its cache;
- ``plain``: what a user who knows the shader would write with moderngl alone: the same
  emitted GLSL with its inputs read by ``texelFetch`` (the runner's rewrite, so both run the
  same fragment code), the program, framebuffer, input textures and atlas made once, and per
  call: write the two input textures, one full-screen draw, read oC0 back.

and their ratio.  The first call of each is left out (it compiles); the calls alternate, so
a load that comes and goes weighs on both alike.  Both run in this one process on the same
context and inputs; the two results are checked bit-identical first.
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
from ps2asm.gl import renderer, run_glsl  # noqa: E402
from ps2asm.gl.context import context  # noqa: E402
from ps2asm.gl.interface import bind  # noqa: E402
from ps2asm.gl.pixel import full_screen_vertex_shader  # noqa: E402
from ps2asm.gl.texel_inputs import rewrite  # noqa: E402
from ps2asm.glsl import emit  # noqa: E402


def _width_height(size: int | tuple[int, int]) -> tuple[int, int]:
    return (size, size) if isinstance(size, int) else (int(size[0]), int(size[1]))


def frame_inputs(size: int | tuple[int, int], seed: int = 1) -> dict[str, np.ndarray]:
    """The hologram's uv (t0) and DP (t1) for a square frame or a (width, height) one."""
    width, height = _width_height(size)
    rng = np.random.default_rng(seed)
    t0 = np.zeros((height, width, 4), np.float32)
    t0[..., :2] = rng.random((height, width, 2), dtype=np.float32)
    t1 = np.zeros((height, width, 4), np.float32)
    t1[..., 0] = rng.random((height, width), dtype=np.float32)
    return {"t0": t0, "t1": t1}


class PlainDraw:
    """The hologram drawn with moderngl alone, everything but the per-frame data made once."""

    def __init__(self, module: ps2asm.glsl.GlslModule, size: int | tuple[int, int],
                 texture: np.ndarray, n: int, blend: float) -> None:
        ctx = context()
        self.size = _width_height(size)   # (width, height)
        bindings = bind(module.source, "fragment", module.interface)
        texel = rewrite(module.source, bindings)
        self.prog = ctx.program(vertex_shader=full_screen_vertex_shader("330 core", False, False),
                                fragment_shader=texel.source)
        self.prog["ps_c"].write(np.array([[n, 0, 0, 0], [blend, 0, 0, 0]], np.float32).tobytes())
        self.atlas = ctx.texture(texture.shape[1::-1], 4, texture.tobytes())
        self.atlas.repeat_x = self.atlas.repeat_y = False
        self.atlas.use(location=0)
        self.prog["ps_s0"].value = 0
        self.inputs = []
        for unit, (reg, sampler) in enumerate(sorted(texel.samplers.items()), start=1):
            tex = ctx.texture(self.size, 4, dtype="f4")
            tex.use(location=unit)
            self.prog[sampler].value = unit
            self.inputs.append((reg, tex))
        self.colour = ctx.texture(self.size, 4, dtype="f4")
        self.fbo = ctx.framebuffer([self.colour])
        corners = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], np.float32).tobytes())
        self.vao = ctx.vertex_array(self.prog, [(corners, "2f", "ps2asm_corner")])

    def run(self, inputs: dict[str, np.ndarray]) -> np.ndarray:
        for unit, (reg, tex) in enumerate(self.inputs, start=1):
            tex.write(inputs[reg].tobytes())
            tex.use(location=unit)
        self.atlas.use(location=0)
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)
        self.vao.render(vertices=3)
        raw = self.fbo.read(components=4, dtype="f4")
        return np.frombuffer(raw, np.float32).reshape(self.size[1], self.size[0], 4)


def median_seconds(fns, repeat: int) -> list[float]:
    """The median seconds of each function, called in turn ``repeat`` times (interleaved, so
    a load that comes and goes on a shared machine weighs on each alike)."""
    for fn in fns:
        fn()  # the first call compiles and allocates
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, spent in zip(fns, times):
            start = time.perf_counter()
            fn()
            spent.append(time.perf_counter() - start)
    return [statistics.median(spent) for spent in times]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[64, 256, 512, 1024])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--atlas", type=int, default=512)
    args = parser.parse_args()
    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    module = emit(shader, "glsl330")
    image = atlas(3, args.atlas)
    texture = ps2asm.Texture(image, filter="linear", address="clamp")
    constants = {"c0": (3, 0, 0, 0), "c1": (0.5, 0, 0, 0)}
    print(f"renderer: {renderer()}")
    print(f"hologram.psh, glsl330, atlas {args.atlas}x{args.atlas} rgba8 bilinear, "
          f"median of {args.repeat}")
    print(f"{'size':>10} {'run_glsl s':>11} {'plain s':>10} {'ratio':>6}")
    for size in args.sizes:
        inputs = frame_inputs(size)
        plain = PlainDraw(module, size, image, 3, 0.5)
        ours = run_glsl(module, inputs, constants, {"s0": texture})["oC0"]
        if not np.array_equal(ours.view(np.uint32), plain.run(inputs).view(np.uint32)):
            raise SystemExit(f"{size}: run_glsl and the plain draw disagree")
        t_ours, t_plain = median_seconds(
            [lambda i=inputs: run_glsl(module, i, constants, {"s0": texture}),
             lambda p=plain, i=inputs: p.run(i)], args.repeat)
        print(f"{size:>4}x{size:<5} {t_ours:>11.5f} {t_plain:>10.5f} {t_ours / t_plain:>6.2f}")


if __name__ == "__main__":
    main()
