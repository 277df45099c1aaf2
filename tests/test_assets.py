"""The built-in atlases: layout, distinct frames, labels, background hues."""
from __future__ import annotations

import colorsys

import numpy as np
import pytest

from ps2asm import UsageError
from ps2asm.assets import LABEL_REGION, atlas, builtin_texture, frame_box


def cell(img, k, n):
    x0, y0, x1, y1 = frame_box(k, n, img.shape[0])
    return img[y0:y1, x0:x1]


def hue_of_mean(region) -> float:
    r, g, b = region[..., :3].reshape(-1, 3).astype(np.float64).mean(axis=0) / 255
    return colorsys.rgb_to_hsv(r, g, b)[0]


def hue_distance(a, b):
    d = abs(a - b) % 1.0
    return min(d, 1.0 - d)


@pytest.mark.parametrize("n, size", [(3, 1024), (4, 1024), (2, 256), (5, 300)])
def test_shape_dtype_and_opaque(n, size):
    img = atlas(n, size)
    assert img.shape == (size, size, 4) and img.dtype == np.uint8
    assert (img[..., 3] == 255).all()


def test_cells_tile_the_image():
    boxes = [frame_box(k, 5, 300) for k in range(25)]
    cover = np.zeros((300, 300), int)
    for x0, y0, x1, y1 in boxes:
        cover[y0:y1, x0:x1] += 1
    assert (cover == 1).all()
    assert frame_box(7, 5, 300) == (120, 60, 180, 120)  # column 2, row 1 (row 0 = top)


@pytest.mark.parametrize("n", [3, 4])
def test_frames_are_distinct(n):
    img = atlas(n, 512)
    frames = [cell(img, k, n) for k in range(n * n)]
    for i in range(n * n):
        for j in range(i + 1, n * n):
            assert frames[i].shape != frames[j].shape or not np.array_equal(frames[i], frames[j])


@pytest.mark.parametrize("n", [3, 4])
def test_label_areas_differ(n):
    # The label is the only pure white (255, 255, 255) ink: backgrounds are saturated and the
    # cube's greys stop at 235.  Its shape inside LABEL_REGION must differ between any two frames.
    img = atlas(n, 1024)
    masks = []
    for k in range(n * n):
        c = cell(img, k, n)
        h, w = c.shape[:2]
        fx0, fy0, fx1, fy1 = LABEL_REGION
        region = c[int(fy0 * h):int(fy1 * h), int(fx0 * w):int(fx1 * w), :3]
        mask = (region == 255).all(axis=2)
        assert mask.sum() > 0.01 * mask.size, f"frame {k} has no visible label"
        whole = (c[..., :3] == 255).all(axis=2).sum()
        assert mask.sum() == whole, f"frame {k}: label ink outside LABEL_REGION"
        masks.append(mask)
    for i in range(len(masks)):
        for j in range(i + 1, len(masks)):
            assert masks[i].shape != masks[j].shape \
                or not np.array_equal(masks[i], masks[j]), (i, j)


@pytest.mark.parametrize("n", [3, 4])
def test_placement_by_background_hue(n):
    # Frame k's background hue is k / n**2 (the documented assignment).  Everything drawn on
    # top is neutral, so the mean colour of the cell keeps that hue; its nearest assigned
    # hue must be frame k's, which pins column k % n, row k // n with row 0 at the top.
    img = atlas(n, 1024)
    hues = [k / n ** 2 for k in range(n * n)]
    for k in range(n * n):
        got = hue_of_mean(cell(img, k, n))
        assert hue_distance(got, hues[k]) < 0.25 / n ** 2, (k, got, hues[k])
    # A pixel near the top-right corner of frame 0 is background: hue 0, red.
    x0, y0, x1, y1 = frame_box(0, n, 1024)
    r, g, b = img[y0 + 20, x1 - 20, :3]
    assert r > g and r > b


def test_thin_black_border_on_every_frame():
    n, img = 3, atlas(3, 1024)
    for k in range(n * n):
        c = cell(img, k, n)
        for edge in (c[0], c[-1], c[:, 0], c[:, -1]):
            assert (edge[:, :3] == 0).all(), k


def test_builtin_names_and_cache():
    a = builtin_texture("atlas3x3")
    assert a is atlas(3, 1024) and a.shape == (1024, 1024, 4)
    assert not a.flags.writeable
    assert builtin_texture("atlas4x4").shape == (1024, 1024, 4)
    assert not np.array_equal(builtin_texture("atlas2x2", size=256),
                              builtin_texture("atlas16x16", size=256))


@pytest.mark.parametrize("name", ["atlas3x4", "atlas1x1", "atlas17x17", "atlas", "noise", 3])
def test_unknown_builtin_raises_usage_error(name):
    with pytest.raises(UsageError):
        builtin_texture(name)


@pytest.mark.parametrize("args", [(0, 64), (17, 1024), (3, 20), (2.5, 64), (3, 10 ** 6)])
def test_bad_atlas_arguments(args):
    with pytest.raises(UsageError):
        atlas(*args)


# ---- cube map and volume --------------------------------------------------------------------

