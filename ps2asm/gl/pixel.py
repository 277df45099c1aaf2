"""Pixel shaders on llvmpipe with every lane's inputs arriving exactly.

Each lane is one GL point of size 1 drawn at its pixel's centre; a point's varyings are not
interpolated, so t#/v# reach the fragment shader bit for bit.  Lanes are laid out row by
row in a grid whose width is a power of two (the pixel centres' NDC coordinates are then
exact).  Every oC# lands in its own RGBA32F attachment; oDepth in a 32-bit float depth
texture.  Discard leaves a pixel as it was cleared: the draw is made twice with two clear
depths, and a pixel that kept both is killed (a shader cannot write two different values).
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .context import context, moderngl_module, raw_gl
from .interface import Bindings
from .textures import make_texture
from .uniforms import ConstantTable, bind_samplers, upload_constants

MAX_WIDTH = 1024
MAX_ROWS = 1024
_CLEAR_DEPTHS = (0.25, 0.75)


def grid(lanes: int) -> tuple[int, int]:
    """(width, rows) of one draw: width a power of two, rows as few as fit."""
    width = 1
    while width < min(lanes, MAX_WIDTH):
        width *= 2
    rows = min(MAX_ROWS, -(-lanes // width))
    return width, max(1, rows)


def harness_vertex_shader(bindings: Bindings) -> str:
    """A vertex shader that places lane k's point and passes its inputs through unchanged."""
    version = bindings.version
    old = version.split()[0] in ("100", "110", "120")
    attr, vary = ("attribute", "varying") if old else ("in", "out")
    lines = [f"#version {version}"]
    if bindings.is_es:
        lines.append("precision highp float;")
    lines.append(f"{attr} vec2 ps2asm_position;")
    body = ["    gl_Position = vec4(ps2asm_position, 0.0, 1.0);", "    gl_PointSize = 1.0;"]
    for reg, var in sorted(bindings.inputs.items()):
        quals = var.interpolation
        prec = "highp " if bindings.is_es else ""
        lines.append(f"{attr} vec4 ps2asm_in_{reg};")
        layout = f"layout(location = {var.location}) " if var.location is not None else ""
        lines.append(f"{layout}{quals + ' ' if quals else ''}{vary} {prec}{var.type} {var.name};")
        swz = {1: ".x", 2: ".xy", 3: ".xyz"}.get(var.components, "")
        body.append(f"    {var.name} = ps2asm_in_{reg}{swz};")
    return "\n".join(lines + ["void main() {"] + body + ["}", ""])


def run_pixel(source: str, bindings: Bindings, inputs: dict[str, np.ndarray], lanes: int,
              table: ConstantTable, textures: Mapping[str, Any] | None
              ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Outputs (register -> (lanes, 4) float32) and the killed mask (lanes,)."""
    ctx = context()
    mgl = moderngl_module()
    colour_regs = sorted(r for r in bindings.outputs if r.startswith("oC"))
    attachments = max((int(r[2:]) for r in colour_regs), default=0) + 1
    frag_outputs = {bindings.outputs[r]: int(r[2:]) for r in colour_regs
                    if not bindings.outputs[r].startswith("gl_")
                    and bindings.output_vars[r].location is None}
    prog = ctx.program(vertex_shader=harness_vertex_shader(bindings), fragment_shader=source,
                       fragment_outputs=frag_outputs or None)
    upload_constants(prog, bindings, table)
    keep = bind_samplers(prog, bindings, textures, make_texture)
    may_kill = "discard" in source
    width, rows = grid(lanes)
    per_draw = width * rows
    outputs = {r: np.empty((lanes, 4), np.float32) for r in bindings.outputs}
    killed = np.zeros(lanes, dtype=bool)
    colour = [ctx.texture((width, rows), 4, dtype="f4") for _ in range(attachments)]
    placeholder = ctx.depth_texture((width, rows))  # replaced by a 32-bit float one
    fbo = ctx.framebuffer(colour, depth_attachment=placeholder)
    depth_name = raw_gl().float_depth_texture(fbo, (width, rows))
    try:
        fbo.use()
        ctx.viewport = (0, 0, width, rows)
        ctx.enable(mgl.DEPTH_TEST | mgl.PROGRAM_POINT_SIZE)
        ctx.depth_func = "1"  # always: the depth buffer only records who wrote
        for start in range(0, lanes, per_draw):
            n = min(per_draw, lanes - start)
            k = np.arange(n)
            pos = np.stack([((k % width) + 0.5) * (2.0 / width) - 1.0,
                            ((k // width) + 0.5) * (2.0 / rows) - 1.0], axis=1)
            buffers = [(ctx.buffer(pos.astype(np.float32).tobytes()), "2f", "ps2asm_position")]
            for reg in sorted(bindings.inputs):
                name = f"ps2asm_in_{reg}"
                if name in prog:
                    buffers.append((ctx.buffer(np.ascontiguousarray(
                        inputs[reg][start:start + n], dtype=np.float32).tobytes()), "4f", name))
            vao = ctx.vertex_array(prog, buffers)
            depths = []
            for clear in (_CLEAR_DEPTHS if may_kill else _CLEAR_DEPTHS[:1]):
                fbo.clear(0.0, 0.0, 0.0, 0.0, depth=clear)
                vao.render(mgl.POINTS, vertices=n)
                depths.append(_read(fbo, -1, 1)[:n, 0])
            for reg in bindings.outputs:
                if reg == "oDepth":
                    outputs[reg][start:start + n] = 0.0
                    outputs[reg][start:start + n, 0] = depths[-1]
                else:
                    outputs[reg][start:start + n] = _read(fbo, int(reg[2:]), 4)[:n]
            if may_kill:
                killed[start:start + n] = ((depths[0] == _CLEAR_DEPTHS[0])
                                           & (depths[1] == _CLEAR_DEPTHS[1]))
            vao.release()
            for b, _, _ in buffers:
                b.release()
    finally:
        raw_gl().delete_texture(depth_name)
        fbo.release()
        for t in colour + keep + [placeholder]:
            t.release()
        prog.release()
        ctx.disable(mgl.DEPTH_TEST)
    return outputs, killed


def _read(fbo, attachment: int, components: int) -> np.ndarray:
    raw = fbo.read(attachment=attachment, components=components, dtype="f4")
    return np.frombuffer(raw, dtype=np.float32).reshape(-1, components)  # row 0 is the bottom
