"""The compiled engine: a run's arithmetic as numba kernels, bit-identical to numpy's.

``tile_runner(plan, engine, traced)`` replaces ``Plan.run_tile`` for a run: the schedule is
cut into segments (codegen.py), each maximal run of compiled arithmetic one branch of the
program's one generated function, and the steps between them (texture lookups, kill,
anything outside the subset) run as the numpy engine's own closures on the same registers.
Each segment knows which temp components a later step may read (``_with_live``), and
stores only those.  What ran where is in the
result's ``extra``: ``jit_steps`` (compiled), ``numpy_steps`` ([line, opcode, why] each),
or ``jit_declined`` (why the whole run stayed on numpy).  Nothing here imports numba until
a kernel is built.  Programs with per-lane flow (2_x, 3_0) keep the numpy engine's flow
walker, whose straight runs are cut the same way and run as segments of the one kernel
(flow.py).
"""
from __future__ import annotations

import importlib.util
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from functools import cache, lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ...diagnostics import UsageError
from ...ir import INSTRUCTIONS, Instruction, Register, RegisterFile, Role, components_read
from ..engine import CompiledOp
from ..texturing import KillOp, TextureOp
from . import flow, sampling, sm1, store
from .codegen import BLOCK, Rules, Segment, is_fp32, module_source, step_reason, writes
from .rounding import rounding_function
from .store import kernel_key, load_module
from .trace import Semantics

if TYPE_CHECKING:
    from ..engine import Plan
    from ..operands import TileState

__all__ = ["ENGINES", "JIT_ENGINE", "AUTO_LANES", "AUTO_WARM_LANES", "tile_runner", "available"]

ENGINES = ("numpy", "jit", "auto")
JIT_ENGINE = "interp-jit"   # RunResult.engine of a run with compiled kernels ("interp": numpy)
# engine="auto": the JIT saves about 20 % of the numpy engine's CPU time on the hologram
# (its lookups stay on numpy), and a fresh process paid about 2 s to import numba and load
# a cached kernel (benchmarks/jit.py, 2-core machine): worth it from about 32M lanes; a
# kernel already loaded in this process costs nothing more, worth it from a few tiles.
# (A kernel in the disk cache now loads in under 0.1 s without numba, store.py: the
# threshold for one on disk is yet to be measured again.)
AUTO_LANES = 1 << 25
AUTO_WARM_LANES = 1 << 16

TileRunner = Callable[["TileState"], None]
PART = 8192   # the fewest lanes worth handing to a thread


@cache
def _pool() -> ThreadPoolExecutor:
    """Threads for the kernels (they release the GIL): one per core."""
    return ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="ps2asm-jit")


