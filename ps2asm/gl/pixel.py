"""Pixel shaders on llvmpipe as one full-screen draw, every lane's inputs arriving exactly.

Lanes are the pixels of one framebuffer (the lane image):

- a lead shape ``(H, W)`` is an H-row, W-column image, lane ``(y, x)`` at window pixel
  ``(x, y)`` (GL's rows count up from the bottom, so ``gl_FragCoord.xy - 0.5`` is the lane's
  ``(x, y)`` and window quads are the lanes' 2×2 quads at even ``(y, x)``);
- a longer lead shape ``(H, W, ...)`` stacks one H×W image per index of the trailing axes,
  one above the other (quads stay inside an image when H is even; vPos counts rows of the
  whole stack);
- a 1-D lead shape (or a W beyond ``MAX_WIDTH``) fills rows of a power-of-two width, the
  last row padded.

The shader's inputs are read with ``texelFetch`` from RGBA32F textures (see
``texel_inputs``), so a single big triangle covers every lane and pixels form real quads:
derivatives, implicit LOD and mip selection are GL's own.  Every oC# lands in its own
RGBA32F attachment and oDepth in a 32-bit float depth texture, each read back once.

Kill mask: a discarded pixel keeps what it was cleared to.  The triangle lies at window
depth 0.5 and the depth buffer is cleared to 1, so a pixel still at 1 was killed: the
shader cannot move it, as its gl_FragDepth writes go to an extra RGBA32F attachment
(``texel_inputs``; a spare gl_FragData element in GLSL 1.x), which also gives oDepth back
unclamped.

vFace: the triangle is front-facing, so ``gl_FrontFacing`` is true; a vFace input that is
negative in every lane draws it with the winding flipped (a real back face), and one that
mixes signs is read per lane from a texture in place of ``gl_FrontFacing``.  A vPos input
other than the lanes' own pixel coordinates likewise replaces ``gl_FragCoord.xy``.
Image heights beyond ``MAX_ROWS`` are drawn in several bands of ``MAX_ROWS`` rows (each
band's vPos then starts again at row 0).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .context import GLObject, context, moderngl_module, on_program_release, program, raw_gl
from .interface import Bindings
from .texel_inputs import rewrite
from .textures import run_texture
from .uniforms import ConstantTable, bind_samplers, upload_constants

MAX_WIDTH = 4096
MAX_ROWS = 4096  # even, so bands keep quads whole
INPUT_UNIT = 16  # texture units from here carry the lane inputs (s0-s15 come first)
_SENTINEL_DEPTH = 1.0  # the clear depth; the triangle's pixels are at 0.5
_POOL_SIZE = 8
POOL_MAX_PIXELS = 1 << 21  # larger targets are not kept (16 bytes a pixel an attachment)

_FULL_SCREEN = {  # one triangle over the whole viewport, counter-clockwise: front-facing
    "legacy": "attribute vec2 ps2asm_corner;\n",
    "modern": "in vec2 ps2asm_corner;\n"}


def grid(lanes: int) -> tuple[int, int]:
    """(width, rows) of a 1-D lane image: width a power of two, rows as few as fit."""
    width = 1
    while width < min(lanes, MAX_WIDTH):
        width *= 2
    rows = -(-lanes // width)
    return width, max(1, rows)


@dataclass(frozen=True)
class LaneImage:
    """Where each lane sits in the framebuffer, and back."""

    lanes: int
    width: int
    rows: int
    stacked: tuple[int, int, int] | None  # (H, W, images) for 2-D+ lead shapes

    @staticmethod
    def of(lead: tuple[int, ...], lanes: int) -> LaneImage:
        if len(lead) >= 2 and 0 < lead[1] <= MAX_WIDTH and lanes:
            h, w = lead[0], lead[1]
            images = lanes // (h * w)
            return LaneImage(lanes, w, h * images, (h, w, images))
        width, rows = grid(lanes)
        return LaneImage(lanes, width, rows, None)

    def to_image(self, flat: np.ndarray) -> np.ndarray:
        """(lanes, 4) -> (rows, width, 4), row 0 at the bottom of the framebuffer."""
        if self.stacked is not None:
            h, w, n = self.stacked
            return np.ascontiguousarray(flat.reshape(h, w, n, 4).transpose(2, 0, 1, 3)
                                        .reshape(n * h, w, 4), dtype=np.float32)
        if self.lanes == self.rows * self.width:
            return np.ascontiguousarray(flat, np.float32).reshape(self.rows, self.width, 4)
        image = np.zeros((self.rows * self.width, 4), np.float32)
        image[:self.lanes] = flat
        return image.reshape(self.rows, self.width, 4)

    def to_lanes(self, image: np.ndarray) -> np.ndarray:
        """(rows, width, k) -> (lanes, k)."""
        k = image.shape[-1]
        if self.stacked is not None:
            h, w, n = self.stacked
            return image.reshape(n, h, w, k).transpose(1, 2, 0, 3).reshape(self.lanes, k)
        return image.reshape(-1, k)[:self.lanes]

    def pixel_coordinates(self) -> np.ndarray:
        """(lanes, 2): each lane's window pixel (x, y), what vPos reads by default."""
        y, x = np.mgrid[0:self.rows, 0:self.width].astype(np.float32)
        return self.to_lanes(np.stack([x, y], -1))


