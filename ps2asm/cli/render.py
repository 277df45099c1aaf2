"""``ps2asm render SCENE -o DIR``: the main job."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..files import write_stdout
from ..scene.config import load_scene
from ..scene.render import check_output_folder, format_summary, render_scene


def configure_render(p: argparse.ArgumentParser) -> None:
    p.description = ("Render every view of a scene file through vs -> rasteriser "
                     "-> ps on the interpreter and on Mesa llvmpipe, and write "
                     "contact sheets, a difference image, an animated GIF and a "
                     "summary into the output folder.")
    p.add_argument("scene", metavar="SCENE")
    p.add_argument("-o", "--output", default="out", metavar="DIR")
    p.add_argument("--no-specialize", action="store_true",
                   help="run the shaders as written instead of specialised for the scene")
    p.add_argument("--no-gl", action="store_true", help="render on the interpreter only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=render_command)


def render_command(args: argparse.Namespace) -> int:
    check_output_folder(Path(args.output))
    scene = load_scene(args.scene)
    summary = render_scene(scene, args.output, specialize=not args.no_specialize,
                           use_gl=not args.no_gl, progress=not args.quiet)
    write_stdout(format_summary(summary) + "wrote " + ", ".join(summary["files"].values()) + "\n")
    return 0
