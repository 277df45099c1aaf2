"""``-t sN=FILE`` builds the texture kind the shader declares (dcl_2d, dcl_cube, dcl_volume).

The face a direction points at is worked out here from the D3D9/OpenGL cube-map table
(major axis, then sc/tc per face), independently of ps2asm's own cube_face.
"""
from __future__ import annotations

import numpy as np
import pytest

from ps2asm.cli import main

CUBE_PS = "ps_2_0\ndcl t0.xyz\ndcl_cube s0\ntexld r0, t0, s0\nmov oC0, r0\n"
VOLUME_PS = "ps_2_0\ndcl t0.xyz\ndcl_volume s0\ntexld r0, t0, s0\nmov oC0, r0\n"
TWO_D_PS = "ps_2_0\ndcl t0.xy\ndcl_2d s0\ntexld r0, t0, s0\nmov oC0, r0\n"


def code(face, row, col):
    return face * 10000.0 + row * 100.0 + col


def reference_cube_texel(d, size):
    """(face, row, col) of a point lookup in direction d: the D3D9 cube-map table."""
    x, y, z = d
    ax = int(np.argmax(np.abs(d)))
    if ax == 0:
        face, sc, tc, ma = (0, -z, -y, x) if x > 0 else (1, z, -y, x)
    elif ax == 1:
        face, sc, tc, ma = (2, x, z, y) if y > 0 else (3, x, -z, y)
    else:
        face, sc, tc, ma = (4, x, -y, z) if z > 0 else (5, -x, -y, z)
    s = (sc / abs(ma) + 1) / 2
    t = (tc / abs(ma) + 1) / 2
    return face, min(int(t * size), size - 1), min(int(s * size), size - 1)


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_cube_npy_reads_the_face_the_direction_points_at(tmp_path):
    size = 8
    f, r, c = np.meshgrid(np.arange(6), np.arange(size), np.arange(size), indexing="ij")
    faces = code(f, r, c)[..., None].astype(np.float32)          # (6, 8, 8, 1)
    np.save(tmp_path / "cube.npy", faces)
    rng = np.random.default_rng(7)
    dirs = rng.uniform(-1, 1, (200, 3))
    # the six axes and directions off-centre on every face
    dirs[:6] = [(1, 0.3, -0.2), (-1, 0.6, 0.1), (0.2, 1, 0.7), (-0.4, -1, 0.3),
                (0.1, -0.5, 1), (0.35, 0.2, -1)]
    np.save(tmp_path / "dirs.npy", dirs.astype(np.float32))
    out = tmp_path / "out.npz"
    src = write(tmp_path, "cube.psh", CUBE_PS)
    assert main(["run", str(src), "-i", f"t0={tmp_path / 'dirs.npy'}",
                 "-t", f"s0={tmp_path / 'cube.npy'}", "--precision", "ref", "-o", str(out)]) == 0
    got = np.load(out)["oC0"][:, 0]
    d32 = dirs.astype(np.float32).astype(np.float64)
    expected = np.array([code(*reference_cube_texel(d, size)) for d in d32])
    seen_faces = {reference_cube_texel(d, size)[0] for d in d32[:6]}
    assert seen_faces == set(range(6))
    np.testing.assert_array_equal(got, expected)


def test_volume_npy_reads_the_slice_row_and_column(tmp_path):
    d_, h, w = 4, 5, 6
    z, y, x = np.meshgrid(np.arange(d_), np.arange(h), np.arange(w), indexing="ij")
    vol = code(z, y, x)[..., None].astype(np.float32)           # (4, 5, 6, 1)
    np.save(tmp_path / "vol.npy", vol)
    # texel centres: (col + 0.5) / w, (row + 0.5) / h, (slice + 0.5) / d
    picks = [(0, 0, 0), (3, 4, 5), (2, 1, 3), (1, 3, 0)]
    coords = np.array([((c + 0.5) / w, (r + 0.5) / h, (s + 0.5) / d_) for s, r, c in picks],
                      np.float32)
    np.save(tmp_path / "uvw.npy", coords)
    out = tmp_path / "out.npz"
    src = write(tmp_path, "vol.psh", VOLUME_PS)
    assert main(["run", str(src), "-i", f"t0={tmp_path / 'uvw.npy'}",
                 "-t", f"s0={tmp_path / 'vol.npy'}", "-o", str(out)]) == 0
    got = np.load(out)["oC0"][:, 0]
    np.testing.assert_array_equal(got, [code(s, r, c) for s, r, c in picks])


