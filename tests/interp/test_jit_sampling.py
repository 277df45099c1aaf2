"""Texture lookups and texkill in the compiled kernels (ps2asm.interp.jit.sampling).

The reference is the numpy engine's sampler (texturing.py, textures.py, checked against
float64 formulas, Wine and llvmpipe elsewhere): the compiled lookups must give its bits on
every lane (test_jit.same_bits: NaN payloads aside), with every lookup compiled
(``extra["numpy_steps"]`` empty) unless the configuration is one this engine leaves to
numpy, which the result then names.  Kernels cost seconds to build, so each program
carries four lookups (one per render target, so each lookup's every bit is seen) on four
differently configured samplers, and the lanes are many: an image of 160 x 128 lanes (two
parts on two threads, quads for the implicit LOD) whose coordinates sweep a range of
footprints (so the LOD moves through the mip chain) with NaN, inf, huge, negative and
out-of-range values sprinkled in.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_jit import SPECIALS, _hologram_run, check_run

import ps2asm
from ps2asm.interp.jit import JIT_ENGINE
from ps2asm.interp.textures import ADDRESS_MODES

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]
H, W = 128, 160
_OPS = ("texld", "texldp", "texldb")


@pytest.fixture(autouse=True)
def _cache_dir(jit_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the session's kernel cache (conftest.py): kernels built there are found again
    monkeypatch.setenv("PS2ASM_CACHE_DIR", str(jit_cache))


def _coords(seed: int, h: int = H, w: int = W) -> dict[str, np.ndarray]:
    """t0: coordinates mostly in [-0.25, 1.25] whose differences inside each 2x2 quad grow
    from 1/64 texel to hundreds of texels per pixel down the rows (so the LOD runs through
    every mip level), some lanes anywhere in [-40, 40], and the specials in rows of their
    own; t0.w is texldp's divisor; t1.w texldb's bias (also with the specials)."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    step = 2.0 ** (y / h * 16 - 11)   # per-pixel step in texture units (texels: * 16..32)
    t0 = np.zeros((h, w, 4), np.float32)
    t0[..., 0] = x / w * 1.5 - 0.25 + (x % 2) * step
    t0[..., 1] = y / h * 1.5 - 0.25 + (y % 2) * step * rng.uniform(0.3, 3)
    t0[..., 2] = (x + y) / (w + h) * 1.5 - 0.25 + (x % 2) * step * rng.uniform(0.3, 3)
    t0[..., 3] = rng.uniform(0.5, 2.0, (h, w))
    noise = rng.random((h, w)) < 0.03
    t0[noise, :3] = rng.uniform(-40, 40, (int(noise.sum()), 3))
    flat = t0.reshape(-1, 4)
    k = len(SPECIALS)
    for c in range(4):   # every special value in every component, in rows of their own
        flat[c * k:(c + 1) * k, c] = SPECIALS
        flat[w * 40 + c * k:w * 40 + (c + 1) * k] = np.roll(SPECIALS, c)[:, None]
    t1 = np.zeros((h, w, 4), np.float32)
    t1[..., 3] = rng.uniform(-3, 3, (h, w))
    t1.reshape(-1, 4)[w * 60:w * 60 + k, 3] = SPECIALS
    t1.reshape(-1, 4)[:k, 3] = SPECIALS[::-1]
    return {"t0": t0, "t1": t1}