def test_cube_faces_are_six_distinct_faces():
    from ps2asm.assets import cube_face_colour, cube_faces
    faces = cube_faces()
    assert faces.shape == (6, 64, 64, 4) and faces.dtype == np.uint8
    assert not faces.flags.writeable and (faces[..., 3] == 255).all()
    for a in range(6):
        for b in range(a + 1, 6):
            assert not np.array_equal(faces[a], faces[b]), (a, b)
    hues = [colorsys.rgb_to_hsv(*(np.array(cube_face_colour(f)) / 255))[0] for f in range(6)]
    for f in range(6):
        assert hue_distance(hues[f], f / 6) < 0.01
        # the top-left quarter is white, the rest the face colour
        assert (faces[f, :32, :32, :3] == 255).all()
        assert (faces[f, 32:, :, :3] == cube_face_colour(f)).all()
        assert (faces[f, :, 32:, :3] == cube_face_colour(f)).all()


def test_colour_volume_holds_its_texel_centres():
    from ps2asm.assets import colour_volume
    vol = colour_volume(8)
    assert vol.shape == (8, 8, 8, 4)
    for d, y, x in [(0, 0, 0), (7, 3, 5), (2, 6, 1)]:
        want = [round(255 * (c + 0.5) / 8) for c in (x, y, d)] + [255]
        assert vol[d, y, x].tolist() == want


def test_builtin_names_and_kinds():
    from ps2asm.assets import builtin_kind, colour_volume, cube_faces
    assert np.array_equal(builtin_texture("cube"), cube_faces()) and builtin_kind("cube") == "cube"
    assert np.array_equal(builtin_texture("volume"), colour_volume())
    assert builtin_kind("volume") == "volume"
    assert builtin_texture("atlas3x3", 96).shape == (96, 96, 4) and builtin_kind("atlas3x3") == "2d"
    with pytest.raises(UsageError, match="'cube' or 'volume'"):
        builtin_texture("sphere")


# ---- shipped shaders ------------------------------------------------------------------------

def test_shader_path_finds_the_checkout_shaders(root):
    from ps2asm.assets import shader_path
    for name in ("hologram.psh", "hologram.vsh", "hologram_stable.psh", "hologram.scene.toml"):
        assert shader_path(name).read_bytes() == (root / "shaders" / name).read_bytes()


@pytest.mark.parametrize("name", ["nope.psh", "../README.md", "", "shaders/hologram.psh", 3])
def test_shader_path_rejects_other_names(name):
    from ps2asm.assets import shader_path
    with pytest.raises(UsageError):
        shader_path(name)


def test_the_wheel_ships_the_shaders_and_runs_outside_the_checkout(root, tmp_path):
    import os
    import subprocess
    import sys
    import zipfile
    wheels, target, elsewhere = tmp_path / "wheels", tmp_path / "site", tmp_path / "cwd"
    elsewhere.mkdir()
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", str(root), "--no-deps",
                            "--no-build-isolation", "-q", "-w", str(wheels)],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("ps2asm-*.whl")
    shipped = sorted(p.name for p in (root / "shaders").iterdir()
                     if p.suffix in (".psh", ".vsh", ".toml"))
    with zipfile.ZipFile(wheel) as zf:
        for name in shipped:
            assert zf.read(f"ps2asm/shaders/{name}") == (root / "shaders" / name).read_bytes()
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                              "--target", str(target), str(wheel)], capture_output=True, text=True)
    assert install.returncode == 0, install.stderr
    env = dict(os.environ, PYTHONPATH=str(target))
    script = ("import numpy as np, ps2asm\n"
              "from ps2asm.assets import shader_path, builtin_texture\n"
              "p = shader_path('hologram.psh')\nprint(p)\n"
              "sh = ps2asm.load(p)\n"
              "y, x = np.mgrid[0:4, 0:4]\n"
              "uv = np.stack([(x + .5) / 4, (y + .5) / 4], -1).astype(np.float32)\n"
              "res = sh.run(inputs={'t0': uv, 't1': np.full((4, 4, 1), 0.5, np.float32)},\n"
              "             constants={'c0': 3},\n"
              "             textures={'s0': ps2asm.Texture(builtin_texture('atlas3x3', 96))})\n"
              "print(res['oC0'].shape)\n")
    run = subprocess.run([sys.executable, "-c", script], cwd=elsewhere, env=env,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    path, shape = run.stdout.strip().splitlines()
    assert path == str(target / "ps2asm" / "shaders" / "hologram.psh") and shape == "(4, 4, 4)"
    report = subprocess.run([sys.executable, "-m", "ps2asm", "report", "stability", "--quick",
                             "--n", "3", "--no-extremes", "--json", "stab.json"],
                            cwd=elsewhere, env=env, capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    assert (elsewhere / "stab.json").is_file()
    demo = subprocess.run([sys.executable, "-m", "ps2asm", "run",
                           str(target / "ps2asm" / "shaders" / "hologram.psh"), "--demo"],
                          cwd=elsewhere, env=env, capture_output=True, text=True)
    assert demo.returncode == 0 and "(576, 576, 4)" in demo.stdout, demo.stderr