def full_screen_vertex_shader(version: str, legacy: bool, es: bool) -> str:
    head = f"#version {version}\n" + ("precision highp float;\n" if es else "")
    return (head + _FULL_SCREEN["legacy" if legacy else "modern"]
            + "void main() { gl_Position = vec4(ps2asm_corner, 0.0, 1.0); }\n")


@dataclass
class _Target:
    fbo: GLObject
    textures: list[GLObject]
    depth: int | None  # the raw GL name of the float depth texture

    def release(self) -> None:
        if self.depth is not None:
            raw_gl().delete_texture(self.depth)
        self.fbo.release()
        for t in self.textures:
            t.release()


# Framebuffers, input textures and triangle VAOs are kept between runs (a run of the same
# size then only uploads and reads).  A full pool lets go of the least recently used entry
# that the band being drawn does not use: letting go of one the band has already bound
# (its earlier lane inputs, say) would leave that texture unit empty for the draw.
_targets: dict[tuple[int, ...], _Target] = {}
_inputs: dict[tuple[int, ...], GLObject] = {}
_vaos: dict[int, tuple[GLObject, GLObject]] = {}  # GL program name -> (program, its VAO)
_corners: list[GLObject] = []


def _pooled(pool: dict[Any, Any], key: Any, make: Any, in_use: set[Any]) -> tuple[Any, bool]:
    """(the pool's item for ``key``, whether the pool keeps it).  ``in_use``: the keys this
    band has taken so far (``key`` joins them); none of them is let go.  An item the pool
    does not keep (too big, or every kept one in use) is the caller's to release."""
    if key[0] * key[1] > POOL_MAX_PIXELS:
        return make(), False
    item = pool.pop(key, None)  # re-inserted below: the most recently used goes last
    if item is None:
        if len(pool) >= _POOL_SIZE:
            spare = next((k for k in pool if k not in in_use), None)
            if spare is None:  # more inputs in one draw than the pool holds
                return make(), False
            pool.pop(spare).release()
        item = make()
    pool[key] = item
    in_use.add(key)
    return item, True


def _target(width: int, rows: int, attachments: int, depth: bool,
            in_use: set[Any]) -> tuple[_Target, bool]:
    def make() -> _Target:
        ctx = context()
        colour = [ctx.texture((width, rows), 4, dtype="f4") for _ in range(attachments)]
        if not depth:
            return _Target(ctx.framebuffer(colour), colour, None)
        placeholder = ctx.depth_texture((width, rows))  # replaced by a 32-bit float one
        fbo = ctx.framebuffer(colour, depth_attachment=placeholder)
        depth_name = raw_gl().float_depth_texture(fbo, (width, rows))
        return _Target(fbo, colour + [placeholder], depth_name)
    return _pooled(_targets, (width, rows, attachments, depth), make, in_use)


def _input_texture(width: int, rows: int, slot: int, in_use: set[Any]) -> tuple[GLObject, bool]:
    def make() -> GLObject:
        tex = context().texture((width, rows), 4, dtype="f4")
        tex.filter = (moderngl_module().NEAREST, moderngl_module().NEAREST)
        return tex
    return _pooled(_inputs, (width, rows, slot), make, in_use)


def _vao(prog: GLObject) -> GLObject:
    ctx = context()
    if not _corners:
        corners = np.array([-1, -1, 3, -1, -1, 3], np.float32)
        _corners.append(ctx.buffer(corners.tobytes()))
    entry = _vaos.get(prog.glo)
    if entry is None or entry[0] is not prog:  # a name GL reused after the cache let one go
        if entry is not None:
            entry[1].release()
        entry = _vaos[prog.glo] = (prog, ctx.vertex_array(
            prog, [(_corners[0], "2f", "ps2asm_corner")]))
    return entry[1]


def _forget_vao(prog: GLObject) -> None:
    """The program cache lets ``prog`` go: its VAO goes with it."""
    entry = _vaos.get(prog.glo)
    if entry is not None and entry[0] is prog:
        del _vaos[prog.glo]
        entry[1].release()


on_program_release(_forget_vao)


