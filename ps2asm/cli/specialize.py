"""``ps2asm specialize SHADER [-c cN=x,y,z,w]... [--consume oC0.rgb] [--scene FILE]``."""
from __future__ import annotations

import argparse
from typing import Any

from ..diagnostics import UsageError
from ..files import write_stdout
from ..passes.specialize import specialize
from ..scene import load_scene
from ..shader import Shader, load


def configure_specialize(p: argparse.ArgumentParser) -> None:
    p.description = ("Fold the given constants into the shader, drop what the "
                     "consumed outputs do not need, print the specialised "
                     "assembly and a before/after table. The result computes "
                     "bit-identical consumed outputs in every precision and "
                     "profile.")
    p.add_argument("shader", metavar="SHADER")
    p.add_argument("-c", "--constant", action="append", default=[], metavar="cN=x,y,z,w",
                   help="a known constant (c#, i# or b#), repeatable")
    p.add_argument("--consume", metavar="OUTPUTS",
                   help="consumed output components, e.g. oC0.rgb or oPos,oT0.xy (default: "
                        "everything the shader writes)")
    p.add_argument("--texture", action="append", default=[], metavar="sN=unorm",
                   help="what a sampler returns: unorm (rgba8) or lo:hi; lets 0*texel fold")
    p.add_argument("--scene", metavar="FILE", help="take constants and outputs from a scene")
    p.set_defaults(func=specialize_command)


def _constant(text: str):
    name, sep, values = text.partition("=")
    if not sep or not values.strip():
        raise UsageError("-c", f"expected cN=x,y,z,w, got {text!r}")
    name = name.strip().lower()
    items = [v.strip() for v in values.split(",")]
    if name.startswith("b") and len(items) == 1:
        low = items[0].lower()
        if low in ("true", "false", "1", "0"):
            return name, low in ("true", "1")
    try:
        nums = [float(v) for v in items]
    except ValueError:
        raise UsageError("-c", f"{text!r}: values must be numbers") from None
    return name, nums


def _texture(text: str):
    name, sep, value = text.partition("=")
    if not sep:
        raise UsageError("--texture", f"expected sN=unorm or sN=lo:hi, got {text!r}")
    if ":" in value:
        lo, _, hi = value.partition(":")
        try:
            return name.strip(), (float(lo), float(hi))
        except ValueError:
            raise UsageError("--texture", f"{text!r}: lo:hi must be numbers") from None
    return name.strip(), value.strip()


def _from_scene(path: str, shader: Shader
                ) -> tuple[dict[str, Any], str | None, dict[str, str]]:
    scene = load_scene(path)
    stage = scene.pixel if shader.profile.is_pixel else scene.vertex
    constants = dict(getattr(stage, "constants", None) or {})
    consume = getattr(scene, "consume", None) if shader.profile.is_pixel else None
    # every scene texture is stored as RGBA8 (built-in atlases, PNG files): texels in [0, 1]
    textures = {name: "unorm" for name in stage.textures} if shader.profile.is_pixel else {}
    return constants, (",".join(consume) if consume else None), textures


def specialize_command(args: argparse.Namespace) -> int:
    # ShaderError and UsageError reach ps2asm.cli.main, which prints them and exits 1
    shader = load(args.shader)
    constants: dict[str, Any] = {}
    consume: str | None = None
    textures: dict[str, str] = {}
    if args.scene:
        constants, consume, textures = _from_scene(args.scene, shader)
    for text in args.constant:
        name, value = _constant(text)
        constants[name] = value
    textures.update(dict(_texture(t) for t in args.texture))
    result = specialize(shader, constants=constants or None,
                        consume=args.consume or consume, textures=textures or None)
    write_stdout(result.text() + "\n" + result.table())
    return 0
