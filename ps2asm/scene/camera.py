"""Camera matrices.  Right-handed view space (the camera looks down -z) and a projection to
D3D9's clip space, where 0 <= z <= w (GL's is -w <= z <= w; the GL pipeline's position
fix-up maps between them)."""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .config import Camera


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float]) -> np.ndarray:
    e, t, upv = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = t - e
    f /= np.linalg.norm(f)
    s = np.cross(f, upv)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Maps view-space z = -near to clip z/w = 0 and z = -far to 1 (D3D9 depth range)."""
    c = 1.0 / math.tan(math.radians(fov_y_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = c / aspect
    m[1, 1] = c
    m[2, 2] = far / (near - far)
    m[2, 3] = near * far / (near - far)
    m[3, 2] = -1.0
    return m


def world_view_projection(camera: Camera, eye: Sequence[float], width: int,
                          height: int) -> np.ndarray:
    """Rows of the matrix M with clip = M @ (x, y, z, 1): the layout hologram.vsh reads
    (oPos.i = dot(v0, c_i)), for a mesh whose object space is world space."""
    view = look_at(eye, camera.target, camera.up)
    proj = perspective(camera.fov_y, width / height, camera.near, camera.far)
    return proj @ view
