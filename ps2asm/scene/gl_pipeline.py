"""A whole scene on Mesa llvmpipe: the emitted vertex and pixel GLSL drawn as triangles.

The GL counterpart of ``ps2asm.scene.pipeline.render_view_interp``, with the same size,
constants, textures, sampler states, culling and depth test (less, z/w in [0, 1]).

D3D9 conventions reproduced here:
- Pixel centres: D3D9 samples pixel (i, j) at screen (i, j), GL at (i + 0.5, j + 0.5).  The
  emitter's position fix-up adds ``posFixup.zw * w`` to clip-space xy: (+1/W, -1/H) moves
  the geometry half a pixel right and half a pixel down (GL's y points up), so GL's centres
  land where D3D9's are.  z = 2z - w maps D3D9's 0 <= z <= w clip volume onto GL's.
- Row order: no y flip in the shader (GL's window y points up, the picture is upright), so
  GL's row 0 is the bottom row; the read-back is flipped so row 0 is the top, as in the
  interpreter's image.  Keeping the picture upright keeps the on-screen winding too: D3D9's
  "cull clockwise" is GL's cull-back with counter-clockwise fronts.
- Vertex colours: SM2 saturates oD# before interpolation; GL does not, so the copies to the
  colour varyings are clamped.  ``color_interpolation = "linear"`` becomes ``noperspective``.
- Pixel inputs the vertex shader never writes read (0, 0, 0, 1), as in the interpreter.
- Shader model 3 (as ``scene.pipeline``): the emitter links vs_3_0 o# to ps_3_0 v# by
  semantic (one varying name per (usage, index)) and writes the dcl_position o# to
  gl_Position.  The components of an o# the shader never writes read as the interpreter's
  rasteriser gives them, (0, 0, 0, 1) (colours (0, 0, 0, 0)); a v# whose semantic the vertex
  shader lacks reads the same.  vFace is ``gl_FrontFacing`` with clockwise fronts (D3D9's
  front faces run clockwise on screen, and the upright picture keeps the winding).  vPos and
  dsy count rows downwards, as D3D9 does: the emitted ``gl_FragCoord.y`` (GL's rows count
  upwards) becomes ``height - 1/2 - gl_FragCoord.y`` and ``dFdy`` is negated.  Derivatives
  need 2x2 quads at even D3D9 rows: for an odd height the framebuffer has one spare row at
  its bottom, so GL's even-aligned row pairs are the interpreter's.
- oDepth: the interpreter's scene pipeline depth-tests the rasterised z/w before the pixel
  shader runs and ignores oDepth, so the GL pipeline drops the ``gl_FragDepth`` write too
  (it would also hide a pixel whose oDepth is the clear depth from the coverage read-back).

Coverage: the colour target is RGBA32F (read back exactly, then quantised like the
interpreter's render target) and the depth buffer is 32-bit float, cleared to 1.0.  A pixel
whose depth changed was rasterised and not discarded (``texkill``); every other pixel keeps
the clear colour.  (A fragment exactly on the far plane, z/w = 1, fails GL's less test but
passes the interpreter's, whose depth starts at +inf.)

Programs, buffers, textures and the framebuffer are made once per pipeline; ``render(eye)``
uploads only the vertex stage's per-view constants.
"""
from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..diagnostics import UsageError
from ..gl.context import context, moderngl_module, raw_gl, renderer
from ..gl.interface import bind
from ..gl.textures import make_texture
from ..gl.uniforms import constant_table, upload_constants
from ..glsl import emit
from ..interp import RunTextures
from ..interp.pipeline import semantic_registers
from ..interp.textures import Texture
from ..ir import RegisterFile
from ..shader import Shader
from .config import Scene
from .mesh import Mesh
from .pipeline import quantize, stage_constants

_CLEAR_DEPTH = 1.0


@dataclass
class GlViewImage:
    color: np.ndarray  # (H, W, 4) float32, quantised for the scene's target format
    covered: np.ndarray  # (H, W) bool: rasterised and not discarded
    seconds: float


def position_fixup(width: int, height: int) -> tuple[float, float, float, float]:
    """The ``posFixup`` uniform: (unused, y scale, x shift, y shift) in clip units per w."""
    return (1.0, 1.0, 1.0 / width, -1.0 / height)


