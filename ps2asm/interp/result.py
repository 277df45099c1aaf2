"""The result of running a shader: the same object for the interpreter and the GL runner."""
from __future__ import annotations

from collections.abc import KeysView
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class RunResult:
    """Outputs by register name (``"oC0"``, ``"oPos"``, ``"oT0"``, ``"oDepth"`` ...).

    Each output is an ndarray of shape ``lead + (4,)`` (``oDepth``/``oFog``/``oPts`` too: the
    scalar is in component 0, the rest 0), float32, or float64 for ``precision="ref"``.
    ``killed`` is a bool array of shape ``lead`` (all False for vertex shaders).
    """

    outputs: dict[str, np.ndarray]
    killed: np.ndarray
    precision: str = "fp32"
    profile: str = "ieee"
    engine: str = "interp"  # or "gl"
    renderer: str | None = None  # GL renderer string for the GL runner
    trace: list[Any] | None = None  # trace records (TraceRecord) for the chosen lanes
    extra: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.outputs[name]
        except KeyError:
            raise KeyError(f"the shader wrote no output {name!r}; it wrote "
                           f"{', '.join(sorted(self.outputs)) or 'nothing'}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.outputs

    def keys(self) -> KeysView[str]:
        return self.outputs.keys()

    @property
    def shape(self) -> tuple[int, ...]:
        return self.killed.shape
