"""Meshes for scenes: the built-in hologram card, or a small JSON file.

Vertex inputs follow hologram.vsh: v0 position (x, y, z, 1), v1 the surface tangent stored in
the normal (x, y, z, 0), v2 texcoord (u, v, 0, 1).  The card lies in the z = 0 plane facing +z,
uv (0, 0) at its top-left corner, u along +x (the tangent) and v down, so atlas row 0 is shown
at the top.

Mesh file format (JSON): ``{"vertices": {"v0": [[x, y, z, w], ...], "v1": ..., ...},
"triangles": [[0, 1, 2], ...]}`` — one list per vertex input register, all of equal length,
1 to 4 components per vertex (missing components default to (0, 0, 0, 1)).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

import numpy as np

from ..diagnostics import Diagnostic, ShaderError, SourceFile, Span
from ..files.reading import MESH_TEXT_LIMIT, read_text
from .nesting import MAX_DEPTH, too_deep_at


@dataclass(frozen=True)
class Mesh:
    vertices: dict[str, np.ndarray]  # v# -> (n, 4) float32
    triangles: np.ndarray  # (m, 3) int

    @property
    def vertex_count(self) -> int:
        return len(next(iter(self.vertices.values())))


def quad(width: float = 2.0, height: float = 2.0) -> Mesh:
    hw, hh = width / 2, height / 2
    pos = np.array([[-hw, hh, 0, 1], [hw, hh, 0, 1], [-hw, -hh, 0, 1], [hw, -hh, 0, 1]], np.float32)
    tangent = np.tile(np.array([1, 0, 0, 0], np.float32), (4, 1))
    uv = np.array([[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [1, 1, 0, 1]], np.float32)
    tris = np.array([[0, 1, 2], [2, 1, 3]], np.int64)
    return Mesh({"v0": pos, "v1": tangent, "v2": uv}, tris)


def _pad4(rows) -> np.ndarray:
    arr = np.asarray(rows, np.float64)
    out = np.tile(np.array([0, 0, 0, 1], np.float64), (len(arr), 1))
    out[:, :arr.shape[1]] = arr
    with np.errstate(over="ignore"):   # beyond float32 is inf, as a vertex buffer holds it
        return out.astype(np.float32)


def load_mesh_file(path: Path | str) -> Mesh:
    path = Path(path)

    def fail(msg: str, offset: int | None = None) -> NoReturn:
        span = None if offset is None else Span(SourceFile(str(path), text), offset, offset + 1)
        raise ShaderError(Diagnostic(msg, span, filename=str(path), rule="mesh"))

    text = read_text(path, limit=MESH_TEXT_LIMIT)  # FILE: error: cannot read: … (exit 1)
    deep = too_deep_at(text)
    if deep is not None:
        fail(f"nested more than {MAX_DEPTH} deep", deep)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        fail(f"not valid JSON: {exc.msg}", min(exc.pos, max(len(text) - 1, 0)))
    except ValueError as exc:   # e.g. an integer of too many digits
        fail(f"not valid JSON: {exc}")
    if not isinstance(doc, dict) or not isinstance(doc.get("vertices"), dict):
        fail("a mesh file is a JSON object with 'vertices' {v#: [[...], ...]} and 'triangles'")
    verts = {}
    n = None
    for name, rows in doc["vertices"].items():
        try:
            arr = np.asarray(rows, np.float64)
        except (TypeError, ValueError, OverflowError):
            fail(f"vertices.{name}: expected a list of number lists (numbers of float range)")
        if arr.ndim != 2 or not 1 <= arr.shape[1] <= 4:
            fail(f"vertices.{name}: expected rows of 1 to 4 numbers, got shape {arr.shape}")
        if n is not None and len(arr) != n:
            fail(f"vertices.{name}: {len(arr)} vertices, but others have {n}")
        n = len(arr)
        verts[name] = _pad4(arr)
    rows = doc.get("triangles")
    if n is None or not isinstance(rows, list) or not all(
            isinstance(r, list) and len(r) == 3 for r in rows):
        fail("triangles: expected a list of [i, j, k] index triples")
    # checked as Python integers: an index like 10**30 does not fit int64
    for k, tri in enumerate(rows):
        for i in tri:
            if isinstance(i, bool) or not isinstance(i, int):
                fail(f"triangles[{k}]: expected integer indices, got {i!r}")
            if not 0 <= i < n:
                fail(f"triangles[{k}]: index {i} outside 0 .. {n - 1}")
    return Mesh(verts, np.array(rows, np.int64).reshape(-1, 3))


def mesh_for(spec: dict) -> Mesh:
    if "file" in spec:
        return load_mesh_file(spec["file"])
    w, h = spec.get("size", (2.0, 2.0))
    return quad(float(w), float(h))
