"""``ps2asm run``: run a shader on the interpreter over input buffers.

With no ``-i`` inputs it runs on an embedded default: for the hologram contract (t0 = uv,
t1.x = DP, c0.x = N, s0 = atlas) a built-in 3x3 atlas and a DP sweep through the nine frames,
laid out as a 3x3 grid of panels; for other pixel shaders a uv grid over 256x256 lanes.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..diagnostics import UsageError
from ..files import check_output_path, open_output, output_path
from ..files.reading import load_array as read_input
from ..shader import load

PANEL = 192  # pixels per side of one panel of the default sweep
DEFAULT_GRID = 256  # lanes per side of the default run of other shaders


def configure_run(p) -> None:
    p.description = ("Run a shader over input buffers on the SIMD interpreter and "
                     "write its outputs (.npz, .npy, or .png for image-shaped "
                     "colour outputs). With no -i inputs, runs on an embedded "
                     "default (the hologram sweep for hologram-like shaders).")
    p.add_argument("shader", metavar="SHADER")
    p.add_argument("-i", "--input", action="append", default=[], metavar="NAME=FILE",
                   help="input register from a .npy file (NAME=FILE.npy), or every array of a "
                        ".npz whose keys are register names (FILE.npz)")
    p.add_argument("-c", "--constant", action="append", default=[], metavar="cN=x,y,z,w",
                   help="a constant register (c#, i#, b#): up to four numbers, or true/false")
    p.add_argument("-t", "--texture", action="append", default=[],
                   metavar="sN=FILE[:filter[:address]]",
                   help="a sampler's texture: IMAGE.png, FILE.npy or builtin:atlas3x3; filter "
                        "point|linear, address wrap|clamp|mirror|border")
    p.add_argument("--precision", choices=["fp32", "fp24", "fp16", "ref"], default=None)
    p.add_argument("--profile", default=None, help="hardware profile (ieee, d3d9, r300, nv30, ...)")
    p.add_argument("--target-format", choices=["rgba8", "rgba16f", "rgba32f"], default=None)
    p.add_argument("-o", "--output", default=None, metavar="OUT",
                   help="OUT.npz (all outputs), OUT.npy (oC0 or oPos) or OUT.png")
    p.add_argument("--trace", default=None, metavar="X,Y",
                   help="print the per-instruction trace of one lane (x,y for image inputs, or "
                        "a flat lane index)")
    p.add_argument("--compare", default=None, metavar="ENGINE",
                   help="also run ENGINE (e.g. ref) and print the error and the run times")
    p.set_defaults(func=run_command)


def parse_constant(text: str):
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise UsageError("-c", f"expected cN=x,y,z,w, got {text!r}")
    parts = [v.strip() for v in value.split(",") if v.strip()]
    if not 1 <= len(parts) <= 4:
        raise UsageError(f"-c {name}", "give one to four values")
    if name[0].lower() == "b":
        if len(parts) != 1 or parts[0].lower() not in ("true", "false", "1", "0"):
            raise UsageError(f"-c {name}", "a boolean constant is true or false")
        return name, parts[0].lower() in ("true", "1")
    try:
        nums = [int(v) if name[0].lower() == "i" else float(v) for v in parts]
    except ValueError:
        raise UsageError(f"-c {name}", f"not a number in {value!r}") from None
    return name, tuple(nums)


def load_array(path: str, what: str):
    """A .npy array, a .npz's arrays by name, or an image (see ``ps2asm.files.reading``)."""
    return read_input(path, what)


def parse_texture(text: str):
    from ..assets import builtin_texture
    from ..interp.textures import Texture
    name, sep, spec = text.partition("=")
    if not sep:
        raise UsageError("-t", f"expected sN=FILE[:filter[:address]], got {text!r}")
    if spec.startswith("builtin:"):
        head, *opts = spec[len("builtin:"):].split(":")
        data = builtin_texture(head)
    else:
        head, *opts = spec.split(":")
        data = load_array(head, f"-t {name}")
    kw = {}
    if len(opts) > 0 and opts[0]:
        kw["filter"] = opts[0]
    if len(opts) > 1 and opts[1]:
        kw["address"] = opts[1]
    return name.strip(), Texture(data, **kw)


def hologram_like(shader) -> bool:
    info = shader.info
    names = {str(r) for r in info.inputs}
    return shader.profile.is_pixel and {"t0", "t1"} <= names and 0 in info.samplers


