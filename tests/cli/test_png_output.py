"""``ps2asm run -o X.png``: the RGBA8 conversion, by row bands, against the float64 formula."""
from __future__ import annotations

import tracemalloc

import numpy as np

from ps2asm.cli.run import PNG_BAND_ROWS, png_pixels


def reference_rgba8(arr, killed):
    """round(clamp(x, 0, 1) * 255) with NaN as 0, in float64 on the whole image."""
    x = np.nan_to_num(arr.astype(np.float64), nan=0.0, posinf=1.0, neginf=0.0)
    out = np.floor(np.clip(x, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    out[killed] = 0
    return out


def test_matches_the_formula_across_band_edges():
    rng = np.random.default_rng(7)
    h = PNG_BAND_ROWS * 2 + 37  # a partial last band
    arr = rng.uniform(-0.5, 1.5, (h, 5, 4)).astype(np.float32)
    arr[0, 0] = [np.nan, np.inf, -np.inf, 0.5]
    arr[1, 0] = [1 / 510, 3 / 510, 0.999, 1.0]  # exact halves round up
    killed = rng.random((h, 5)) < 0.1
    np.testing.assert_array_equal(png_pixels(arr, killed), reference_rgba8(arr, killed))


def test_peak_memory_stays_near_the_output_size():
    h = w = 1024
    arr = np.full((h, w, 4), 0.25, np.float32)  # 16 MiB of float32
    killed = np.zeros((h, w), bool)
    tracemalloc.start()
    try:
        png_pixels(arr, killed)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # 4 MiB of RGBA8 plus one float64 band (8 MiB) and its temporaries; the whole-image
    # float64 chain was ~14x the float32 input (>200 MiB here)
    assert peak < 32 * 2**20, peak
