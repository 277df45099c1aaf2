"""Kinds of deviation in a stability sweep: trace a few wrong lanes and name, with
``origins.ExactReplay``, the instruction where each deviation first jumps and the roundings
that fed it."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..ir import TEXTURE_LOOKUPS
from .frames import LOOKUP_OFFSETS, CoordinateProbe, exact_fraction, exact_frame, selected, window
from .origins import ExactReplay, describe, signature

if TYPE_CHECKING:
    from collections.abc import Collection

    from ..numerics.formats import Format
    from ..shader import Shader



# What the tracer reads of stability.Case and stability.SweepResult (stability imports this).
class Case(Protocol):
    @property
    def label(self) -> str: ...
    @property
    def precision(self) -> str | None: ...
    @property
    def profile(self) -> str | None: ...
    @property
    def fmt(self) -> Format | str: ...


class SweepResult(Protocol):
    @property
    def examples(self) -> dict[str, Any]: ...  # category -> lane indices

def _wrong_lookup(lookups, lane, dp, f, n, blend, offsets, case, stray: bool):
    """(index, frame, exact frame) of the first lookup the exact output uses whose frame is
    wrong at ``lane`` (for a stray lane: outside the boundary window, as ``classify`` counts)."""
    d = dp[lane:lane + 1]
    w = window(d, case.fmt)
    for j, (coords, o) in enumerate(zip(lookups, offsets)):
        used = o == 0 or (blend > 0 and ((o < 0 and f < 0.5) or (o > 0 and f > 0.5)))
        kj = int(exact_frame(d, n, o)[0])
        frame = int(selected(coords[lane:lane + 1], n)[0][0])
        if stray:
            bad = frame < int(exact_frame(d - w, n, o)[0]) or \
                frame > int(exact_frame(d + w, n, o)[0])
        else:
            bad = frame != kj
        if used and bad:
            return j, frame, kj
    return None, None, None


def trace_kinds(kinds: dict[tuple[str, str], dict[str, Any]], shader: Shader, res: SweepResult,
                dp: np.ndarray, uv: tuple[float, ...], n: int, blend: float, case: Case,
                lookups: list[np.ndarray],
                categories: Collection[str] = ("stray", "boundary")) -> None:
    """Add the deviation kinds of ``res``'s example lanes (of ``categories``) to ``kinds``
    (keyed by (category, signature))."""
    lanes = [(cat, int(i)) for cat, idx in res.examples.items() if cat in categories
             for i in idx]
    if not lanes:
        return
    pick = np.array([i for _, i in lanes])
    inputs = {"t0": np.broadcast_to(np.asarray(uv, np.float32), (pick.size, 2)),
              "t1": np.asarray(dp[pick], np.float32)[:, None]}
    constants = {"c0": (float(n), 0.0, 0.0, 0.0), "c1": (float(blend), 0.0, 0.0, 0.0)}
    run = shader.run(inputs=inputs, constants=constants, textures={"s0": CoordinateProbe()},
                     precision=case.precision, profile=case.profile,
                     trace=list(range(pick.size)))
    fmt = case.fmt if not isinstance(case.fmt, str) else "fp32"
    assert run.trace is not None  # the lanes were traced
    for t, (category, lane) in enumerate(lanes):
        records = [r for r in run.trace if r.lane == t]
        f = float(exact_fraction(dp[lane:lane + 1], n)[0])
        j, got, want = _wrong_lookup(lookups, lane, dp, f, n, blend, LOOKUP_OFFSETS, case,
                                     category == "stray")
        if j is None:  # cannot happen: a wrong row or column changes the frame number
            continue
        steps = [r.step for r in sorted(records, key=lambda r: r.step)
                 if shader.program.instructions[r.index].opcode in TEXTURE_LOOKUPS]
        replay = ExactReplay(shader, records,
                             {"t0": (float(uv[0]), float(uv[1]), 0.0, 1.0),
                              "t1": (float(dp[lane]), 0.0, 0.0, 1.0)}, constants, fmt)
        # the lookup's u and v come from the writers of its coordinate's .x and .y: explain
        # each, so a frame mixing a jumped column with an unjumped row shows as such
        u_root, v_root = replay.deps[(steps[j], 0)][:2]
        ju, ou = replay.explain([u_root], n)
        jv, ov = replay.explain([v_root], n)
        sig = f"u: {signature(ju, ou)}; v: {signature(jv, ov)}"
        jump = ju or jv
        entry = kinds.setdefault((category, sig), {
            "category": category, "signature": sig, "lanes": 0, "where": [],
            "example": {"n": n, "case": case.label, "blend": blend,
                        "dp": float(dp[lane]),
                        "dp_hex": f"0x{np.float32(dp[lane]).view(np.uint32):08x}",
                        "lookup_offset": LOOKUP_OFFSETS[j], "frame": got, "exact_frame": want,
                        "jump": describe(jump) if jump else None,
                        "jump_actual": jump.actual if jump else None,
                        "jump_exact": float(jump.exact) if jump and jump.exact is not None
                        else None}})
        entry["lanes"] += 1
        where = f"N={n} {case.label}"
        if where not in entry["where"]:
            entry["where"].append(where)
