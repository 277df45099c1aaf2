"""Per-lane instruction traces: what every executed instruction read and wrote.

A record holds the instruction text (the printer's canonical form), its source line, the
destination register before and after, and each source as the instruction read it (after
swizzle and negate; ``None`` for components it does not consume), all in the format the
instruction ran in, with the values also as hex bit patterns of that format.

Sources are shown by result position (column i is what feeds the destination's component i),
except the scalar source of a replicate op (``rcp``, ``rsq``, ``exp``, ...): it feeds every
component, so its one value is shown in the column of the register component it reads
(``rcp r3.x, c0.y`` shows c0's y, in the y column).
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..ir import INSTRUCTIONS, format_src
from ..numerics.formats import bits_of

if TYPE_CHECKING:
    from .operands import Rows, TileState
    from .step import Step

# 4 components, a float or None each (None: not read / not shown)
LaneValues = tuple[float | None, ...]
# what capture() hands record(): per traced lane, the destination before and the sources
Captured = tuple[dict[int, 'LaneValues | None'], dict[int, tuple['SourceValue', ...]]]


def bits_hex(value: float | None, fmt: Any) -> str:
    """The bit pattern of ``value`` in ``fmt``: the format's own bits where numerics offers
    them (fp24, fp16), float32 bits for fp32 and float64 bits for the float64 reference."""
    if value is None:
        return "-"
    name = getattr(fmt, "name", "fp32")
    if name not in ("fp32", "ref"):
        b = int(np.asarray(bits_of(np.asarray([value]), fmt)).reshape(-1)[0])
        width = 1 + int(fmt.mantissa_bits) + int(fmt.exponent_bits)
        return f"0x{b:0{(width + 3) // 4}x}"
    if np.dtype(getattr(fmt, "dtype", np.float32)) == np.float64:
        return "0x" + np.float64(value).tobytes()[::-1].hex()
    return "0x" + np.float32(value).tobytes()[::-1].hex()


@dataclass(frozen=True)
class SourceValue:
    text: str                          # the operand as written (canonical)
    values: LaneValues                 # 4 floats or None per component
    hex: tuple[str, ...]               # their bit patterns


@dataclass(frozen=True)
class TraceRecord:
    lane: int                          # index into the flattened lead shape
    step: int                          # position in the executed sequence
    index: int                         # instruction index in the program
    text: str
    line: int | None
    format: str                        # the format the instruction ran in
    dst: str | None
    before: LaneValues | None          # destination's 4 components before (None: no dst)
    after: LaneValues | None
    sources: tuple[SourceValue, ...]
    before_hex: tuple[str, ...] | None = None
    after_hex: tuple[str, ...] | None = None
    aL: int | None = None
    killed: bool = False               # the lane is killed after this instruction


class Tracer:
    """Collects records for the traced lanes that fall in the current tile."""

    def __init__(self, lanes: list[int]) -> None:
        self.lanes = lanes
        self.records: list[TraceRecord] = []
        self.local: list[tuple[int, int]] = []  # (global lane, index in tile)

    def enter_tile(self, start: int, count: int) -> bool:
        self.local = [(g, g - start) for g in self.lanes if start <= g < start + count]
        return bool(self.local)

    @staticmethod
    def _lane_values(rows: np.ndarray | None, i: int) -> LaneValues | None:
        if rows is None:
            return None
        out = []
        for c in range(4):
            r = rows[c]
            out.append(float(r[i] if r.shape[0] > 1 else r[0]))
        return tuple(out)

    def capture(self, op: Step, st: TileState, srcs: list[Rows]) -> Captured:
        """Destination and sources of the traced lanes, taken before the instruction writes."""
        rows = op.dst_rows(st) if op.dst_rows is not None else None
        before = {g: self._lane_values(rows, i) if rows is not None else None
                  for g, i in self.local}
        sources: dict[int, tuple[SourceValue, ...]] = {}
        info = INSTRUCTIONS.get(op.ins.opcode)
        for g, i in self.local:
            per = []
            for k, (src, vals) in enumerate(zip(op.ins.srcs, srcs)):
                if vals and isinstance(vals[0], list):  # a macro's matrix rows: show the first
                    vals = vals[0]
                lane_vals = tuple(None if v is None else float(np.broadcast_to(v, (st.n,))[i])
                                  for v in (vals or [None] * 4))
                if info is not None and k < len(info.reads) and info.reads[k] == "scalar":
                    lane_vals = _in_read_column(lane_vals, src.swizzle.scalar_component)
                per.append(SourceValue(format_src(src), lane_vals,
                                       tuple(bits_hex(v, op.fmt) for v in lane_vals)))
            sources[g] = tuple(per)
        return before, sources

    def record(self, step: int, op: Step, st: TileState, captured: Captured,
               aL: int | None) -> None:
        before, sources = captured
        rows = op.dst_rows(st) if op.dst_rows is not None else None
        ins = op.ins
        def hexes(vs: LaneValues | None) -> tuple[str, ...] | None:
            return None if vs is None else tuple(bits_hex(v, op.fmt) for v in vs)
        for g, i in self.local:
            killed = bool(st.killed[i]) if st.killed is not None else False
            after = self._lane_values(rows, i) if rows is not None else None
            self.records.append(TraceRecord(
                lane=g, step=step, index=op.index, text=op.text, line=op.line,
                format=getattr(op.fmt, "name", "?"),
                dst=str(ins.dst.register) + str(ins.dst.mask) if ins.dst is not None else None,
                before=before[g], after=after, sources=sources[g],
                before_hex=hexes(before[g]), after_hex=hexes(after), aL=aL, killed=killed))


def _in_read_column(values: LaneValues, component: int) -> LaneValues:
    """A scalar source's one value (the last swizzled position) moved to the column of the
    register component it was read from."""
    out: list[float | None] = [None] * 4
    out[component] = values[3]
    return tuple(out)


def _num(v: float | None) -> str:
    return "-" if v is None else f"{v:.7g}"


def format_trace(records: Iterable[TraceRecord]) -> str:
    """A plain-text table: one block per executed instruction and lane."""
    lines = []
    for r in sorted(records, key=lambda r: (r.lane, r.step)):
        where = f"line {r.line}" if r.line is not None else "line ?"
        head = f"lane {r.lane} step {r.step:>3} [{where}, {r.format}]  {r.text}"
        if r.aL is not None:
            head += f"   (aL = {r.aL})"
        if r.killed:
            head += "   [killed]"
        lines.append(head)
        for s in r.sources:
            vals = ", ".join(_num(v) for v in s.values)
            bits = " ".join(s.hex)
            lines.append(f"    src {s.text:<14} ({vals})  {bits}")
        if r.dst is not None and r.before is not None and r.after is not None:
            lines.append(f"    {r.dst:<18} before ({', '.join(_num(v) for v in r.before)})")
            after_hex = " ".join(r.after_hex or ())
            after = ", ".join(_num(v) for v in r.after)
            lines.append(f"    {'':<18} after  ({after})  {after_hex}")
    return "\n".join(lines)
