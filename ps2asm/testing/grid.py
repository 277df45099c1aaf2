"""Running a shader over a grid of inputs: the usual shape of a pixel-shader unit test.

    from ps2asm.testing import run_on_grid
    res = run_on_grid(shader, 64, 32, inputs={"t0": "uv", "t1": lambda uv: uv[..., :1]})

``"uv"`` names the grid's own pixel-centre coordinates ((i + 0.5)/W, (j + 0.5)/H); a callable
receives that (H, W, 2) float32 array and returns an input array; anything else is passed as
it is (broadcast to the grid).  The result keeps the (H, W) lead shape, so it can be compared
or saved as an image directly.  The pytest plugin (``ps2asm.testing.plugin``) exposes the same
as the ``shader_grid`` fixture.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..diagnostics import UsageError

if TYPE_CHECKING:
    from ..interp import RunInputs, RunResult, RunTextures
    from ..shader import Shader


def uv_grid(width: int, height: int, *, dtype: npt.DTypeLike = np.float32) -> np.ndarray:
    """(H, W, 2) pixel-centre coordinates in [0, 1]; row 0 is v = 0.5/H (the top row)."""
    if width < 1 or height < 1:
        raise UsageError("size", f"a grid needs at least 1x1 lanes, got {width}x{height}")
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    return np.stack([(x + 0.5) / width, (y + 0.5) / height], -1).astype(dtype)


def grid_inputs(width: int, height: int,
                inputs: dict[str, Any] | None) -> dict[str, npt.ArrayLike]:
    uv = uv_grid(width, height)
    out: dict[str, npt.ArrayLike] = {}
    for name, value in (inputs or {}).items():
        if isinstance(value, str):
            if value != "uv":
                raise UsageError(f"inputs[{name!r}]", f"the only named grid input is 'uv', "
                                                     f"not {value!r}")
            value = uv
        elif callable(value):
            value = value(uv)
        arr = np.asarray(value, np.float32)
        if arr.ndim <= 1:  # one value for every lane
            arr = np.broadcast_to(arr.reshape(1, 1, -1),
                                  (height, width, arr.size if arr.ndim else 1))
        out[name] = arr
    return out


def run_on_grid(shader: Shader, width: int, height: int, inputs: dict[str, Any] | None = None,
                constants: RunInputs | None = None, textures: RunTextures | None = None,
                **run_options: Any) -> RunResult:
    """Run ``shader`` on a ``width`` x ``height`` grid; outputs have shape (H, W, 4)."""
    return shader.run(inputs=grid_inputs(width, height, inputs), constants=constants,
                      textures=textures, **run_options)
