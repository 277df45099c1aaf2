"""Comparing two renders of a view: interior pixels and coverage at the edges.

An interior pixel is one that both rasterisers cover together with its eight neighbours, so
a difference there is shading, not coverage.  Differences are counted in 8-bit steps of the
render target (the quantised colours of an RGBA8 target differ by whole steps).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


def interior_mask(covered: np.ndarray) -> np.ndarray:
    c = np.pad(covered, 1, constant_values=False)
    inner = np.ones_like(covered)
    h, w = covered.shape
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            inner &= c[dy:dy + h, dx:dx + w]
    return inner


@dataclass
class Agreement:
    interior_pixels: int
    interior_differing: int
    interior_max_steps: int
    interior_sum_steps: float
    coverage_differing: int
    views: int = 1

    @property
    def interior_mean_steps(self) -> float:
        return self.interior_sum_steps / max(1, self.interior_pixels)

    @classmethod
    def combine(cls, items: list[Agreement]) -> Agreement:
        return cls(sum(a.interior_pixels for a in items), sum(a.interior_differing for a in items),
                   max((a.interior_max_steps for a in items), default=0),
                   sum(a.interior_sum_steps for a in items),
                   sum(a.coverage_differing for a in items), len(items))

    def as_dict(self) -> dict:
        return {"views": self.views, "interior_pixels": self.interior_pixels,
                "interior_differing": self.interior_differing,
                "interior_max_steps": self.interior_max_steps,
                "interior_mean_steps": self.interior_mean_steps,
                "coverage_differing": self.coverage_differing}


class View(Protocol):
    """What a comparison reads of a ViewImage or a GlViewImage."""

    @property
    def color(self) -> np.ndarray: ...

    @property
    def covered(self) -> np.ndarray: ...


def compare_views(a: View, b: View) -> Agreement:
    """Compare two ViewImage-like objects (``.color`` (H, W, 4), ``.covered`` (H, W))."""
    inner = interior_mask(a.covered) & interior_mask(b.covered)
    steps = np.abs(np.round(a.color.astype(np.float64) * 255)
                   - np.round(b.color.astype(np.float64) * 255))[..., :3].max(-1)
    steps = np.nan_to_num(steps, nan=255.0)
    vals = steps[inner]
    return Agreement(int(inner.sum()), int((vals > 0).sum()), int(vals.max(initial=0)),
                     float(vals.sum()), int((a.covered != b.covered).sum()))
