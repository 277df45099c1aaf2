"""Extreme cases of the hologram contract: what every format and profile outputs for DP, uv,
N, constants and texels at and beyond the edges of their ranges - and that nothing crashes.

Each cell is the frame the centre lookup reads (``-`` when its coordinates are NaN) and what
oC0 holds: ``ok`` (finite, in [0, 1]), ``out`` (finite, outside [0, 1]), ``inf``, ``NaN``, or
``crash`` (an exception: the report says which).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .frames import CoordinateProbe, selected
from .stability import cases, count_lookups

if TYPE_CHECKING:
    from collections.abc import Collection

    from ..shader import Shader

F32 = np.finfo(np.float32)
ONE_BELOW = float(np.nextafter(np.float32(1), np.float32(0)))
ONE_ABOVE = float(np.nextafter(np.float32(1), np.float32(2)))
TINY = float(np.float32(2.0 ** -149))
SPECIAL_VALUES = [("0", 0.0), ("-0", -0.0), ("1", 1.0), ("1-ulp", ONE_BELOW),
                  ("1+ulp", ONE_ABOVE), ("2^-149", TINY), ("-2^-149", -TINY),
                  ("2^-126", float(F32.tiny)), ("-0.5", -0.5), ("1.5", 1.5), ("1e30", 1e30),
                  ("-1e30", -1e30), ("+inf", np.inf), ("-inf", -np.inf), ("NaN", np.nan)]
GREY = np.full((4, 4, 4), 0.5, np.float32)


def classify_output(values: np.ndarray) -> list[str]:
    v = np.asarray(values, np.float64).reshape(-1, 4)
    out = []
    for row in v:
        if np.isnan(row).any():
            out.append("NaN")
        elif np.isinf(row).any():
            out.append("inf")
        elif (row < 0).any() or (row > 1).any():
            out.append("out")
        else:
            out.append("ok")
    return out


def _run(shader, case, t0, t1, n, blend, texture=None, c0=None):
    """Cells for each lane of one run (or one 'crash' cell per lane)."""
    probe = CoordinateProbe(GREY if texture is None else texture)
    lanes = len(t1)
    try:
        res = shader.run(inputs={"t0": np.asarray(t0, np.float32),
                                 "t1": np.asarray(t1, np.float32)[:, None]},
                         constants={"c0": c0 or (float(n), 0, 0, 0), "c1": (blend, 0, 0, 0)},
                         textures={"s0": probe}, precision=case.precision, profile=case.profile)
        frames = selected(probe.lookups(count_lookups(shader), lanes)[0],
                          max(1, int(n) if np.isfinite(n) and 1 <= n < 4096 else 1))[0]
    except Exception as exc:  # noqa: BLE001 - the report's point: record, never raise
        return [f"crash ({type(exc).__name__}: {exc})"] * lanes
    kinds = classify_output(res["oC0"])
    return [f"{'-' if f < 0 else f} {k}" for f, k in zip(frames, kinds)]


def extreme_cases(shader: Shader, case_labels: Collection[str] | None = None) -> dict[str, Any]:
    """Tables of cells: {table: {"rows": [...], "columns": [...], "cells": [[...]]}}."""
    chosen = [c for c in cases() if case_labels is None or c.label in case_labels]
    cols = [c.label for c in chosen]
    tables: dict[str, dict[str, Any]] = {}
    names = [n for n, _ in SPECIAL_VALUES]
    vals = [v for _, v in SPECIAL_VALUES]
    # DP at the edges, uv inside, N = 3, blend 0 and 1
    rows: list[str] = []
    cells: list[list[str]] = [[] for _ in chosen]
    for blend in (0.0, 1.0):
        rows += [f"DP={nm} blend={blend:g}" for nm in names]
        for i, case in enumerate(chosen):
            cells[i] += _run(shader, case, [[0.5, 0.5]] * len(vals), vals, 3, blend)
    tables["DP (N=3, uv=0.5)"] = _table(rows, cols, cells)
    # uv at the edges
    rows = [f"uv={nm}" for nm in names]
    cells = [_run(shader, case, [[v, v] for v in vals], [0.5] * len(vals), 3, 1.0)
             for case in chosen]
    tables["uv (N=3, DP=0.5, blend=1)"] = _table(rows, cols, cells)
    # N at and beyond the contract
    dps = [("0", 0.0), ("0.5", 0.5), ("1-ulp", ONE_BELOW), ("1", 1.0)]
    rows, cells = [], [[] for _ in chosen]
    for n in (1, 2, 255):
        rows += [f"N={n} DP={nm}" for nm, _ in dps]
        for i, case in enumerate(chosen):
            cells[i] += _run(shader, case, [[0.5, 0.5]] * len(dps), [d for _, d in dps], n, 1.0)
    tables["N (uv=0.5, blend=1)"] = _table(rows, cols, cells)
    # constants and texels at the limits of the formats
    limits: list[tuple[str, dict[str, Any]]] = [
              ("c0.x=0", {"c0": (0.0, 0, 0, 0)}), ("c0.x=-3", {"c0": (-3.0, 0, 0, 0)}),
              ("c0.x=65504 (fp16 max)", {"c0": (65504.0, 0, 0, 0)}),
              ("c0.x=FLT_MAX", {"c0": (float(F32.max), 0, 0, 0)}),
              ("c0.x=inf", {"c0": (np.inf, 0, 0, 0)}), ("c0.x=NaN", {"c0": (np.nan, 0, 0, 0)}),
              ("c1.x=1e30", {"blend": 1e30}), ("c1.x=-inf", {"blend": -np.inf}),
              ("c1.x=NaN", {"blend": np.nan})]
    texels = [("texel=FLT_MAX", float(F32.max)), ("texel=-FLT_MAX", -float(F32.max)),
              ("texel=65504", 65504.0), ("texel=2^-149", TINY), ("texel=+inf", np.inf),
              ("texel=NaN", np.nan)]
    rows = [nm for nm, _ in limits] + [nm for nm, _ in texels]
    cells = []
    for case in chosen:
        col = []
        for _, spec in limits:
            col += _run(shader, case, [[0.5, 0.5]], [0.5], 3, spec.get("blend", 1.0),
                        c0=spec.get("c0"))
        for _, t in texels:
            col += _run(shader, case, [[0.5, 0.5]], [0.5], 3, 1.0,
                        texture=np.full((4, 4, 4), t, np.float32))
        cells.append(col)
    tables["constants and texels (N=3, DP=0.5, blend=1)"] = _table(rows, cols, cells)
    crashes = sorted({cell for t in tables.values() for row in t["cells"] for cell in row
                      if cell.startswith("crash")})
    return {"shader": shader.filename, "tables": tables, "crashes": crashes}


def _table(rows, cols, cells_by_col) -> dict:
    return {"rows": rows, "columns": cols,
            "cells": [[cells_by_col[j][i] for j in range(len(cols))] for i in range(len(rows))]}
