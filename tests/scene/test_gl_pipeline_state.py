"""The GL scene pipeline keeps nothing another GL user left in the context: a texture unit
an earlier draw bound stays bound (one binding per target) until something unbinds it, so
a sampler the scene binds nothing to must still read D3D9's default, (0, 0, 0, 1), as on
the interpreter.  The test failed before the fix (it read the earlier texture)."""
from __future__ import annotations

import numpy as np
import pytest
from test_pipeline import tiny_scene

from ps2asm.scene.pipeline import render_view_interp
from ps2asm.scene.render import prepare

pytestmark = pytest.mark.gl

PS_TWO_SAMPLERS = """ps_2_0
dcl t0.xy
dcl_2d s0
dcl_2d s1
texld r0, t0, s0
texld r1, t0, s1
add r0, r0, r1
mov oC0, r0
"""


def test_a_scene_sampler_left_unbound_reads_the_default_not_an_earlier_texture(gl_renderer,
                                                                               tmp_path):
    from ps2asm.gl.context import context
    from ps2asm.scene.gl_pipeline import GlScenePipeline
    scene = tiny_scene(tmp_path, PS_TWO_SAMPLERS)
    prepared = prepare(scene)
    assert not prepared.textures  # neither sampler is bound by the scene
    pipeline = GlScenePipeline(prepared)
    ctx = context()
    # another GL user (the runner, a test) leaves 2D and cube textures on every unit
    stale = [ctx.texture((2, 2), 4, np.full((2, 2, 4), 0.25, np.float32).tobytes(),
                         dtype="f4")]
    stale.append(ctx.texture_cube((2, 2), 4, np.full((6, 2, 2, 4), 0.5, np.float32).tobytes(),
                                  dtype="f4"))
    try:
        for unit in range(4):
            for tex in stale:
                tex.use(location=unit)
        got = pipeline.render(scene.camera.eye)
    finally:
        for tex in stale:
            tex.release()
        pipeline.release()
    want = render_view_interp(scene, prepared.vs, prepared.ps, prepared.mesh, scene.camera.eye,
                              {"s0": None, "s1": None})
    assert got.covered.sum() > 0
    # (0, 0, 0, 1) + (0, 0, 0, 1) on every covered pixel, exact in any render target
    np.testing.assert_array_equal(got.color[got.covered],
                                  np.broadcast_to(np.float32([0, 0, 0, 1]),
                                                  (int(got.covered.sum()), 4)))
    np.testing.assert_array_equal(got.color, want.color)
