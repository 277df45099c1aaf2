"""The per-triangle D3D9 rasteriser that ps2asm.scene.raster replaced (kept verbatim as the
reference the vectorised one must equal bit for bit; test_raster_vectorised.py)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Fragments:
    """Rasterised coverage of a whole render target."""

    covered: np.ndarray  # (H, W) bool
    varyings: dict[str, np.ndarray]  # name -> (H, W, 4) float32, zero where not covered
    depth: np.ndarray  # (H, W) float32 (z/w), +inf where not covered
    triangle: np.ndarray  # (H, W) int32, index of the triangle that wrote the pixel, -1 if none


def clip_polygon(verts: np.ndarray, attrs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip one polygon (k, 4) clip-space positions with (k, m) attributes to z >= 0, z <= w,
    w > eps.  Returns the clipped polygon (possibly empty)."""
    eps = 1e-9
    planes = (
        lambda p: p[:, 2],  # z >= 0 (D3D9 near plane)
        lambda p: p[:, 3] - p[:, 2],  # z <= w
        lambda p: p[:, 3] - eps,  # in front of the eye
    )
    for dist in planes:
        if len(verts) == 0:
            break
        d = dist(verts)
        out_v, out_a = [], []
        k = len(verts)
        for i in range(k):
            j = (i + 1) % k
            if d[i] >= 0:
                out_v.append(verts[i])
                out_a.append(attrs[i])
            if (d[i] >= 0) != (d[j] >= 0):
                t = d[i] / (d[i] - d[j])
                out_v.append(verts[i] + t * (verts[j] - verts[i]))
                out_a.append(attrs[i] + t * (attrs[j] - attrs[i]))
        verts = np.array(out_v, np.float64).reshape(len(out_v), 4)
        attrs = np.array(out_a, np.float64).reshape(len(out_a), attrs.shape[1])
    return verts, attrs


def _is_top_left(a: np.ndarray, b: np.ndarray, ccw_on_screen: bool) -> bool:
    """Whether edge a->b is a top or left edge, for a triangle of the given screen winding.

    Screen space has y down.  Orient every triangle clockwise-on-screen first (as seen by the
    viewer); then a top edge runs exactly horizontally to the right (dy == 0, dx > 0) and a
    left edge runs upwards (dy < 0).
    """
    dx, dy = (b - a) if not ccw_on_screen else (a - b)
    return (dy == 0 and dx > 0) or dy < 0


def _edge_function(a: np.ndarray, b: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """(b - a) x (p - a), evaluated from the lexicographically smaller end point.

    The two triangles sharing an edge see it in opposite directions; evaluating both from
    the same end point makes their values exact negatives in floating point, so no pixel
    centre near the edge is dropped by both (or drawn by both) through rounding.
    """
    if (b[0], b[1]) < (a[0], a[1]):
        return -_edge_function(b, a, px, py)
    return (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])