def _texels(kind: str, fmt: str, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    shape = {"2d": (32, 16, 4), "cube": (6, 16, 16, 4), "volume": (8, 16, 32, 4)}[kind]
    if fmt == "rgba8":
        return rng.integers(0, 256, shape, dtype=np.uint8)
    data = rng.normal(0, 2, shape)
    flat = data.reshape(-1)
    specials = [0.0, -0.0, np.inf, -np.inf, np.nan, 65504.0, -1e-7, 6e-8]
    flat[rng.integers(0, flat.size, 64)] = rng.choice(specials, 64)
    return data.astype(np.float16 if fmt == "rgba16f" else np.float32)


def _program(kinds: list[str], ops: list[str]) -> str:
    lines = ["ps_2_0", "dcl t0", "dcl t1"]
    lines += [f"dcl_{kind} s{k}" for k, kind in enumerate(kinds)]
    coord = ["t0", "t0", "r6"]   # texldp: t0 / t0.w; texldb: bias t1.w
    lines += ["mov r6.xyz, t0", "mov r6.w, t1.w"]
    for k, op in enumerate(ops):
        lines.append(f"{op} r{k}, {coord[_OPS.index(op)]}, s{k}")
    lines += [f"mov oC{k}, r{k}" for k in range(len(ops))]
    return "\n".join(lines) + "\n"


def _check(textures: list[ps2asm.Texture | None], ops: list[str],
           inputs: dict[str, np.ndarray] | None = None, numpy_steps: int = 0,
           kinds: list[str] | None = None) -> tuple[ps2asm.RunResult, ps2asm.RunResult]:
    """(numpy's result, the JIT's) of the lookups ``ops`` on ``textures``, checked."""
    kinds = kinds or [t.kind for t in textures if t is not None]
    shader = ps2asm.parse(_program(kinds, ops))
    run = dict(inputs=inputs if inputs is not None else _coords(len(textures)),
               textures={f"s{k}": t for k, t in enumerate(textures)})
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE, b.extra
    assert len(b.extra["numpy_steps"]) == numpy_steps, b.extra["numpy_steps"]
    check_run(a, b)
    return a, b


def _configs() -> list[dict[str, Any]]:
    """Every kind x filter x mip setting x address mode: each mode on some axis of each
    kind (2d: (u, v) pairs, volume: (u, v, w) triples; cube maps clamp, one address)."""
    m = ADDRESS_MODES
    addresses = {"2d": [(m[0], m[1]), (m[2], m[3]), (m[4], m[0])],
                 "volume": [(m[0], m[1], m[2]), (m[3], m[4], m[0])], "cube": ["wrap"]}
    return [dict(kind=kind, filter=f, address=a, mip_filter=mip, mipmaps=True)
            for kind in ("2d", "cube", "volume") for f in ("point", "linear")
            for a in addresses[kind] for mip in ("none", "point", "linear")]


_GROUPS = [_configs()[k:k + 4] for k in range(0, len(_configs()), 4)]


@pytest.mark.parametrize("group", range(len(_GROUPS)))
def test_every_kind_filter_address_and_mip_setting_is_bit_identical(group: int) -> None:
    configs = _GROUPS[group]
    textures = [ps2asm.Texture(_texels(cfg["kind"], "rgba8", 10 * group + k),
                               border=(0.25, 0.5, 1.0, 0.75), **cfg)
                for k, cfg in enumerate(configs)]
    # the lookups rotate through texld, texldp, texldb over the configurations
    ops = [_OPS[(group * 4 + k) % 3] for k in range(len(configs))]
    a, _ = _check(textures, ops)
    for k in range(len(ops)):   # every lookup reads more than a handful of values
        assert len(np.unique(a[f"oC{k}"].reshape(-1, 4), axis=0)) > 50


def test_the_configurations_cover_every_setting() -> None:
    seen = {(c["kind"], c["filter"], c["mip_filter"], mode) for c in _configs()
            for mode in ([c["address"]] if isinstance(c["address"], str) else c["address"])}
    kinds_modes = [(k, m) for k in ("2d", "volume") for m in ADDRESS_MODES] + [("cube", "wrap")]
    assert seen == {(k, f, mip, m) for k, m in kinds_modes for f in ("point", "linear")
                    for mip in ("none", "point", "linear")}


@pytest.mark.parametrize("fmt", ["rgba16f", "rgba32f"])
def test_float_texels_with_infinities_nan_and_signed_zeros(fmt: str) -> None:
    textures = [
        ps2asm.Texture(_texels("2d", fmt, 1), filter="linear", address="border",
                       mip_filter="linear", mipmaps=True, border=(-1.5, 0.0, 2.0, 1.0)),
        ps2asm.Texture(_texels("cube", fmt, 2), kind="cube", filter="point"),
        ps2asm.Texture(_texels("volume", fmt, 3), kind="volume", filter="linear",
                       address=("mirror", "border", "clamp"), mip_filter="point",
                       mipmaps=True),
        ps2asm.Texture(_texels("2d", fmt, 4), filter="point", address="border",
                       mip_filter="point", mipmaps=True),
    ]
    a, _ = _check(textures, ["texld", "texldb", "texldp", "texld"])
    assert np.isnan(a["oC0"]).any() and np.isinf(a["oC2"]).any()   # the specials are read


def test_lod_bias_level_range_and_unbound_samplers() -> None:
    base = _texels("2d", "rgba8", 5)
    textures: list[Any] = [
        ps2asm.Texture(base, filter="linear", mip_filter="linear", mipmaps=True)
        .with_state(mip_lod_bias=1.75, max_mip_level=1),
        ps2asm.Texture(base, filter="point", mip_filter="point", mipmaps=True)
        .with_state(mip_lod_bias=-2.5, max_mip_level=2),
        ps2asm.Texture(base, filter="linear", mip_filter="linear", mipmaps=True,
                       address="mirror_once").with_state(max_mip_level=9),
        None,
    ]
    a, _ = _check(textures, ["texldb", "texld", "texldp", "texld"], kinds=["2d"] * 4)
    assert (a["oC3"] == np.array([0, 0, 0, 1], np.float32)).all()   # unbound: (0, 0, 0, 1)


@pytest.mark.parametrize("shape", [(H * W,), (37, 23), (1, 64), (64, 1)])
def test_lanes_that_are_not_an_even_image(shape: tuple[int, ...]) -> None:
    # 1-D lanes: no quads, the LOD is the bias alone; odd sizes: the last column (row)
    # pairs with its neighbour; a single row (column): its derivative is 0
    n = int(np.prod(shape))
    inputs = {k: v.reshape(-1, 4)[:n].reshape(shape + (4,)) for k, v in _coords(4).items()}
    textures = [ps2asm.Texture(_texels("2d", "rgba8", k), filter="linear", mip_filter=mip,
                               mipmaps=True, address="wrap")
                for k, mip in enumerate(("linear", "point", "linear", "point"))]
    _check(textures, ["texld", "texldb", "texldp", "texldb"], inputs=inputs)


def test_a_lookup_left_to_numpy_says_why_and_agrees() -> None:
    # point filtering with linear mips of a float texture: numpy chooses one or two levels
    # per chunk of lanes, which the per-lane kernels do not reproduce for -0 and sNaN texels
    textures = [ps2asm.Texture(_texels("2d", "rgba32f", 6), filter="point",
                               mip_filter="linear", mipmaps=True),
                ps2asm.Texture(_texels("2d", "rgba32f", 7), filter="linear",
                               mip_filter="linear", mipmaps=True)]
    _, b = _check(textures, ["texld", "texld"], numpy_steps=1)
    line, opcode, why = b.extra["numpy_steps"][0]
    assert opcode == "texld" and "point filtering with linear mips" in why


def test_texkill_is_compiled_and_kills_the_numpy_engines_lanes() -> None:
    shader = ps2asm.parse("ps_2_0\ndcl t0\ndcl t1\ndcl_2d s0\nmov r1, t1\nsub r0, t0, r1\n"
                          "texkill r0\ntexld r1, t0, s0\ntexkill t1\nmov oC0, r1\n")
    inputs = _coords(8)
    run = dict(inputs=inputs, textures={"s0": ps2asm.Texture(_texels("2d", "rgba8", 8))})
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE and b.extra["numpy_steps"] == []
    check_run(a, b)
    assert 0 < a.killed.sum() < a.killed.size


@pytest.mark.parametrize("filt", ["point", "linear"])
@pytest.mark.parametrize("blend", [0.0, 1.0])
def test_the_hologram_rows_run_wholly_compiled(filt: str, blend: float) -> None:
    shader = ps2asm.load(ROOT / "shaders" / "hologram.psh")
    run = _hologram_run(filt, blend)
    a = shader.run(**run, engine="numpy")
    b = shader.run(**run, engine="jit")
    assert b.engine == JIT_ENGINE
    assert b.extra["numpy_steps"] == [] and b.extra["jit_steps"] == 43
    check_run(a, b)