# --- making the emitted GLSL link like D3D9's stages ----------------------------------------

_COLOR_COPY = re.compile(r"^(\s*)(v_d\d) = (o_D\d);", re.M)
_VARYING_DECL = (r"^((?:layout\s*\([^)]*\)\s*)?)((?:centroid\s+)?(?:in|out|varying))"
                 r"\s+vec4\s+({})\s*;")


_SM3_OUTPUT_INIT = r"^(\s*)(o_o{}) = vec4\(0\.0\);"
_FRAG_POS = "gl_FragCoord.xy - 0.5"  # the emitter's vPos: D3D9 centres on integers
_DFDY = re.compile(r"\bdFdy(Fine|Coarse)?\(")
_FRAG_DEPTH = re.compile(r"^(\s*)gl_FragDepth = [^;]*;", re.M)


def vertex_source(source: str, *, linear_colors: bool,
                  partial_outputs: Sequence[int] = ()) -> str:
    """Clamp the SM2 colour outputs to [0, 1]; ``noperspective`` colours when asked.

    ``partial_outputs``: vs_3_0 o# indices (not colours, not the position) the shader
    writes only in part; their unwritten components start at (0, 0, 0, 1), what the
    interpreter's rasteriser gives them."""
    source = _COLOR_COPY.sub(r"\1\2 = clamp(\3, 0.0, 1.0);", source)
    for index in partial_outputs:
        source = re.sub(_SM3_OUTPUT_INIT.format(index), r"\1\2 = vec4(0.0, 0.0, 0.0, 1.0);",
                        source, count=1, flags=re.M)
    if linear_colors:
        source = _noperspective(source)
    return source


def pixel_source(source: str, written: set[str], *, linear_colors: bool,
                 sm3: bool = False, height: int | None = None) -> str:
    """Inputs the vertex shader does not write become (0, 0, 0, 1) globals (ps_3_0's
    colours (0, 0, 0, 0)).  ``height`` (the framebuffer's): vPos.y and dsy count rows
    downwards from the top, as D3D9's do (see the module docstring)."""
    for name in _varyings(source):
        if name not in written:
            value = "0.0" if sm3 and re.fullmatch(r"v_d\d+", name) else "1.0"
            pattern = re.compile(_VARYING_DECL.format(re.escape(name)), re.M)
            source = pattern.sub(f"vec4 {name} = vec4(0.0, 0.0, 0.0, {value});", source)
    if linear_colors:
        source = _noperspective(source)
    # the scene's depth test is the rasterised z/w's, as on the interpreter (docstring)
    source = _FRAG_DEPTH.sub(r"\1// oDepth: not written in a scene", source)
    if height is not None:
        # gl_FragCoord.y = (GL row) + 1/2 and GL row = height - 1 - (D3D9 row): exact in float
        source = source.replace(
            _FRAG_POS, f"vec2(gl_FragCoord.x - 0.5, {height - 0.5!r} - gl_FragCoord.y)")
        source = _DFDY.sub(r"-dFdy\1(", source)  # -(a - b) = b - a exactly
    return source


def _varyings(source: str) -> list[str]:
    return [m[2] for m in re.findall(_VARYING_DECL.format(r"v_[a-z]+\d+|v_fog"), source, re.M)]


def _noperspective(source: str) -> str:
    pattern = re.compile(_VARYING_DECL.format(r"v_d\d"), re.M)
    return pattern.sub(r"\1noperspective \2 vec4 \3;", source)


class FloatTexels:
    """An RGBA8 texture's texels as float32 k/255, same levels and sampler state.

    llvmpipe filters RGBA8 textures with 8-bit weights (<= 1.8/255 from a float bilinear);
    uploaded as RGBA32F the same texels are filtered in float, as the interpreter does.
    ``GlScenePipeline(..., float_textures=True)`` uses it to tell that difference apart.
    """

    format = "rgba32f"

    def __init__(self, texture: Texture) -> None:
        self._texture = texture
        self.kind = texture.kind
        self.levels = texture.levels
        self.state = texture.state

    def level_data(self, level: int = 0) -> np.ndarray:
        return self._texture.level_data(level).astype(np.float32) / np.float32(255)


