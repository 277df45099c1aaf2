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
rounded in it).
"""
from __future__ import annotations

import numpy as np

from ..ir import INSTRUCTIONS, Opcode, RegisterFile, Role, TEXTURE_LOOKUPS, components_read
from ..ir import format_instruction
from .flow import schedule
from .kernels import KERNELS, Arith, mova_round, saturate
from .operands import ConstantFile, TileState, make_reader, matrix_reader
from .texturing import TextureOp, KillOp

TILE_BUDGET = 24 << 20  # bytes of register state per tile
# instructions whose result is a source value, its negation or a constant 0/1
SELECTING = frozenset({Opcode.MOV, Opcode.ABS, Opcode.MIN, Opcode.MAX, Opcode.CMP,
                       Opcode.SLT, Opcode.SGE, Opcode.SGN})


def _identity(x):
    return x
MIN_TILE, MAX_TILE = 1024, 1 << 16


class CompiledOp:
    """One instruction: ``read`` gives its sources, ``apply`` computes and writes."""

    def __init__(self, index, ins, fmt, arith, readers, write, dst_rows=None):
        self.index = index
        self.ins = ins
        self.text = format_instruction(ins)
        self.line = ins.span.line if ins.span is not None else None
        self.fmt = fmt
        self.arith = arith
        self.readers = readers
        self.write = write
        self.dst_rows = dst_rows  # state -> (4, n) of the destination register (trace)

    def read(self, st):
        return [r(st) for r in self.readers]

    def apply(self, st, srcs):
        self.write(st, srcs)

    def __call__(self, st):
        self.write(st, [r(st) for r in self.readers])


class Plan:
    """Everything about one run that does not depend on the tile."""

    def __init__(self, shader, prof, formats, args):
        self.shader = shader
        self.info = shader.info
        self.prof = prof
        self.is_pixel = shader.profile.is_pixel
        self.full, self.partial, self.vertex = formats
        self.reg_fmt = self.full if self.is_pixel else self.vertex
        used = [self.reg_fmt] + ([self.partial] if self.is_pixel and prof.honour_partial else [])
        self.cdt = np.result_type(*[np.dtype(f.compute_dtype) for f in used])
        self.out_dtype = np.dtype(np.float64) if self.cdt == np.float64 and \
            np.dtype(self.reg_fmt.dtype) == np.float64 else np.dtype(np.float32)
        self.args = args
        self.instructions = shader.program.instructions
        self.consts = ConstantFile(self._constant_table())
        self.temp_count = max(self.info.temps, default=-1) + 1
        self.outputs = sorted(self.info.outputs_written)
        ints = dict(args.ints)
        bools = dict(args.bools)
        for reg, d in self.info.definitions.items():
            if reg.file is RegisterFile.CONST_INT:
                ints[reg.index] = tuple(int(v) for v in d.values)
            elif reg.file is RegisterFile.CONST_BOOL:
                bools[reg.index] = bool(d.values[0])
        self.schedule = schedule(self.instructions, ints, bools)
        self.ops = {}
        for index in sorted({i for i, _ in self.schedule}):
            self.ops[index] = self._compile(index, self.instructions[index])
        self._buffers = None

    # -- constants -------------------------------------------------------------------------
    def _constant_table(self):
        size = 32 if self.is_pixel else 256
        table = np.zeros((size, 4), np.float64)
        for i, vals in self.args.floats.items():
            table[i] = vals
        for reg, d in self.info.definitions.items():
            if reg.file is RegisterFile.CONST:
                table[reg.index] = [float(v) for v in d.values]
        with np.errstate(all="ignore"):
            return np.asarray(self.reg_fmt.round(table.astype(self.cdt)), self.cdt)

    # -- compile ---------------------------------------------------------------------------
    def _format_of(self, ins):
        if self.is_pixel and ins.partial and self.prof.honour_partial:
            return self.partial
        return self.reg_fmt

    def _compile(self, index, ins):
        info = INSTRUCTIONS[ins.opcode]
        fmt = self._format_of(ins)
        arith = Arith(fmt, self.prof, self.cdt)
        narrow = arith.r if fmt is not self.reg_fmt else None
        if ins.opcode in TEXTURE_LOOKUPS:
            return TextureOp(index, ins, self, fmt, arith)
        if ins.opcode is Opcode.TEXKILL:
            return KillOp(index, ins, self, fmt, arith)
        mask = ins.dst.mask.components if ins.dst is not None else ()
        readers = []
        for k, (src, role) in enumerate(zip(ins.srcs, info.roles)):
            if role is Role.MATRIX:
                readers.append(matrix_reader(src, info.matrix_rows, components_read(info, k, mask),
                                             self.consts, narrow))
            elif role in (Role.VALUE, Role.SCALAR, Role.KILL):
                readers.append(make_reader(src, components_read(info, k, mask), self.consts,
                                           narrow))
            else:
                readers.append(lambda st: [None] * 4)
        kern = KERNELS[ins.opcode]
        if ins.dst is None:
            return CompiledOp(index, ins, fmt, arith, readers, lambda st, srcs: None)
        write, rows = self._writer(ins, fmt, mask, kern, arith)
        return CompiledOp(index, ins, fmt, arith, readers, write, rows)

    def _writer(self, ins, fmt, mask, kern, arith):
        reg = ins.dst.register
        sat = ins.saturate
        aliased = any(s.register == reg for s in ins.srcs)
        rnd = fmt.round
        if ins.opcode in SELECTING and fmt is self.reg_fmt:
            # the result is one of the (already rounded) source values, its negation or
            # 0/1 (and _sat of such a value is too): rounding again would change nothing
            rnd = _identity
        if reg.file is RegisterFile.ADDR:
            def write(st, srcs):
                vals = kern(arith, srcs, mask)
                if st.a0 is None:
                    st.a0 = np.zeros((4, st.n), np.int32)
                for c in mask:
                    st.a0[c][...] = mova_round(rnd(vals[c]))
            return write, (lambda st: st.a0)
        rows_of = self._rows_of(reg)

        def write(st, srcs):
            vals = kern(arith, srcs, mask)
            dst = rows_of(st)
            if aliased:
                vals = [v.copy() if v is not None and np.may_share_memory(v, dst) else v
                        for v in vals]
            with np.errstate(all="ignore"):
                for c in mask:
                    v = vals[c]
                    if v is None:
                        continue
                    dst[c][...] = rnd(saturate(v) if sat else v)
        return write, rows_of

    def _rows_of(self, reg):
        if reg.file is RegisterFile.TEMP:
            i = reg.index
            return lambda st: st.temps[i]
        return lambda st: st.outputs[reg]

    # -- tiles -----------------------------------------------------------------------------
    def tiles(self):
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

    def load_inputs(self, start, count, quad):
        from .lanes import load_input
        out = {}
        for reg, dcl in self.info.inputs.items():
            fmt = self.reg_fmt
            if self.is_pixel and dcl.partial and self.prof.honour_partial:
                fmt = self.partial
            color = self.is_pixel and reg.file is RegisterFile.INPUT and \
                self.prof.color_input_bits == 8
            out[reg] = load_input(self.args.inputs.get(reg), self.args.lead, start, count, quad,
                                  fmt, self.cdt, color)
        return out

    def new_state(self, start, count, quad):
        # one set of register buffers for all tiles: fresh multi-megabyte arrays would cost
        # a page fault per 4 KiB on every tile; zeroing keeps tiles independent
        if getattr(self, "_buffers", None) is None or self._buffers[0].shape[-1] < count:
            self._buffers = (np.zeros((self.temp_count, 4, count), self.cdt),
                             {reg: np.zeros((4, count), self.cdt) for reg in self.outputs})
        else:
            self._buffers[0].fill(0)
            for b in self._buffers[1].values():
                b.fill(0)
        temps = self._buffers[0][:, :, :count]
        outputs = {reg: b[:, :count] for reg, b in self._buffers[1].items()}
        return TileState(count, temps, self.load_inputs(start, count, quad), outputs, quad)

    def run_tile(self, st, tracer=None):
        # inf/NaN arithmetic is the subject matter here, not an error: no numpy warnings
        with np.errstate(all="ignore"):
            self._run_tile(st, tracer)

    def _run_tile(self, st, tracer):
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
