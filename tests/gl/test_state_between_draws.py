"""Nothing of one GL draw reaches the next: the runner's pools and the context's texture
units.  Each test failed before its fix, on the leak it names.  The first is the flaky
SM1 agreement example's pattern (a ps_1_3 ``texbeml`` program whose first run disagreed
and whose replay passed): a draw's first run reads an input texture its own pool lookup
let go of, the replay finds the pool rearranged and passes.  References are exact sums and
D3D9's default for an unbound sampler, (0, 0, 0, 1)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ps2asm import Texture
from ps2asm.gl import run_glsl

pytestmark = pytest.mark.gl


def frag(source):
    return SimpleNamespace(source=source, stage="fragment", interface=None, target="hand")


def summing(count):
    """A hand-written shader: oC0 = t0 + t1 + ... (Mesa may add them in any order: the
    values are made so that every order is exact)."""
    ins = "".join(f"in vec4 ps_t{i};\n" for i in range(count))
    total = " + ".join(f"ps_t{i}" for i in range(count))
    return frag(f"#version 330 core\n{ins}out vec4 ps_oC0;\n"
                f"void main() {{ ps_oC0 = {total}; }}\n")


def lanes(rng, shape):
    """Multiples of 1/256 in [-2, 2): sums of a few dozen are exact in float32."""
    return (rng.integers(-512, 512, shape + (4,)) / 256).astype(np.float32)


def exact_sum(arrays):
    return np.sum(np.stack(arrays).astype(np.float64), axis=0).astype(np.float32)


@pytest.fixture
def empty_pools(monkeypatch):
    """The pixel runner's pools, empty for the test (so what it fills is known) and let go
    of afterwards; the process's own pools come back untouched."""
    import ps2asm.gl.pixel as pixel
    monkeypatch.setattr(pixel, "_inputs", {})
    monkeypatch.setattr(pixel, "_targets", {})
    yield pixel
    for item in [*pixel._inputs.values(), *pixel._targets.values()]:
        item.release()


def test_a_full_pool_keeps_what_the_draw_has_already_bound(gl_renderer, empty_pools):
    # One input at 2x8, then one-input draws at other widths until the pool is full, the
    # 2x8 texture oldest.  A two-input 2x8 draw then finds slot 0 in the pool and must make
    # slot 1: the pool used to let go of its oldest entry, slot 0, already bound for this
    # very draw, which then read an empty unit: t0 + t1 came out as 0 + t1 on the first
    # run and right on a second (the flaky pattern).
    pixel = empty_pools
    rng = np.random.default_rng(3)
    t = [lanes(rng, (2, 8)) for _ in range(2)]
    np.testing.assert_array_equal(run_glsl(summing(1), {"t0": t[0]})["oC0"], t[0])
    for width in range(16, 16 + 8 * (pixel._POOL_SIZE - 1), 8):
        other = lanes(rng, (2, width))
        np.testing.assert_array_equal(run_glsl(summing(1), {"t0": other})["oC0"], other)
    assert len(pixel._inputs) == pixel._POOL_SIZE
    for _ in range(2):
        got = run_glsl(summing(2), {"t0": t[0], "t1": t[1]})["oC0"]
        np.testing.assert_array_equal(got, exact_sum(t))


def test_more_inputs_than_the_pool_holds(gl_renderer, empty_pools):
    # The draw's own inputs fill the pool: the ones beyond it are made for the run and let
    # go after it, and no input of the draw is released before it.
    pixel = empty_pools
    count = pixel._POOL_SIZE + 2
    rng = np.random.default_rng(4)
    t = [lanes(rng, (4, 6)) for _ in range(count)]
    for _ in range(2):
        got = run_glsl(summing(count), {f"t{i}": a for i, a in enumerate(t)})["oC0"]
        np.testing.assert_array_equal(got, exact_sum(t))
        assert len(pixel._inputs) == pixel._POOL_SIZE


SAMPLE_2D = frag("""#version 330 core
in vec4 ps_t0;
uniform sampler2D ps_s0;
out vec4 ps_oC0;
void main() { ps_oC0 = texture(ps_s0, ps_t0.xy); }
""")

SAMPLE_CUBE = frag("""#version 330 core
in vec4 ps_t0;
uniform samplerCube ps_s0;
out vec4 ps_oC0;
void main() { ps_oC0 = texture(ps_s0, ps_t0.xyz); }
""")

UNBOUND = np.array([0, 0, 0, 1], np.float32)  # D3D9 (and an empty unit on llvmpipe)


@pytest.mark.parametrize("shader, data", [
    (SAMPLE_2D, np.full((4, 4, 4), 0.25, np.float32)),
    (SAMPLE_CUBE, np.full((6, 4, 4, 4), 0.25, np.float32)),
], ids=["2d", "cube"])
def test_a_sampler_left_unbound_reads_the_default_not_the_last_texture(gl_renderer, shader,
                                                                        data):
    # The first run binds a texture to unit 0; the second gives s0 none.  A unit keeps its
    # binding between draws, so the second run used to sample the first run's texture.
    kind = "cube" if data.ndim == 4 else "2d"
    tex = Texture(data, kind=kind, format="rgba32f")
    t0 = np.tile(np.array([0.3, 0.6, 0.9, 1.0], np.float32), (2, 2, 1))
    first = run_glsl(shader, {"t0": t0}, textures={"s0": tex})["oC0"]
    np.testing.assert_array_equal(first, np.full((2, 2, 4), 0.25, np.float32))
    for textures in ({"s0": None}, None):
        second = run_glsl(shader, {"t0": t0}, textures=textures)["oC0"]
        np.testing.assert_array_equal(second, np.broadcast_to(UNBOUND, (2, 2, 4)))


