"""texld / texldp / texldb / texkill for the engine, and screen-space derivatives.

Level of detail: when the lanes form an image (lead shape (H, W)), derivatives are finite
differences inside 2x2 quads, as GPUs take them: d/dx pairs columns (0,1), (2,3), ... and
d/dy pairs rows (0,1), (2,3), ...; both lanes of a pair get the same difference.  An odd last
column (row) pairs with its left (upper) neighbour; a single column (row) has derivative 0.
2D and volume lookups get ``Texture.lod_from_derivatives``; cube lookups (and lanes that are
not an image) use lod = None, the base level.  ``texldb`` adds s0.w to that LOD (to 0 when
there is none).  ``texldp`` divides the coordinates by s0.w first (each quotient rounded),
and the derivatives are those of the divided coordinates.  A lookup's result is rounded to
the destination format.  ``texkill`` kills a lane if any of x, y, z, w < 0 (NaN does not).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..ir import INSTRUCTIONS, Instruction, Opcode, Register, components_read
from .operands import ConstantFile, Rows, TileState, make_reader, rounding_store
from .step import Step
from .textures import Texture

if TYPE_CHECKING:
    from ..numerics.formats import Format
    from ..validate.info import ProgramInfo
    from .inputs import RunArguments
    from .kernels import Arith


class Plan(Protocol):
    """What a texture step reads from the engine's ``Plan`` (engine.py imports this module)."""

    args: RunArguments
    info: ProgramInfo
    reg_fmt: Format
    consts: ConstantFile
    input_reads: dict[Register, set[int]]
    cdt: np.dtype[Any]


def quad_derivatives(values: np.ndarray, quad: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(d/dx, d/dy) of per-lane ``values`` laid out as ``quad = (rows, width)``."""
    rows, width = quad
    v = values.reshape(rows, width)
    dx = np.zeros_like(v)
    dy = np.zeros_like(v)
    if width >= 2:
        pairs = width // 2
        d = v[:, 1:2 * pairs:2] - v[:, 0:2 * pairs:2]
        dx[:, 0:2 * pairs:2] = d
        dx[:, 1:2 * pairs:2] = d
        if width % 2:
            dx[:, -1] = v[:, -1] - v[:, -2]
    if rows >= 2:
        pairs = rows // 2
        d = v[1:2 * pairs:2] - v[0:2 * pairs:2]
        dy[0:2 * pairs:2] = d
        dy[1:2 * pairs:2] = d
        if rows % 2:
            dy[-1] = v[-1] - v[-2]
    return dx.reshape(-1), dy.reshape(-1)


def _uses_lod(tex: Texture) -> bool:
    """Whether a lookup's level of detail can change what ``tex`` returns."""
    return bool(tex.levels > 1 and tex.state.mip_filter != "none")


class TextureOp(Step):
    """A compiled texld* instruction."""

    def __init__(self, index: int, ins: Instruction, plan: Plan, fmt: Format,
                 arith: Arith) -> None:
        super().__init__(index, ins, fmt, arith)
        info = INSTRUCTIONS[ins.opcode]
        self.sampler = ins.srcs[1].register.index
        self.texture: Texture | None = plan.args.textures.get(self.sampler)
        kind = str(plan.info.samplers[self.sampler])
        self.kind = kind
        self.ncoord = 2 if kind == "2d" else 3
        narrow = arith.r if fmt is not plan.reg_fmt else None
        comps = components_read(info, 0, (0, 1, 2, 3), self.ncoord)
        self.readers = [make_reader(ins.srcs[0], comps, plan.consts, narrow,
                                    plan.input_reads),
                        lambda st: [None] * 4]
        self.cdt = plan.cdt
        self.store = rounding_store(fmt, plan.cdt)
        assert ins.dst is not None  # texld writes a temp
        self.dst = ins.dst.register.index
        self.dst_rows = lambda st: st.temps[self.dst]

    def apply(self, st: TileState, srcs: list[Rows]) -> None:
        s = srcs[0]
        a = self.arith
        op = self.ins.opcode
        n = st.n
        # a float32_repairs format samples (and divides) in float64 as the float64 engine
        # did: a float32 result would be rounded twice
        wide = a.repair
        cdt = np.dtype(np.float64) if wide else self.cdt
        coords = [np.broadcast_to(np.asarray(s[c], cdt), (n,)) for c in range(self.ncoord)]
        if op is Opcode.TEXLDP:
            w = np.asarray(s[3], cdt)
            with np.errstate(all="ignore"):
                coords = [np.broadcast_to(a.r(c / w).astype(cdt), (n,)) for c in coords]
        if self.texture is None:
            res = np.zeros((n, 4), cdt)
            res[:, 3] = 1
        else:
            lod = self._lod(coords, st)
            if op is Opcode.TEXLDB and _uses_lod(self.texture):
                bias = np.broadcast_to(s[3], (n,)).astype(np.float64)
                lod = bias if lod is None else lod + bias
            res = self.texture.sample(np.stack(coords, axis=-1), lod=lod, out_dtype=cdt)
        dst = st.temps[self.dst]
        with np.errstate(all="ignore"):
            for c in range(4):
                self.store(res[:, c], dst[c])

    def _lod(self, coords: list[np.ndarray], st: TileState) -> np.ndarray | None:
        tex = self.texture
        assert tex is not None  # a bound texture is looked up
        if st.quad is None or self.kind == "cube" or not _uses_lod(tex):
            return None
        du = quad_derivatives(np.asarray(coords[0], np.float64), st.quad)
        dv = quad_derivatives(np.asarray(coords[1], np.float64), st.quad)
        extra: dict[str, Any] = {}
        if self.kind == "volume":
            dw = quad_derivatives(np.asarray(coords[2], np.float64), st.quad)
            extra = dict(dwdx=dw[0], dwdy=dw[1], depth=tex.depth)
        return tex.lod_from_derivatives(du[0], dv[0], du[1], dv[1], tex.width, tex.height,
                                        **extra)


class KillOp(Step):
    """texkill: marks lanes killed; the program still runs to the end for every lane."""

    def __init__(self, index: int, ins: Instruction, plan: Plan, fmt: Format,
                 arith: Arith) -> None:
        super().__init__(index, ins, fmt, arith)
        self.readers = [make_reader(ins.srcs[0], (0, 1, 2, 3), plan.consts,
                                    reads=plan.input_reads)]

    def apply(self, st: TileState, srcs: list[Rows]) -> None:
        s = srcs[0]
        kill = (s[0] < 0) | (s[1] < 0) | (s[2] < 0) | (s[3] < 0)
        kill = np.broadcast_to(kill, (st.n,))
        st.killed = kill.copy() if st.killed is None else (st.killed | kill)
