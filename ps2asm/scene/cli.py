"""``ps2asm render SCENE -o DIR``: the main job."""
from __future__ import annotations

from .config import load_scene


def add_render_parser(sub) -> None:
    p = sub.add_parser("render", help="render a scene on the interpreter and on GL",
                       description="Render every view of a scene file through vs -> rasteriser "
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


def render_command(args) -> int:
    from pathlib import Path
    from .render import check_output_folder, format_summary, render_scene
    check_output_folder(Path(args.output))
    scene = load_scene(args.scene)
    summary = render_scene(scene, args.output, specialize=not args.no_specialize,
                           use_gl=not args.no_gl, progress=not args.quiet)
    from ..files import write_stdout
    write_stdout(format_summary(summary) + "wrote " + ", ".join(summary["files"].values()) + "\n")
    return 0