def rasterize_reference(positions: np.ndarray, triangles: np.ndarray,
              varyings: dict[str, np.ndarray], width: int, height: int, *,
              cull: str = "none", color_mode: str = "perspective",
              color_names: tuple[str, ...] = ("oD0", "oD1"), depth_test: bool = True
              ) -> Fragments:
    """Rasterise triangles (indices into ``positions``, clip space (n, 4)) into W x H pixels.

    ``varyings`` maps output names (``oT0``, ``oD0`` ...) to per-vertex (n, 4) values.
    ``cull``: 'none', 'cw' or 'ccw' (D3D9 culls the named winding as seen on screen;
    D3DCULL_CCW is the API default, scenes usually turn it off for cards seen from both sides).
    """
    positions = np.asarray(positions, np.float64)
    names = list(varyings)
    attr = np.concatenate([np.asarray(varyings[n], np.float64).reshape(len(positions), 4)
                           for n in names], axis=1) if names else np.zeros((len(positions), 0))
    covered = np.zeros((height, width), bool)
    depth = np.full((height, width), np.inf)
    tri_id = np.full((height, width), -1, np.int32)
    out = np.zeros((height, width, attr.shape[1]))
    is_color = np.zeros(attr.shape[1], bool)
    for i, n in enumerate(names):
        if n in color_names and color_mode == "linear":
            is_color[4 * i:4 * i + 4] = True

    for t_index, tri in enumerate(np.asarray(triangles, np.int64).reshape(-1, 3)):
        poly, pattr = clip_polygon(positions[tri], attr[tri])
        if len(poly) < 3:
            continue
        w = poly[:, 3]
        sx = (poly[:, 0] / w + 1.0) * (width / 2.0)
        sy = (1.0 - poly[:, 1] / w) * (height / 2.0)
        sz = poly[:, 2] / w
        # fan-triangulate the clipped polygon (it is convex)
        for k in range(1, len(poly) - 1):
            idx = [0, k, k + 1]
            _raster_triangle(sx[idx], sy[idx], sz[idx], w[idx], pattr[idx], is_color,
                             width, height, cull, depth_test, t_index,
                             covered, depth, tri_id, out)

    result = {}
    for i, n in enumerate(names):
        v = out[..., 4 * i:4 * i + 4].astype(np.float32)
        v[~covered] = 0
        result[n] = v
    return Fragments(covered, result, depth.astype(np.float32), tri_id)


def _raster_triangle(sx, sy, sz, w, attrs, is_color, width, height, cull, depth_test, t_index,
                     covered, depth, tri_id, out) -> None:
    area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0])
    if area == 0:
        return
    # y points down on screen: area > 0 means clockwise as the viewer sees it
    clockwise = area > 0
    if (cull == "cw" and clockwise) or (cull == "ccw" and not clockwise):
        return
    x0 = max(int(np.ceil(sx.min())), 0)
    x1 = min(int(np.floor(sx.max())), width - 1)
    y0 = max(int(np.ceil(sy.min())), 0)
    y1 = min(int(np.floor(sy.max())), height - 1)
    if x0 > x1 or y0 > y1:
        return
    py, px = np.mgrid[y0:y1 + 1, x0:x1 + 1].astype(np.float64)
    sign = 1.0 if clockwise else -1.0
    pts = np.stack([sx, sy], 1)
    inside = np.ones(px.shape, bool)
    bary = []
    for i in range(3):
        a, b = pts[(i + 1) % 3], pts[(i + 2) % 3]
        # edge function of the edge opposite vertex i, positive inside (for either winding)
        e = sign * _edge_function(a, b, px, py)
        top_left = _is_top_left(a, b, not clockwise)
        inside &= (e > 0) | ((e == 0) & top_left)
        bary.append(e)
    if not inside.any():
        return
    total = bary[0] + bary[1] + bary[2]
    b = [bi[inside] / total[inside] for bi in bary]
    z = b[0] * sz[0] + b[1] * sz[1] + b[2] * sz[2]
    yy, xx = py[inside].astype(np.int64), px[inside].astype(np.int64)
    if depth_test:
        keep = z < depth[yy, xx]
        yy, xx, z = yy[keep], xx[keep], z[keep]
        b = [bi[keep] for bi in b]
    inv_w = [b[i] / w[i] for i in range(3)]
    denom = inv_w[0] + inv_w[1] + inv_w[2]
    persp = (inv_w[0][:, None] * attrs[0] + inv_w[1][:, None] * attrs[1]
             + inv_w[2][:, None] * attrs[2]) / denom[:, None]
    if is_color.any():
        lin = b[0][:, None] * attrs[0] + b[1][:, None] * attrs[1] + b[2][:, None] * attrs[2]
        persp[:, is_color] = lin[:, is_color]
    out[yy, xx] = persp
    depth[yy, xx] = z
    covered[yy, xx] = True
    tri_id[yy, xx] = t_index