def test_a_sampler_reads_only_its_own_kind_of_texture(gl_renderer):
    # A unit has one binding per target (2D, cube, 3D): a cube map an earlier run bound to
    # unit 0 stays on its cube target when a later run binds a 2D texture there, and a
    # samplerCube given that 2D texture used to read the earlier cube map.  It must read
    # what GL gives a sampler with nothing of its kind bound: (0, 0, 0, 1).
    t0 = np.tile(np.array([0.3, 0.6, 0.9, 1.0], np.float32), (2, 2, 1))
    cube = Texture(np.full((6, 4, 4, 4), 0.25, np.float32), kind="cube", format="rgba32f")
    flat = Texture(np.full((4, 4, 4), 0.75, np.float32), format="rgba32f")
    first = run_glsl(SAMPLE_CUBE, {"t0": t0}, textures={"s0": cube})["oC0"]
    np.testing.assert_array_equal(first, np.full((2, 2, 4), 0.25, np.float32))
    second = run_glsl(SAMPLE_CUBE, {"t0": t0}, textures={"s0": flat})["oC0"]
    np.testing.assert_array_equal(second, np.broadcast_to(UNBOUND, (2, 2, 4)))


def test_a_kept_texture_whose_state_changes_keeps_nothing_of_the_old_state(gl_renderer):
    # A ps2asm Texture is uploaded once and its GL texture kept; replacing its state
    # re-applies the state.  With no mip filter D3D reads level MAXMIPLEVEL (GL's base
    # level); with one, MAXMIPLEVEL clamps the LOD from below.  The base level used to stay
    # at 1 when the state went from "no mip filter, level 1" to "point mips, level 0", so
    # the magnified lookup read level 1 instead of level 0.
    from ps2asm.interp.textures import SamplerState
    levels = [np.full((8 >> k, 8 >> k, 4), v, np.float32) for k, v in enumerate((0.1, 0.5, 0.9))]
    tex = Texture(levels[0], format="rgba32f", mipmaps=levels[1:],
                  state=SamplerState(mip_filter="none", max_mip_level=1))
    # lanes 1/64 apart in u and v: far below one texel of level 0, so the LOD is < 0
    y, x = np.mgrid[0:2, 0:2].astype(np.float32) / 64
    t0 = np.stack([x + 0.3, y + 0.3, np.zeros_like(x), np.ones_like(x)], -1)
    for state, level in ((SamplerState(mip_filter="none", max_mip_level=1), 1),
                         (SamplerState(mip_filter="point", max_mip_level=0), 0),
                         (SamplerState(mip_filter="point", max_mip_level=2), 2),
                         (SamplerState(mip_filter="none", max_mip_level=0), 0)):
        tex.state = state
        got = run_glsl(SAMPLE_2D, {"t0": t0}, textures={"s0": tex})["oC0"]
        np.testing.assert_array_equal(got, np.broadcast_to(levels[level][0, 0], got.shape),
                                      err_msg=str(state))


def test_a_program_the_cache_lets_go_takes_its_vao_with_it(gl_renderer, monkeypatch):
    # The pixel runner keeps one VAO per linked program.  The program cache releases its
    # oldest program when full; its VAO used to stay in the pool for the process (a leak
    # that grew with every program past the cache's size).
    import ps2asm.gl.context as gl_context
    import ps2asm.gl.pixel as pixel
    programs: dict = {}
    vaos: dict = {}
    monkeypatch.setattr(gl_context, "PROGRAM_CACHE_SIZE", 2)
    monkeypatch.setattr(gl_context, "_programs", programs)
    monkeypatch.setattr(pixel, "_vaos", vaos)
    rng = np.random.default_rng(5)
    t = [lanes(rng, (2, 4)) for _ in range(4)]
    released = []
    try:
        for count in range(1, 5):  # four different programs through a cache of two
            got = run_glsl(summing(count), {f"t{i}": t[i] for i in range(count)})["oC0"]
            np.testing.assert_array_equal(got, exact_sum(t[:count]))
            assert len(programs) <= 2
            kept = [prog for prog, _ in vaos.values()]
            # exactly one VAO per cached program, none for a program let go
            assert len(kept) == len(programs)
            assert all(any(p is q for q in programs.values()) for p in kept)
            released += [vao for prog, vao in vaos.values()]
        assert len(vaos) == 2
        gone = [vao for vao in released if not any(vao is v for _, v in vaos.values())]
        assert gone and all(type(vao.mglo).__name__ == "InvalidObject" for vao in gone)
    finally:
        for _, vao in vaos.values():
            vao.release()
        for prog in programs.values():
            prog.release()