def default_run_arguments(shader):
    """Inputs, constants and textures of the embedded default (see the module docstring)."""
    import numpy as np

    from ..assets import atlas
    from ..interp.textures import Texture
    if hologram_like(shader):
        n = 3
        size = PANEL * n
        y, x = np.mgrid[0:size, 0:size].astype(np.float64)
        u = (x % PANEL + 0.5) / PANEL
        v = (y % PANEL + 0.5) / PANEL
        panel = (y // PANEL) * n + (x // PANEL)
        dp = (panel + 0.5) / (n * n)  # the middle of frame k's DP interval
        inputs = {"t0": np.stack([u, v], -1).astype(np.float32),
                  "t1": dp[..., None].astype(np.float32)}
        constants = {"c0": (float(n), 0, 0, 0), "c1": (0.0, 0, 0, 0)}
        textures = {"s0": Texture(atlas(n, 768), filter="linear", address="clamp")}
        return inputs, constants, textures
    size = DEFAULT_GRID
    y, x = np.mgrid[0:size, 0:size].astype(np.float32)
    uv = np.stack([(x + 0.5) / size, (y + 0.5) / size, np.zeros_like(x), np.ones_like(x)], -1)
    inputs = {str(r): uv for r in shader.info.inputs}
    textures = {f"s{i}": Texture(atlas(3, 256)) for i in shader.info.samplers}
    return inputs, {}, textures


def gather_inputs(args, shader):
    inputs, constants, textures = {}, {}, {}
    for item in args.input:
        if "=" in item:
            name, _, path = item.partition("=")
            arr = load_array(path, f"-i {name}")
            if isinstance(arr, dict):
                raise UsageError(f"-i {name}", "NAME=FILE takes a .npy file; pass a .npz alone")
            inputs[name.strip()] = arr
        else:
            arrs = load_array(item, "-i")
            if not isinstance(arrs, dict):
                raise UsageError("-i", f"{item}: a .npy input needs a register name (t0=FILE.npy)")
            inputs.update(arrs)
    for item in args.constant:
        name, value = parse_constant(item)
        constants[name] = value
    for item in args.texture:
        name, tex = parse_texture(item)
        textures[name] = tex
    if not inputs:
        d_inputs, d_constants, d_textures = default_run_arguments(shader)
        inputs = d_inputs
        constants = {**d_constants, **constants}
        textures = {**d_textures, **textures}
    return inputs, constants, textures


def parse_trace(text: str | None):
    if text is None:
        return None
    try:
        parts = [int(p) for p in text.split(",")]
    except ValueError:
        raise UsageError("--trace", f"expected X,Y or a lane index, got {text!r}") from None
    if len(parts) == 1:
        return parts[0]
    if len(parts) == 2:
        return tuple(parts)
    raise UsageError("--trace", f"expected X,Y or a lane index, got {text!r}")


OUTPUT_SUFFIXES = (".npz", ".npy", ".png")
PNG_BAND_ROWS = 256  # rows converted at a time: float64 temporaries stay ~64 MB at 8192 wide


def output_key(result) -> str:
    return "oC0" if "oC0" in result else ("oPos" if "oPos" in result else next(iter(result.keys())))


def check_output_argument(path: Path) -> None:
    """Everything about ``-o`` that can be checked before the run."""
    if path.suffix.lower() not in OUTPUT_SUFFIXES:
        raise UsageError("-o", f"unsupported output type {path.suffix!r} (use .npz, .npy or .png)")
    check_output_path(path)


def png_pixels(arr, killed):
    """RGBA8 of float colours (clamped, NaN -> 0, killed lanes 0), converted in row bands so
    the float64 temporaries stay small whatever the image size."""
    import numpy as np
    img = np.empty(arr.shape[:2] + (4,), np.uint8)
    channels = min(arr.shape[2], 4)
    for top in range(0, arr.shape[0], PNG_BAND_ROWS):
        rows = slice(top, top + PNG_BAND_ROWS)
        band = np.array(arr[rows, :, :channels], np.float64)
        np.nan_to_num(band, copy=False, nan=0.0)
        np.clip(band, 0.0, 1.0, out=band)
        band *= 255.0
        band += 0.5
        img[rows, :, :channels] = band.astype(np.uint8)
        if channels < 4:
            img[rows, :, channels:] = 255 if channels == 3 else 0
    img[killed] = 0
    return img


def write_outputs(result, path: Path) -> None:
    import numpy as np
    suffix = path.suffix.lower()
    if suffix == ".npz":
        with open_output(path) as fh:
            np.savez(fh, killed=result.killed, **result.outputs)
        return
    key = output_key(result)
    if suffix == ".npy":
        with open_output(path) as fh:
            np.save(fh, result[key])
        return
    if suffix == ".png":
        arr = result[key]
        if arr.ndim != 3:
            raise UsageError("-o", f"{key} has shape {arr.shape}: a PNG needs image-shaped "
                                   "(H, W) inputs; write .npz or .npy instead")
        from PIL import Image
        img = png_pixels(arr, result.killed)
        with output_path(path) as target:
            Image.fromarray(img, "RGBA").save(target, format="PNG")
        return
    raise UsageError("-o", f"unsupported output type {path.suffix!r} (use .npz, .npy or .png)")


def run_command(args) -> int:
    import time
    # every argument is checked before the run, so a bad one never follows a written -o
    if args.output:
        check_output_argument(Path(args.output))
    trace = parse_trace(args.trace)
    if args.compare:
        from ..analysis.engines import engine_by_name
        try:
            engine_by_name(str(args.compare), gl=False)  # the name only: no GL start-up
        except UsageError as exc:
            raise UsageError("--compare", str(exc).partition(": ")[2]) from None
    shader = load(args.shader)
    inputs, constants, textures = gather_inputs(args, shader)
    t0 = time.perf_counter()
    # a shader that reads no input still runs over the default grid of lanes
    shape = None if args.input or inputs else (DEFAULT_GRID, DEFAULT_GRID)
    result = shader.run(inputs=inputs, constants=constants, textures=textures,
                        precision=args.precision, profile=args.profile,
                        trace=trace, target_format=args.target_format,
                        shape=shape)
    elapsed = time.perf_counter() - t0
    out = Path(args.output) if args.output else Path("out") / f"{Path(args.shader).stem}.png"
    if args.output is None and result[output_key(result)].ndim != 3:
        out = out.with_suffix(".npz")
    write_outputs(result, out)
    lanes = int(result.killed.size)
    print(f"{shader.filename}: {lanes} lanes in {elapsed * 1e3:.1f} ms "
          f"({result.precision}, profile {result.profile}); wrote {out}")
    if result.trace:
        from ..interp.trace import format_trace
        print(format_trace(result.trace))
    if args.compare:
        from ..analysis.accuracy import compare_one
        print(compare_one(shader, inputs, constants, textures, args, result, elapsed,
                          against=args.compare))
    sys.stdout.flush()
    return 0
