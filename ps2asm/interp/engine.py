"""The SIMD engine: a validated program compiled to closures, run over tiles of lanes.

One run: resolve the static flow into a schedule (flow.py), compile each instruction once
into a closure (source readers, kernel, saturate + round + masked write), then for each tile
of lanes load the inputs (rounded to their register format), run the schedule, and copy the
outputs out.  Tiles hold whole even row pairs when the lanes form an image (H, W) so that
2x2 quads stay together for texture derivatives, and their size keeps the working set of
registers under ``TILE_BUDGET`` bytes whatever the lane count.

Precision: every register write rounds to the destination's format: ps registers in
``profile.full``, ``_pp`` instructions in ``profile.partial`` when ``profile.honour_partial``
(their sources are rounded to that format as they are read), vs registers in
``profile.vertex``.  All arithmetic runs in one compute dtype per run, the widest
``compute_dtype`` of the formats involved (one elementary op then a round is correctly
rounded in it), except that fp24 (``kernels.float32_repairs``) runs in float32 and
recomputes in float64 only the lanes where a float32 step landed exactly on an fp24
midpoint (``Repair``): the results are those of the float64 engine, bit for bit.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..ir import (
    INSTRUCTIONS,
    TEXTURE_LOOKUPS,
    Instruction,
    Opcode,
    Profile,
    Register,
    RegisterFile,
    Role,
    Trait,
    components_read,
    profile_limits,
    register_count,
)
from ..ir.profiles import SM3_2X
from .divergent import FlowProgram
from .flow import FLOW_OPCODES, schedule
from .kernels import KERNELS, VS_1_1_FORMS, Arith, Kernel, float32_repairs, mova_round, saturate
from .lanes import load_input
from .operands import (
    ConstantFile,
    Reader,
    Rows,
    TileState,
    make_reader,
    matrix_reader,
    plain_store,
    relative_output_rows,
    rounding_store,
)
from .sm1_arith import (
    COLOR_OUT,
    CoIssue,
    clamp_color,
    clamp_constants,
    is_sm1_pixel,
    modified_reader,
    mova_floor,
    needs_modifying,
    shifted,
)
from .sm1_texture import StageContext, build_step, extra_outputs, runs_here
from .stages import PS_1_X
from .step import Step
from .texturing import KillOp, TextureOp

if TYPE_CHECKING:
    from ..numerics.formats import Format
    from ..numerics.profiles import HardwareProfile
    from .inputs import RunArguments, Shader
    from .trace import Tracer

Write = Callable[[TileState, list[Rows]], None]

TILE_BUDGET = 24 << 20  # bytes of register state per tile
MIN_TILE, MAX_TILE = 1024, 1 << 16


def _identity(x: np.ndarray) -> np.ndarray:
    return x


class Repair:
    """Float32 steps of a ``float32_repairs`` format that landed on a midpoint: those lanes
    are recomputed by the same kernel in float64 (what the float64 engine computes).

    Results with few significant bits (exact products of short values, say) sit on
    midpoints often; an instruction that has needed many lanes recomputed runs in
    float64 from then on (``always``): gathering lanes would cost more than that."""

    MANY = 1 / 32   # the fraction of a tile's lanes beyond which float64 is cheaper

    def __init__(self, kern: Kernel, wide_arith: Arith, mask: Sequence[int], sat: bool) -> None:
        self.kern = kern
        self.wide = wide_arith
        self.mask = mask
        self.sat = sat
        self.always = False

    def __call__(self, arith: Arith, srcs: list[Rows], finals: list[tuple[int, Any]], n: int
                 ) -> tuple[np.ndarray | None, dict[int, np.ndarray]] | None:
        """(lane indices or None for all lanes, {component: rounded values}), or None when
        no lane needs it."""
        hit = arith.hits
        for _, v in finals:
            h = arith.midpoints(v)
            if h is not None:
                hit = h if hit is None else (hit | h)
        if hit is None:
            return None
        hit = np.broadcast_to(hit, (n,))
        count = np.count_nonzero(hit)
        if count > self.MANY * n:
            self.always = True
            idx = None
        else:
            idx = np.flatnonzero(hit)
        with np.errstate(all="ignore"):
            vals = self.kern(self.wide, _lanes_of(srcs, idx, n), self.mask)
            fmt = arith.fmt
            fixed: dict[int, np.ndarray] = {}
            for c in self.mask:
                v = vals[c]
                if v is None:
                    continue
                v = np.broadcast_to(np.asarray(v, np.float64), (n,) if idx is None else idx.shape)
                fixed[c] = fmt.round(saturate(v) if self.sat else v)
        return idx, fixed


def _lanes_of(srcs: Any, idx: np.ndarray | None, n: int) -> Any:  # nested lists of rows
    """The sources at lanes ``idx`` (None: all), in float64 (uniform values stay (1,))."""
    if srcs is None:
        return None
    if isinstance(srcs, list):
        return [_lanes_of(s, idx, n) for s in srcs]
    a = np.asarray(srcs, np.float64)
    return a[idx] if idx is not None and a.ndim and a.shape[0] == n else a


class CompiledOp(Step):
    """An arithmetic instruction: ``write(state, sources)`` computes and stores the result."""

    def __init__(self, index: int, ins: Instruction, fmt: Format, arith: Arith,
                 readers: list[Reader], write: Write,
                 dst_rows: Callable[[TileState], np.ndarray | None] | None = None,
                 kern: Kernel | None = None) -> None:
        super().__init__(index, ins, fmt, arith)
        self.readers = readers
        self.write = write
        self.dst_rows = dst_rows  # state -> (4, n) of the destination register (trace)
        self.kern = kern          # the kernel write() runs (the compiled engine traces it)

    def apply(self, st: TileState, srcs: list[Rows]) -> None:
        self.write(st, srcs)


class Plan:
    """Everything about one run that does not depend on the tile."""

    def __init__(self, shader: Shader, prof: HardwareProfile,
                 formats: tuple[Format, Format, Format], args: RunArguments) -> None:
        assert shader.info is not None  # run() checks that the shader was validated
        self.shader = shader
        self.info = shader.info
        self.prof = prof
        self.is_pixel = shader.profile.is_pixel
        self.full, self.partial, self.vertex = formats
        self.reg_fmt = self.full if self.is_pixel else self.vertex
        # shader model 1 (sm1_arith.py): ps_1_x registers in the profile's ps_1_x format
        self.sm1_pixel = is_sm1_pixel(shader.profile)
        self.vs_1_1 = shader.profile is Profile.VS_1_1
        if self.sm1_pixel:
            self.reg_fmt = prof.model_format("ps", True)
        used = [self.reg_fmt] + ([self.partial] if self.is_pixel and prof.honour_partial else [])
        self.cdt = np.result_type(*[np.dtype(np.float32) if float32_repairs(f) else
                                    np.dtype(f.compute_dtype) for f in used])
        self.out_dtype = np.dtype(np.float64) if self.cdt == np.float64 and \
            np.dtype(self.reg_fmt.dtype) == np.float64 else np.dtype(np.float32)
        self.args = args
        self.instructions = shader.program.instructions
        self.consts = ConstantFile(self._constant_table())
        self.temp_count = max(self.info.temps, default=-1) + 1
        # SM1 (ps_1_x and vs_1_1): the validator accepts reads of unwritten temps (Wine's
        # vs_1_1 "add r0, r0, r1"), so every r# exists and an unwritten one reads 0
        self.unwritten_reads = self.sm1_pixel or shader.profile is Profile.VS_1_1
        if self.unwritten_reads:
            self.temp_count = register_count(shader.profile, RegisterFile.TEMP)
        self.outputs = [COLOR_OUT] if self.sm1_pixel else \
            sorted(set(self.info.outputs_written) | self._relative_outputs())
        self._pairs: dict[int, CoIssue] = {}  # co-issued pairs by their second half
        # ps_1_x: texture stages (sm1_texture.py), and texdepth's oDepth
        self.stages: StageContext | None = None
        if shader.profile in PS_1_X:
            self.stages = StageContext(self, shader.profile)
            self.outputs = sorted(set(self.outputs) | extra_outputs(shader.program))
        ints = dict(args.ints)
        bools = dict(args.bools)
        for reg, d in self.info.definitions.items():
            if reg.file is RegisterFile.CONST_INT:
                ints[reg.index] = tuple(int(v) for v in d.values)
            elif reg.file is RegisterFile.CONST_BOOL:
                bools[reg.index] = bool(d.values[0])
        self.ops: dict[int, Step] = {}
        # Register -> components some executed instruction reads
        self.input_reads: dict[Register, set[int]] = {}
        # SM2 flow is static: one schedule per run.  The later models branch per lane.
        self.dynamic = shader.profile in SM3_2X
        self.flow: FlowProgram | None = None
        self.schedule: list[tuple[int, int | None]] = []
        if self.dynamic:
            self._relative_inputs()
            for index, ins in enumerate(self.instructions):
                if ins.opcode not in FLOW_OPCODES:
                    self.ops[index] = self._compile(index, ins)
            self.flow = FlowProgram(self.instructions, self.ops, ints, bools, self.consts,
                                    self.input_reads,
                                    # 4: the deepest any 2_x caps or 3_0 allow; the
                                    # validator checks the program's own limit
                                    max(profile_limits(shader.profile).call_depth, 4))
        else:
            self.schedule = schedule(self.instructions, ints, bools)
            for index in sorted({i for i, _ in self.schedule}):
                self.ops[index] = self._compile(index, self.instructions[index])
        self._buffers: tuple[np.ndarray, dict[Register, np.ndarray]] | None = None

    def _relative_outputs(self) -> set[Register]:
        """Every declared output of a file some o[aL + n] / o[a0.x + n] writes."""
        files = {ins.dst.register.file for ins in self.instructions
                 if ins.dst is not None and ins.dst.relative is not None}
        if not files:
            return set()
        return {d.register for d in self.shader.program.declarations
                if d.register.file in files}

    def _relative_inputs(self) -> None:
        """v[aL + n] / v[a0.x + n] can read any declared input: load them all."""
        files = {s.register.file for ins in self.instructions for s in ins.srcs
                 if s.relative is not None and s.register.file in
                 (RegisterFile.INPUT, RegisterFile.TEXCOORD)}
        for reg in self.info.inputs:
            if reg.file in files:
                self.input_reads.setdefault(reg, set()).update(range(4))

    # -- constants -------------------------------------------------------------------------
    def _constant_table(self) -> np.ndarray:
        size = register_count(self.shader.profile, RegisterFile.CONST)
        table = np.zeros((size, 4), np.float64)
        for i, vals in self.args.floats.items():
            table[i] = vals
        for reg, d in self.info.definitions.items():
            if reg.file is RegisterFile.CONST:
                table[reg.index] = [float(v) for v in d.values]
        if self.sm1_pixel:
            table = clamp_constants(table, self.prof.constant_clamp)
        with np.errstate(all="ignore"):
            if not float32_repairs(self.reg_fmt):
                table = table.astype(self.cdt)   # (a repaired format rounds from float64)
            return np.asarray(self.reg_fmt.round(table), self.cdt)

    # -- compile ---------------------------------------------------------------------------
    def _format_of(self, ins: Instruction) -> Format:
        if self.is_pixel and ins.partial and self.prof.honour_partial:
            return self.partial
        return self.reg_fmt

    def _compile(self, index: int, ins: Instruction) -> Step:
        info = INSTRUCTIONS[ins.opcode]
        fmt = self._format_of(ins)
        arith = Arith(fmt, self.prof, self.cdt)
        arith.comparison = ins.comparison
        narrow = arith.r if fmt is not self.reg_fmt else None
        if self.stages is not None and runs_here(ins, self.shader.profile):
            return build_step(index, ins, self.stages, fmt, arith)
        if ins.opcode in TEXTURE_LOOKUPS:
            return TextureOp(index, ins, self, fmt, arith)
        if ins.opcode is Opcode.TEXKILL:
            return KillOp(index, ins, self, fmt, arith)
        mask = ins.dst.mask.components if ins.dst is not None else ()
        readers: list[Reader] = []
        for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
            if role is Role.MATRIX:
                readers.append(matrix_reader(src, info.matrix_rows, components_read(info, k, mask),
                                             self.consts, narrow, self.input_reads))
            elif role in (Role.VALUE, Role.SCALAR, Role.KILL) and self.sm1_pixel and \
                    needs_modifying(src):
                readers.append(modified_reader(src, components_read(info, k, mask),
                                               self.consts, fmt.round, self.cdt,
                                               self.input_reads))
            elif role in (Role.VALUE, Role.SCALAR, Role.KILL):
                readers.append(make_reader(src, components_read(info, k, mask), self.consts,
                                           narrow, self.input_reads))
            else:
                readers.append(lambda st: [None] * 4)
        kern = KERNELS[ins.opcode]
        if self.vs_1_1:
            kern = VS_1_1_FORMS.get(ins.opcode, kern)
        kern = shifted(kern, ins.shift)
        if ins.dst is None:
            return CompiledOp(index, ins, fmt, arith, readers, lambda st, srcs: None, None,
                              kern)
        write, rows = self._writer(index, ins, fmt, mask, kern, arith)
        return CompiledOp(index, ins, fmt, arith, readers, write, rows, kern)

    def _writer(self, index: int, ins: Instruction, fmt: Format, mask: tuple[int, ...],
                kern: Kernel, arith: Arith
                ) -> tuple[Write, Callable[[TileState], np.ndarray | None]]:
        assert ins.dst is not None  # _compile gives only writing instructions a writer
        reg = ins.dst.register
        sat = ins.saturate
        aliased = any(s.register == reg for s in ins.srcs)
        selecting = INSTRUCTIONS[ins.opcode].exact_result and fmt is self.reg_fmt and \
            not ins.shift
        # the result is one of the (already rounded) source values, its negation or 0/1
        # (and _sat of such a value is too): rounding again would change nothing
        rnd: Callable[[np.ndarray], np.ndarray] = _identity if selecting else fmt.round
        store: Callable[[np.ndarray, np.ndarray], None] = \
            plain_store if selecting else rounding_store(fmt, self.cdt)
        repair = None
        if arith.repair and not selecting:
            # mova ignores _sat (the address register is an integer)
            repair = Repair(kern, Arith(fmt, self.prof, np.float64), mask,
                            sat and reg.file is not RegisterFile.ADDR)
        if reg.file is RegisterFile.PREDICATE:
            def write_p0(st: TileState, srcs: list[Rows]) -> None:
                vals = kern(arith, srcs, mask)
                if st.p0 is None:
                    st.p0 = np.zeros((4, st.n), bool)
                for c in mask:
                    st.p0[c][...] = vals[c]
            return write_p0, (lambda st: st.p0)
        if ins.dst.relative is not None:
            return self._relative_writer(ins, mask, kern, arith, rnd), (lambda st: None)
        # vs_1_1 has no mova: its mov a0.x floors (sm1_arith.mova_floor)
        to_a0 = mova_floor if self.vs_1_1 else mova_round
        if reg.file is RegisterFile.ADDR:
            def write_a0(st: TileState, srcs: list[Rows]) -> None:
                arith.hits = None
                vals = kern(arith, srcs, mask)
                if st.a0 is None:
                    st.a0 = np.zeros((4, st.n), np.int32)
                finals = [(c, vals[c]) for c in mask]
                fix = repair(arith, srcs, finals, st.n) if repair is not None else None
                for c, v in finals:
                    st.a0[c][...] = to_a0(rnd(v))
                if fix is not None:
                    idx = Ellipsis if fix[0] is None else fix[0]
                    for c, v in fix[1].items():
                        st.a0[c][idx] = to_a0(v)
            return write_a0, (lambda st: st.a0)
        rows_of = self._rows_of(reg)
        shown = rows_of
        # a co-issued pair (sm1_arith.CoIssue): the first half writes a scratch copy, which
        # the second half commits after its own write
        following = self.instructions[index + 1] if index + 1 < len(self.instructions) \
            else None
        if following is not None and following.coissue:
            pair = self._pairs[index + 1] = CoIssue(rows_of, mask)
            rows_of, shown = pair.rows, pair.peek
        commit = self._pairs[index].commit if ins.coissue and index in self._pairs else None
        quads = Trait.DERIVATIVE in INSTRUCTIONS[ins.opcode].traits

        def write(st: TileState, srcs: list[Rows]) -> None:
            a = arith
            if repair is not None and repair.always:
                a, srcs = repair.wide, _lanes_of(srcs, None, st.n)
            if quads:
                a.quad = st.quad
            arith.hits = None
            vals = kern(a, srcs, mask)
            dst = rows_of(st)
            if aliased:
                vals = [v.copy() if v is not None and np.may_share_memory(v, dst) else v
                        for v in vals]
            with np.errstate(all="ignore"):
                finals = [(c, saturate(vals[c]) if sat else vals[c]) for c in mask
                          if vals[c] is not None]
                fix = repair(arith, srcs, finals, st.n) if repair is not None and a is arith \
                    else None
                for c, v in finals:
                    store(v, dst[c])
                if fix is not None:
                    idx = Ellipsis if fix[0] is None else fix[0]
                    for c, v in fix[1].items():
                        dst[c][idx] = v
            if commit is not None:
                commit(st)
        return write, shown

    def _relative_writer(self, ins: Instruction, mask: tuple[int, ...], kern: Kernel,
                         arith: Arith, rnd: Callable[[np.ndarray], np.ndarray]) -> Write:
        """o[aL + n] / o[a0.x + n] (vs_3_0): the result goes to the output the index names,
        per lane for a0; an index naming no written output writes nothing."""
        assert ins.dst is not None and ins.dst.relative is not None  # _writer checked
        rel = ins.dst.relative
        targets = relative_output_rows(ins.dst.register, rel.register, rel.component)
        sat = ins.saturate
        wide = Arith(arith.fmt, self.prof, np.float64) if arith.repair else None

        def write(st: TileState, srcs: list[Rows]) -> None:
            a = arith
            if wide is not None:   # a repaired format: compute as the float64 engine does
                a, srcs = wide, _lanes_of(srcs, None, st.n)
            a.hits = None
            vals = kern(a, srcs, mask)
            finals = {c: np.broadcast_to(rnd(saturate(vals[c]) if sat else vals[c]), (st.n,))
                      for c in mask if vals[c] is not None}
            for rows, lanes in targets(st):
                for c, v in finals.items():
                    if lanes is None:
                        rows[c][...] = v
                    else:
                        np.copyto(rows[c], v, where=lanes)
        return write

    def _rows_of(self, reg: Register) -> Callable[[TileState], np.ndarray]:
        if reg.file is RegisterFile.TEMP:
            i = reg.index
            return lambda st: st.temps[i]
        return lambda st: st.outputs[reg]

    # -- tiles -----------------------------------------------------------------------------
    def tiles(self) -> Iterator[tuple[int, int, tuple[int, int] | None]]:
        """(first lane, lane count, quad shape or None) for each tile."""
        lead = self.args.lead
        n = self.args.lanes
        per_lane = (self.temp_count + len(self.info.inputs) + len(self.outputs) + 8) * 4 * \
            self.cdt.itemsize
        size = int(min(MAX_TILE, max(MIN_TILE, TILE_BUDGET // max(per_lane, 1))))
        if len(lead) == 2 and lead[1] > 0:
            h, w = lead
            rows = max(2, (size // w) // 2 * 2)
            starts = list(range(0, h, rows))
            if len(starts) > 1 and h - starts[-1] == 1:
                starts.pop()  # a lone last row joins the tile above, for its y derivative
            bounds = starts + [h]
            for a, b in zip(bounds, bounds[1:]):
                yield a * w, (b - a) * w, (b - a, w)
            return
        for s in range(0, n, size):
            yield s, min(size, n - s), None

    def load_inputs(self, start: int, count: int,
                    quad: tuple[int, int] | None) -> dict[Register, Rows]:
        out: dict[Register, Rows] = {}
        for reg, comps in self.input_reads.items():
            dcl = self.info.inputs.get(reg)
            fmt = self.reg_fmt
            if self.is_pixel and dcl is not None and dcl.partial and self.prof.honour_partial:
                fmt = self.partial
            # ps_3_0's v# are general interpolators, not the 8-bit colour inputs of SM2
            color = self.is_pixel and reg.file is RegisterFile.INPUT and \
                self.prof.color_input_bits == 8 and self.shader.profile != "ps_3_0"
            arr = self.args.inputs.get(reg)
            if self.sm1_pixel and reg.file is RegisterFile.INPUT and arr is not None:
                arr = clamp_color(arr)   # ps_1_x colour registers hold [0, 1]
            out[reg] = load_input(arr, self.args.lead, start, count, quad, fmt, self.cdt,
                                  color, comps)
        return out

    def new_state(self, start: int, count: int, quad: tuple[int, int] | None,
                  zero_temps: bool = False,
                  outputs: dict[Register, np.ndarray] | None = None) -> TileState:
        """The register state of one tile.  One set of buffers serves every tile (fresh
        multi-megabyte arrays would cost a page fault per 4 KiB each time).  Temps are not
        cleared: validation guarantees that no temp component is read before it is written
        (rule uninitialized-temp, never relaxed), so only a trace, which shows whole
        registers, sees them (``zero_temps``).  Outputs are zeroed once, when allocated:
        every tile writes the same rows in full (the schedule is static), and the rows it
        never writes stay 0, which is what the result reports for them.  ``outputs``:
        (4, count) views of the result (zeroed) to use instead of buffers, per register."""
        if self._buffers is None or self._buffers[0].shape[-1] < count:
            self._buffers = (np.empty((self.temp_count, 4, count), self.cdt),
                             {reg: np.zeros((4, count), self.cdt) for reg in self.outputs})
        temps = self._buffers[0][:, :, :count]
        # per-lane flow: a lane may skip the only write of a temp or an output; SM1: the
        # SM1 validator does not reject reads of unwritten temps: they read 0, not a
        # previous tile's values
        if zero_temps or self.dynamic or self.unwritten_reads:
            temps.fill(0)
        given = outputs or {}
        outputs = {reg: given[reg] if reg in given else b[:, :count]
                   for reg, b in self._buffers[1].items()}
        if self.stages is not None:
            self.stages.begin(start, count, quad)
        if self.dynamic:
            for reg, rows in outputs.items():
                if reg not in given:
                    rows.fill(0)
        return TileState(count, temps, self.load_inputs(start, count, quad), outputs, quad)

    def run_tile(self, st: TileState, tracer: Tracer | None = None) -> None:
        # inf/NaN arithmetic is the subject matter here, not an error: no numpy warnings
        with np.errstate(all="ignore"):
            self._run_tile(st, tracer)
            if self.sm1_pixel and 0 in self.info.temps:
                st.outputs[COLOR_OUT][...] = st.temps[0]   # ps_1_x: r0 is the colour

    def _run_tile(self, st: TileState, tracer: Tracer | None) -> None:
        if self.flow is not None:
            self.flow.run(st, tracer)
        else:
            self._run_schedule(st, tracer)

    def _run_schedule(self, st: TileState, tracer: Tracer | None) -> None:
        ops = self.ops
        if tracer is None:
            for index, aL in self.schedule:
                st.aL = aL
                ops[index](st)
            return
        for step, (index, aL) in enumerate(self.schedule):
            st.aL = aL
            op = ops[index]
            srcs = op.read(st)
            captured = tracer.capture(op, st, srcs)
            op.apply(st, srcs)
            tracer.record(step, op, st, captured, aL)