def _parts(n: int) -> list[tuple[int, int]]:
    """[start, stop) ranges of a tile's lanes, one or a few per thread."""
    count = max(1, min(2 * (os.cpu_count() or 1), n // PART))
    bounds = [n * k // count for k in range(count + 1)]
    return list(zip(bounds, bounds[1:]))


def available() -> bool:
    """Whether numba can be imported (without importing it)."""
    return importlib.util.find_spec("numba") is not None


def check_engine(engine: object) -> str:
    if engine not in ENGINES:
        raise UsageError("engine", f"expected one of {', '.join(ENGINES)}, got {engine!r}")
    return str(engine)


def whole_run_reason(plan: Plan, traced: bool) -> str | None:
    """Why no part of this run can be compiled (None: some can)."""
    if traced:
        return "a trace was requested: traces are recorded by the numpy engine"
    if rounding_function(plan.reg_fmt) is None:
        return f"registers in {plan.reg_fmt.name}: no compiled rounding to it"
    if not available():
        return "numba is not installed"
    return None


def _temp_reads(ins: Instruction) -> set[tuple[Register, int]]:
    """The temp components a compiled instruction reads (matrix rows included)."""
    info = INSTRUCTIONS[ins.opcode]
    mask = ins.dst.mask.components if ins.dst is not None else (0, 1, 2, 3)
    out: set[tuple[Register, int]] = set()
    for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
        if src.register.file is not RegisterFile.TEMP:
            continue
        comps = components_read(info, k, mask)
        if role is Role.MATRIX:
            out.update((Register(RegisterFile.TEMP, src.register.index + r), p)
                       for r in range(info.matrix_rows) for p in comps)
        elif role in (Role.VALUE, Role.SCALAR):
            swz = src.swizzle.components
            out.update((src.register, swz[p]) for p in comps)
    return out


def _entry_reads(entry: Any) -> set[tuple[Register, int]]:
    """Every component of every temp a compiled lookup, kill or LOD pass names."""
    ins = entry.lookup.ins if isinstance(entry, sampling.LodPass) else entry.ins
    return {(opnd.register, c) for opnd in ins.srcs if opnd.register.file is RegisterFile.TEMP
            for c in range(4)}


def _with_live(segments: list[Segment], items: list[tuple[str, Any, int | None]],
               plan: Plan) -> list[Segment]:
    """The segments, each with the temp components a later step may read (``Segment.live``).
    Conservative where it is cheap to be: a numpy step of a kind known here may read every
    component of every temp it names (destination and matrix rows included), one of any
    other kind every temp (the segments before it keep all they write: live None), and a
    numpy step's write does not end a component's life (a compiled one's does)."""
    live: set[tuple[Register, int]] | None = set()
    if plan.sm1_pixel or plan.vs_1_1:
        # ps_1_x: r0 is the colour, read after the schedule (Plan.run_tile); SM1 segments
        # are jit/sm1.py's, whose writes ``writes`` (the SM2 trace) does not know
        live = None
    by_name = {seg.name: seg for seg in segments}
    out: dict[str, Segment] = {}
    for kind, thing, _ in reversed(items):
        if kind == "jit":
            seg = by_name[thing]
            out[thing] = replace(seg, live=None if live is None else frozenset(live))
            if live is not None:
                sems = list(seg.semantics)
                for ins in reversed(seg.instructions):
                    if not isinstance(ins, Instruction):   # a lookup, kill or LOD pass
                        live |= _entry_reads(ins)
                        continue
                    # compiled writes are unconditional: a write ends a component's life
                    sem = sems.pop()
                    assert ins.dst is not None
                    if ins.dst.register.file is RegisterFile.TEMP:
                        live -= {(ins.dst.register, c) for c in writes(ins, sem)}
                    live |= _temp_reads(ins)
        elif type(thing) not in (CompiledOp, TextureOp, KillOp):
            live = None
        elif live is not None:
            ins = thing.ins
            info = INSTRUCTIONS[ins.opcode]
            named = [(opnd.register, info.matrix_rows if role is Role.MATRIX else 1)
                     for opnd, role in zip(ins.srcs, info.roles)]
            if ins.dst is not None:
                named.append((ins.dst.register, 1))
            for reg, rows in named:
                if reg.file is RegisterFile.TEMP:
                    live.update((Register(RegisterFile.TEMP, reg.index + k), c)
                                for k in range(rows) for c in range(4))
    return [out[seg.name] for seg in segments]


@lru_cache(maxsize=256)
def _source_and_key(segments: tuple[Segment, ...], rules: Rules, inputs: tuple[Any, ...],
                    outputs: tuple[Any, ...], const_size: int, format_name: str,
                    profile_name: str, version: str,
                    writer: sm1.Sm1Writer | flow.FlowWriter | None = None
                    ) -> tuple[str, str]:
    """The generated module and its cache key (memoised: a program run again, for each
    frame say, is not generated and hashed again)."""
    source = module_source(segments, rules, inputs, outputs, const_size, writer)
    return source, kernel_key(source, format_name, profile_name, version)


def tile_runner(plan: Plan, engine: str, traced: bool
                ) -> tuple[TileRunner | None, dict[str, Any]]:
    """(a function running one tile, or None: use ``plan.run_tile``; the result's extra)."""
    if engine == "numpy":
        return None, {}
    extra: dict[str, Any] = {"engine_requested": engine}
    reason = whole_run_reason(plan, traced)
    if reason is not None:
        extra["jit_declined"] = reason
        return None, extra
    rules = Rules.of(plan.prof, plan.reg_fmt)
    inputs = list(plan.input_reads)
    outputs = list(plan.outputs)
    items: list[tuple[str, Any, int | None]] = []   # ("jit", segment name) / ("numpy", op, aL)
    segments: list[Segment] = []
    run: list[Any] = []
    sems: list[Semantics] = []
    storage = np.dtype(plan.cdt).name
    numpy_steps: list[list[Any]] = []
    jit_steps = 0
    # shader model 1 (jit/sm1.py): its own step rules and segment writer
    writer: sm1.Sm1Writer | flow.FlowWriter | None = \
        sm1.SM1_WRITER[bool(plan.sm1_pixel)] if sm1.applies(plan) else None
    sm1_steps = sm1.step_reasons(plan, rules, storage) if writer is not None else {}
    # per-lane flow (jit/flow.py): the walker's straight runs cut into segments (the
    # schedule is empty)
    layout = flow.FlowLayout(plan, rules, inputs, outputs) if plan.flow is not None else None
    if layout is not None:
        writer = flow.FLOW_WRITER
        segments, numpy_steps, jit_steps = layout.segments, layout.numpy_steps, layout.jit_steps

    def close() -> None:
        if run:
            segments.append(Segment(f"seg{len(segments)}", tuple(run), tuple(sems)))
            items.append(("jit", segments[-1].name, None))
            run.clear()
            sems.clear()

    holder: list[sampling.Resources] = []   # made once the segments are known
    for index, aL in plan.schedule:
        op = plan.ops[index]
        ins = op.ins
        if writer is None and isinstance(op, (TextureOp, KillOp)):
            why = sampling.lookup_reason(op, inputs, is_fp32(op.fmt) and storage == "float32")
            if why is None:
                entry = sampling.compiled_lookup(op, plan)
                if isinstance(entry, sampling.CompiledLookup) and entry.needs_pass:
                    close()   # the pass reads every lane's coordinates: a segment of its own
                    run.append(sampling.LodPass(entry))
                    close()
                    # then numpy's log2 of the pass's row (sampling.py's docstring)
                    items.append(("numpy", lambda st: holder[0].finish_lod(st), None))
                run.append(entry)
                jit_steps += 1
                continue
            close()
            items.append(("numpy", op, aL))
            numpy_steps.append([op.line, ins.opcode.value, why])
            continue
        if writer is not None:   # shader model 1: jit/sm1.py's rules
            why, sem = sm1_steps[index]
        else:
            sem = Semantics(op.kern, op.fmt, plan.prof, op.fmt is not plan.reg_fmt,
                            storage) if type(op) is CompiledOp and op.kern is not None else None
            why = step_reason(ins, op.fmt, outputs, inputs, rules, sem) if sem is not None \
                else f"{ins.opcode.value} runs on the numpy engine (not compiled yet)"
        if why is None:
            assert sem is not None   # step_reason admits only traced steps
            run.append(ins)
            sems.append(sem)
            jit_steps += 1
            continue
        close()
        items.append(("numpy", op, aL))
        numpy_steps.append([op.line, ins.opcode.value, why])
    close()
    if not segments:
        extra["jit_declined"] = "no instruction of the program is in the compiled subset"
        extra["numpy_steps"] = numpy_steps
        return None, extra
    if layout is None:   # flow segments store every temp they write (flow.py)
        segments = _with_live(segments, items, plan)
    table = np.ascontiguousarray(plan.consts.table, storage)
    source, key = _source_and_key(tuple(segments), rules, tuple(inputs), tuple(outputs),
                                  table.shape[0], plan.reg_fmt.name,
                                  str(getattr(plan.prof, "name", plan.prof)),
                                  store.ps2asm_version(), writer)
    lanes = plan.args.lanes
    if engine == "auto" and lanes < AUTO_LANES and not (
            store.is_loaded(key) and lanes >= AUTO_WARM_LANES):
        extra["jit_declined"] = f"auto: {lanes} lanes, under {AUTO_LANES} " \
            f"({AUTO_WARM_LANES} once this program's kernel is loaded)"
        return None, extra
    t0 = time.perf_counter()
    try:
        kernel, cached = load_module(source, key)
    except Exception as exc:   # numba's errors have no common base; the run goes on numpy
        extra["jit_declined"] = f"the kernel did not build: {type(exc).__name__}: " \
            f"{str(exc).splitlines()[0] if str(exc) else ''}"
        return None, extra
    extra.update(jit_key=key, jit_steps=jit_steps, numpy_steps=numpy_steps,
                 jit_file_cached=cached, jit_load_s=time.perf_counter() - t0)
    resources = sampling.Resources([e for seg in segments for e in seg.instructions], plan)
    holder.append(resources)
    names = [seg.name for seg in segments]
    calls: list[tuple[int | None, Any, int | None]] = [
        (names.index(item[1]), None, None) if item[0] == "jit" else (None, item[1], item[2])
        for item in items]
    # SM1: a numpy texture step that writes t# (its rows refreshed in the kernels' copy),
    # temps zeroed per tile (reads of unwritten r# give 0), r0 as the colour
    refresh = [sm1.input_written(op, inputs) if writer is not None and fn is None else None
               for fn, op, _ in calls]
    zero_temps = plan.unwritten_reads
    colour = sm1.colour_row(plan, outputs)
    buffers: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    blocks: list[np.ndarray] = []
    first = [True]
    arrays = flow.TileArrays()
    walker = layout.program(arrays) if layout is not None else None

    def run_tile(st: TileState) -> None:
        # the kernels take C-contiguous arrays only (one compiled signature, vector loops):
        # the tile's temps, inputs and outputs live in such buffers while it runs (the numpy
        # steps between kernels find them in the state too), the outputs copied back after
        n = st.n
        if n not in buffers:
            buffers.clear()   # tiles have one size but the last
            buffers[n] = (np.zeros((len(inputs), 4, n), storage),
                          np.zeros((st.temps.shape[0], 4, n), storage),
                          np.zeros((len(outputs), 4, n), storage))
        arr, temps, outs = buffers[n]
        if zero_temps:
            temps.fill(0)
        for k, reg in enumerate(inputs):
            for c, row in enumerate(st.inputs[reg]):
                if row is not None:
                    arr[k, c] = row
        given = {reg: st.outputs[reg] for reg in outputs}
        for k, reg in enumerate(outputs):
            outs[k] = given[reg]
            st.outputs[reg] = outs[k]
        st.temps = temps
        more = resources.arguments(st)
        t = time.perf_counter()
        parts = _parts(n)
        while len(blocks) < len(parts):   # a block buffer per concurrent call
            blocks.append(np.empty((kernel.slots, BLOCK), storage))
        if walker is not None:
            temps.fill(0)   # a lane may skip a register's only write: it reads 0
            more = more + arrays.bind(st)

        def launch(seg: int) -> None:
            if len(parts) == 1:
                kernel(seg, 0, n, temps, arr, table, outs, blocks[0], *more)
            else:
                list(_pool().map(lambda p, b: kernel(seg, p[0], p[1], temps, arr, table, outs,
                                                     b, *more), parts, blocks))
        arrays.launch = launch
        with np.errstate(all="ignore"):
            if walker is not None:
                walker.run(st)
            for (seg, op, aL), written in zip(calls, refresh):
                if seg is not None:
                    launch(seg)
                else:
                    st.aL = aL
                    op(st)
                    if written is not None:
                        for c, row in enumerate(st.inputs[inputs[written]]):
                            if row is not None:
                                arr[written, c] = row
        if colour is not None:
            outs[colour] = temps[0]
        resources.apply_kills(st)
        for k, reg in enumerate(outputs):
            given[reg][...] = outs[k]
            st.outputs[reg] = given[reg]
        if first[0]:   # the first tile's time (numba's import is in load_s)
            first[0] = False
            extra["jit_first_tile_s"] = time.perf_counter() - t
    return run_tile, extra
