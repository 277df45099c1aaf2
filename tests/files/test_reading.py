"""ps2asm.files.reading: checked arrays and images."""
from __future__ import annotations

import numpy as np
import pytest

from ps2asm.files import FileError
from ps2asm.files.reading import read_image, read_npy, read_npz


def test_npy_round_trip_keeps_dtype_shape_and_order(tmp_path):
    rng = np.random.default_rng(1)
    for arr in (rng.standard_normal((3, 5, 4)).astype(np.float32),
                np.asfortranarray(rng.integers(0, 9, (4, 6)).astype(np.int16)),
                np.zeros((0, 4), np.float64)):
        np.save(tmp_path / "a.npy", arr)
        got = read_npy(tmp_path / "a.npy")
        assert got.dtype == arr.dtype and got.shape == arr.shape
        np.testing.assert_array_equal(got, arr)


def test_npz_round_trip(tmp_path):
    a, b = np.arange(12.0).reshape(3, 4), np.ones((2, 2), np.float32)
    np.savez_compressed(tmp_path / "z.npz", t0=a, t1=b)
    got = read_npz(tmp_path / "z.npz")
    assert sorted(got) == ["t0", "t1"]
    np.testing.assert_array_equal(got["t0"], a)
    np.testing.assert_array_equal(got["t1"], b)


def test_truncated_npy_is_a_located_error(tmp_path):
    np.save(tmp_path / "a.npy", np.arange(100.0))
    data = (tmp_path / "a.npy").read_bytes()
    (tmp_path / "a.npy").write_bytes(data[:-8])
    with pytest.raises(FileError, match="the header claims 800 bytes"):
        read_npy(tmp_path / "a.npy")


def test_npz_member_claiming_more_than_it_holds(tmp_path):
    import io
    import zipfile
    buf = io.BytesIO()
    np.save(buf, np.zeros(4, np.float32))
    raw = bytearray(buf.getvalue())
    raw[raw.index(b"(4,)"):raw.index(b"(4,)") + 4] = b"(9,)"
    with zipfile.ZipFile(tmp_path / "z.npz", "w") as zf:
        zf.writestr("t0.npy", bytes(raw))
    with pytest.raises(FileError, match="array 't0'.*claims 36 bytes"):
        read_npz(tmp_path / "z.npz")


def test_sixteen_bit_grey_is_read_at_its_depth(tmp_path):
    from PIL import Image
    levels = np.array([[0, 1, 255, 256], [32767, 32768, 65534, 65535]], np.uint16)
    Image.fromarray(levels).save(tmp_path / "g.png")
    got = read_image(tmp_path / "g.png")
    assert got.dtype == np.float32 and got.shape == (2, 4, 4)
    expect = levels.astype(np.float64) / 65535.0
    for c in range(3):
        np.testing.assert_allclose(got[..., c], expect, rtol=0, atol=3e-8)
    np.testing.assert_array_equal(got[..., 3], 1.0)
    # distinct 16-bit levels stay distinct (8 bits would merge 32767/32768)
    assert len(np.unique(got[..., 0])) == levels.size


def test_eight_bit_images_stay_rgba8(tmp_path):
    from PIL import Image
    rgb = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    got = read_image(tmp_path / "c.png")
    assert got.dtype == np.uint8
    np.testing.assert_array_equal(got[..., :3], rgb)
    np.testing.assert_array_equal(got[..., 3], 255)


def test_scene_textures_read_sixteen_bit_too(tmp_path):
    from types import SimpleNamespace

    from PIL import Image

    from ps2asm.scene.config import TextureSpec
    from ps2asm.scene.render import build_textures
    Image.fromarray(np.full((2, 2), 32768, np.uint16)).save(tmp_path / "g.png")
    scene = SimpleNamespace(pixel=SimpleNamespace(
        textures={"s0": TextureSpec(image=str(tmp_path / "g.png"))}))
    tex = build_textures(scene)["s0"]
    assert tex.format == "rgba32f"
    level0 = np.asarray(tex._levels[0], np.float64)  # the stored texels
    np.testing.assert_allclose(level0[..., :3], 32768 / 65535, rtol=0, atol=3e-8)


def test_scalars_structured_and_big_endian_arrays(tmp_path):
    cases = [np.array(3.5, np.float64), np.arange(6, dtype=">i4").reshape(2, 3),
             np.zeros(3, dtype=[("x", "<f4"), ("n", "<u2")])]
    for arr in cases:
        np.save(tmp_path / "a.npy", arr)
        got = read_npy(tmp_path / "a.npy")
        assert got.dtype == arr.dtype and got.shape == arr.shape
        np.testing.assert_array_equal(got, arr)