def run_pixel(source: str, bindings: Bindings, inputs: dict[str, np.ndarray],
              lead: tuple[int, ...], lanes: int, table: ConstantTable,
              textures: Mapping[str, Any] | None
              ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Outputs (register -> (lanes, 4) float32) and the killed mask (lanes,)."""
    ctx = context()
    mgl = moderngl_module()
    image = LaneImage.of(lead, lanes)
    colour_regs = sorted(r for r in bindings.outputs if r.startswith("oC"))
    attachments = max((int(r[2:]) for r in colour_regs), default=0) + 1
    may_kill = "discard" in source
    writes_depth = "oDepth" in bindings.outputs
    face = inputs.get("vFace")
    back = face is not None and bool((face[:, 0] < 0).all())
    per_lane_face = (face is not None and not back and bool((face[:, 0] < 0).any())
                     and "gl_FrontFacing" in source)
    position = inputs.get("vPos")
    per_lane_position = (position is not None and "gl_FragCoord" in source and not np.array_equal(
        position[:, :2], image.pixel_coordinates()))
    legacy = bindings.version.split()[0] in ("100", "110", "120")
    # oDepth goes to a colour attachment after the oC# ones, unclamped
    texel = rewrite(source, bindings, face=per_lane_face, position=per_lane_position,
                    depth_location=attachments if writes_depth else None)
    frag_outputs = {bindings.outputs[r]: int(r[2:]) for r in colour_regs
                    if not bindings.outputs[r].startswith("gl_")
                    and bindings.output_vars[r].location is None}
    if texel.depth_output is not None:
        frag_outputs[texel.depth_output] = attachments
    prog = program(full_screen_vertex_shader(bindings.version, legacy, bindings.is_es),
                   texel.source, fragment_outputs=frag_outputs or None)
    upload_constants(prog, bindings, table)
    keep = bind_samplers(prog, bindings, textures, run_texture)
    vao = _vao(prog)
    depth = may_kill  # a depth buffer only for the kill sentinel
    lane_images = {reg: image.to_image(inputs[reg]) for reg in texel.samplers}
    out_images = {r: np.empty((image.rows, image.width, 4), np.float32)
                  for r in bindings.outputs}
    killed_image = np.zeros((image.rows, image.width), dtype=bool)
    try:
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)  # whatever another GL user left: every pixel
        if depth:
            ctx.enable(mgl.DEPTH_TEST)
            ctx.depth_func = "1"  # always: the depth buffer only records who wrote what
        ctx.front_face = "cw" if back else "ccw"
        for top in range(0, image.rows, MAX_ROWS):
            rows = min(MAX_ROWS, image.rows - top)
            band_targets: set[Any] = set()
            band_inputs: set[Any] = set()
            target, kept = _target(image.width, rows, attachments + writes_depth, depth,
                                   band_targets)
            if not kept:  # goes after this run
                keep.append(target)
            for slot, (reg, sampler) in enumerate(sorted(texel.samplers.items())):
                if sampler not in prog:
                    continue
                tex, kept = _input_texture(image.width, rows, slot, band_inputs)
                if not kept:
                    keep.append(tex)
                tex.write(lane_images[reg][top:top + rows].data)
                tex.use(location=INPUT_UNIT + slot)
                prog[sampler].value = INPUT_UNIT + slot
            if "ps2asm_texel" in prog:
                prog["ps2asm_texel"].value = (1.0 / image.width, 1.0 / rows)
            if "ps2asm_one" in prog:
                prog["ps2asm_one"].value = 1.0
            target.fbo.use()
            target.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=_SENTINEL_DEPTH)
            vao.render(mgl.TRIANGLES, vertices=3)
            band = slice(top, top + rows)
            for reg in out_images:  # straight into the result's rows (a band is contiguous)
                index = attachments if reg == "oDepth" else int(reg[2:])
                target.fbo.read_into(out_images[reg][band].data, components=4,
                                     attachment=index, dtype="f4")
                if reg == "oDepth":
                    out_images[reg][band, :, 1:] = 0.0
            if may_kill:
                depths = _read(target.fbo, -1, 1, image.width, rows)[..., 0]
                killed_image[band] = depths == _SENTINEL_DEPTH
    finally:
        for t in keep:
            t.release()
        ctx.disable(mgl.DEPTH_TEST)
        ctx.front_face = "ccw"
    outputs = {reg: image.to_lanes(out) for reg, out in out_images.items()}
    return outputs, image.to_lanes(killed_image[..., None])[:, 0]


def _read(fbo: GLObject, attachment: int, components: int, width: int, rows: int) -> np.ndarray:
    raw = fbo.read(attachment=attachment, components=components, dtype="f4")
    return np.frombuffer(raw, dtype=np.float32).reshape(rows, width, components)