def test_builtin_cube_and_volume_by_name(tmp_path):
    from ps2asm.assets import colour_volume, cube_face_colour
    np.save(tmp_path / "d.npy", np.array([[-0.3, -0.2, -1.0]], np.float32))  # -Z: s = .65, t = .6
    out = tmp_path / "c.npz"
    assert main(["run", str(write(tmp_path, "c.psh", CUBE_PS)), "-i", f"t0={tmp_path / 'd.npy'}",
                 "-t", "s0=builtin:cube", "-o", str(out)]) == 0
    np.testing.assert_allclose(np.load(out)["oC0"][0], np.array(cube_face_colour(5) + (255,)) / 255,
                               atol=1e-6)
    np.save(tmp_path / "p.npy", np.array([[0.9, 0.1, 0.6]], np.float32))
    out = tmp_path / "v.npz"
    assert main(["run", str(write(tmp_path, "v.psh", VOLUME_PS)), "-i", f"t0={tmp_path / 'p.npy'}",
                 "-t", "s0=builtin:volume", "-o", str(out)]) == 0
    n = colour_volume().shape[0]
    texel = colour_volume()[int(0.6 * n), int(0.1 * n), int(0.9 * n)] / 255
    np.testing.assert_allclose(np.load(out)["oC0"][0], texel, atol=1e-6)
    # the volume's texels hold their own centre: about (u, v, w, 1)
    np.testing.assert_allclose(texel, [0.9, 0.1, 0.6, 1], atol=0.5 / n + 1 / 255)


@pytest.mark.parametrize("shader,spec,needle", [
    (CUBE_PS, "2d.npy", "(6, S, S, C)"),
    (CUBE_PS, "vol.npy", "6 square faces"),
    (CUBE_PS, "img.png", "give a .npy"),
    (VOLUME_PS, "2d.npy", "(D, H, W, C)"),
    (VOLUME_PS, "builtin:cube", "declared dcl_volume but builtin:cube"),
    (TWO_D_PS, "vol.npy", "2d texture must have shape"),
    (TWO_D_PS, "builtin:volume", "declared dcl_2d"),
    (CUBE_PS, "builtin:atlas3x3", "declared dcl_cube"),
])
def test_a_shape_that_does_not_fit_the_kind_names_the_flag(tmp_path, capsys, shader, spec, needle):
    from PIL import Image
    np.save(tmp_path / "2d.npy", np.zeros((8, 8, 4), np.float32))
    np.save(tmp_path / "vol.npy", np.zeros((4, 8, 8, 4), np.float32))
    Image.fromarray(np.zeros((8, 8, 4), np.uint8)).save(tmp_path / "img.png")
    src = write(tmp_path, "s.psh", shader)
    value = spec if spec.startswith("builtin:") else str(tmp_path / spec)
    out = tmp_path / "out.npz"
    assert main(["run", str(src), "-t", f"s0={value}", "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "error: -t s0:" in err and needle in err, err
    assert not out.exists()


@pytest.mark.parametrize("spec,needle", [
    ("s3=builtin:cube", "declares no s3 (its samplers: s0)"),
    ("t0=builtin:cube", "-t t0: expected a sampler name"),
    ("s0=builtin:cube:sharp", "unknown filter 'sharp'"),
    ("s0=builtin:nope", "unknown built-in texture 'nope'"),
])
def test_bad_sampler_specs_name_the_flag(tmp_path, capsys, spec, needle):
    src = write(tmp_path, "s.psh", CUBE_PS)
    assert main(["run", str(src), "-t", spec]) == 1
    err = capsys.readouterr().err
    assert needle in err and "textures" not in err, err