def _partial_outputs(vs: Shader) -> list[int]:
    """vs_3_0's o# indices, other than colours and the position, written only in part."""
    if vs.profile != "vs_3_0":
        return []
    assert vs.info is not None  # the scene's shaders are loaded validated
    out = []
    for (usage, index), reg in semantic_registers(vs.program.declarations,
                                                  RegisterFile.OUTPUT).items():
        mask = vs.info.outputs_written.get(reg)
        linked = usage != "color" and (usage, index) not in (("position", 0), ("psize", 0))
        if linked and mask is not None and len(mask.components) < 4:
            out.append(reg.index)
    return out


# --- the pipeline ---------------------------------------------------------------------------

class SceneStages(Protocol):
    """What the pipeline reads of a ``ps2asm.scene.render.PreparedScene`` (named by its
    shape: render imports this module)."""

    scene: Scene
    vs: Shader
    ps: Shader
    textures: RunTextures
    mesh: Mesh


class GlScenePipeline:
    """Render views of a ``PreparedScene`` on llvmpipe; ``render(eye)`` -> GlViewImage.

    ``target``: glsl450 (``precise`` everywhere: bit-exact arithmetic) or glsl330.
    ``float_textures``: upload RGBA8 textures as float texels (see FloatTexels).
    """

    def __init__(self, prepared: SceneStages, *, target: str = "glsl450",
                 float_textures: bool = False) -> None:
        if target not in ("glsl330", "glsl450"):
            raise UsageError("target", f"the scene pipeline runs glsl330 or glsl450, "
                             f"not {target!r}")
        self.prepared = prepared
        self.float_textures = bool(float_textures)
        scene = prepared.scene
        self.scene = scene
        self.target = target
        self.width, self.height = scene.width, scene.height
        # 'ref' (float64) has no GL counterpart: GL runs it in float32
        emulate = scene.precision if scene.precision in ("fp16", "fp24") else None
        vs_mod = emit(prepared.vs, target, emulate=emulate, profile=scene.profile,
                      d3d9_position_fixup=True)
        ps_mod = emit(prepared.ps, target, emulate=emulate, profile=scene.profile)
        linear = scene.color_interpolation == "linear"
        written = {o.name for o in vs_mod.interface.outputs}
        self.vertex_glsl = vertex_source(vs_mod.source, linear_colors=linear,
                                         partial_outputs=_partial_outputs(prepared.vs))
        self.pixel_glsl = pixel_source(ps_mod.source, written, linear_colors=linear,
                                       sm3=prepared.ps.profile == "ps_3_0",
                                       height=self.height + self.height % 2)
        self.vs_bindings = bind(self.vertex_glsl, "vertex", vs_mod.interface)
        self.ps_bindings = bind(self.pixel_glsl, "fragment", ps_mod.interface)
        if "oC0" not in self.ps_bindings.outputs:
            raise UsageError("pixel shader", "it writes no oC0")
        self.renderer = renderer()
        self._build()

    def _build(self) -> None:
        ctx = context()
        outputs = {self.ps_bindings.outputs["oC0"]: 0}
        self._prog = ctx.program(vertex_shader=self.vertex_glsl,
                                 fragment_shader=self.pixel_glsl, fragment_outputs=outputs)
        self._resources = []
        upload_constants(self._prog, self.ps_bindings,
                         constant_table(self.scene.pixel.constants, "fragment"))
        self._units = self._bind_samplers()
        self._textures = [tex for _, tex in self._units]
        # posFixup is a loose uniform, or a member of glsl450's vertex constant block
        self._fixup = {"posFixup": position_fixup(self.width, self.height)}
        upload_constants(self._prog, self.vs_bindings, constant_table({}, "vertex"),
                         extra=self._fixup)
        mesh = self.prepared.mesh
        n = mesh.vertex_count
        buffers = []
        for reg, var in sorted(self.vs_bindings.inputs.items()):
            if var.name not in self._prog:
                continue
            data = mesh.vertices.get(reg)
            if data is None:  # an input the mesh lacks reads (0, 0, 0, 1)
                data = np.tile(np.array([0, 0, 0, 1], np.float32), (n, 1))
            data = np.ascontiguousarray(np.asarray(data, np.float32)[:, :var.components])
            buf = ctx.buffer(data.tobytes())
            self._resources.append(buf)
            buffers.append((buf, f"{var.components}f", var.name))
        index = ctx.buffer(np.ascontiguousarray(mesh.triangles, np.int32).tobytes())
        self._resources.append(index)
        self._index_count = int(np.asarray(mesh.triangles).size)
        self._vao = ctx.vertex_array(self._prog, buffers, index_buffer=index,
                                     index_element_size=4)
        # an odd height gets a spare bottom row: GL's quads then pair the interpreter's rows
        size = (self.width, self.height + self.height % 2)
        self._colour = ctx.texture(size, 4, dtype="f4")
        self._placeholder = ctx.depth_texture(size)  # replaced by a 32-bit float one
        self._fbo = ctx.framebuffer([self._colour], depth_attachment=self._placeholder)
        self._depth = raw_gl().float_depth_texture(self._fbo, size)

    def render(self, eye: Sequence[float]) -> GlViewImage:
        t0 = time.perf_counter()
        ctx = context()
        mgl = moderngl_module()
        scene = self.scene
        w, h = self.width, self.height
        table = constant_table(stage_constants(scene, eye, w, h), "vertex")
        upload_constants(self._prog, self.vs_bindings, table, extra=self._fixup)
        # another GL user may have rebound the units: every sampler unit is emptied (one
        # the scene binds nothing to would read that user's texture), then ours are bound
        gl = raw_gl()
        for unit in self._sampler_units:
            gl.empty_unit(unit)
        for unit, tex in self._units:
            tex.use(location=unit)
        self._fbo.use()
        rows = h + h % 2  # the framebuffer's (see _build)
        ctx.viewport = (0, rows - h, w, h)
        flags = mgl.DEPTH_TEST | (mgl.CULL_FACE if scene.cull != "none" else 0)
        ctx.enable(flags)
        try:
            ctx.depth_func = "<"
            # D3D9's front faces run clockwise on screen, and GL's window keeps the on-screen
            # winding: clockwise fronts make gl_FrontFacing D3D9's vFace sign
            ctx.front_face = "cw"
            if scene.cull != "none":
                # D3D9 culls the named on-screen winding
                ctx.cull_face = "front" if scene.cull == "cw" else "back"
            self._fbo.clear(*scene.clear, depth=_CLEAR_DEPTH)
            self._vao.render(mgl.TRIANGLES, vertices=self._index_count)
            colour = np.frombuffer(self._fbo.read(attachment=0, components=4, dtype="f4"),
                                   np.float32).reshape(rows, w, 4)
            depth = np.frombuffer(self._fbo.read(attachment=-1, components=1, dtype="f4"),
                                  np.float32).reshape(rows, w)
        finally:
            ctx.disable(flags)
            ctx.front_face = "ccw"  # GL's default, for the context's other users
        colour = colour[::-1][:h].copy()  # GL's row 0 is the bottom row
        covered = depth[::-1][:h] != _CLEAR_DEPTH
        colour[~covered] = np.asarray(scene.clear, np.float32)
        return GlViewImage(quantize(colour, scene.target_format), covered,
                           time.perf_counter() - t0)

    def _bind_samplers(self) -> list[tuple[int, Any]]:
        """(texture unit, GL texture) of every s# the pixel shader samples and the scene
        binds; an unbound sampler reads (0, 0, 0, 1) on llvmpipe, as in D3D9."""
        textures = self.prepared.textures or {}
        units = []
        self._sampler_units: list[int] = []  # every unit a sampler reads, bound or not
        for unit, (index, var) in enumerate(sorted(self.ps_bindings.samplers.items())):
            if var.name not in self._prog:
                continue
            self._prog[var.name].value = unit
            self._sampler_units.append(unit)
            tex = textures.get(f"s{index}")
            if tex is not None:
                upload: Texture | FloatTexels | np.ndarray = tex
                if self.float_textures and isinstance(tex, Texture) and \
                        getattr(tex, "format", None) == "rgba8":
                    upload = FloatTexels(tex)
                units.append((unit, make_texture(upload, f"s{index}")))
        return units

    def release(self) -> None:
        """Free the GL objects (the pipeline cannot render afterwards)."""
        raw_gl().delete_texture(self._depth)
        for obj in [self._vao, self._fbo, self._colour, self._placeholder, self._prog,
                    *self._textures, *self._resources]:
            obj.release()


__all__ = ["FloatTexels", "GlScenePipeline", "GlViewImage", "pixel_source", "position_fixup",
           "vertex_source"]
