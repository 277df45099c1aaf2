"""The compiled engine's instruction set is derived from the kernels, and covers them.

Every opcode the instruction table makes arithmetic is either traced (jit/trace.py runs its
numpy kernel on symbolic values: ``traced_opcodes``) or listed with a reason in the one
declared table, ``trace.UNTRACED``.  And a trace is the kernel: the traced lines, executed
lane by lane in plain Python on numpy scalars, give the kernel's own values and dtypes on
arrays of the same lanes, for every traced opcode under every profile's rules and in fp32,
fp24, fp16 and the float64 reference (no numba involved: this checks the tracer, and the
compiled code's bit identity is tests/interp/test_jit*.py's).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ps2asm.interp.jit import codegen
from ps2asm.interp.jit.trace import (
    UNTRACED,
    Semantics,
    Sym,
    SymArith,
    TraceError,
    Tracer,
    trace_kernel,
    traced_opcodes,
)
from ps2asm.interp.kernels import KERNELS, VS_1_1_FORMS, Arith, float32_repairs
from ps2asm.ir import INSTRUCTIONS, Comparison, Opcode, Role
from ps2asm.ir.opcodes import Kind
from ps2asm.numerics.formats import FP16, FP24, FP32, REF, Format
from ps2asm.numerics.profiles import PROFILES

ARITHMETIC = {op for op, info in INSTRUCTIONS.items() if info.kind is Kind.ARITHMETIC}


def test_every_arithmetic_opcode_is_traced_or_listed_with_a_reason() -> None:
    traced = traced_opcodes()
    assert traced | set(UNTRACED) == ARITHMETIC
    assert not traced & set(UNTRACED)
    assert all(isinstance(why, str) and len(why) > 10 for why in UNTRACED.values())
    assert codegen.JIT_OPCODES == traced   # the compiled set is the traced one, not a list


@pytest.mark.parametrize("op", sorted(set(UNTRACED) & set(KERNELS), key=str))
def test_the_listed_kernels_really_do_not_trace(op: Opcode) -> None:
    # the table is not stale: each listed kernel still does something a trace refuses
    tracer = Tracer("x")
    row = [Sym(tracer, f"v{c}", np.dtype(np.float32)) for c in range(4)]
    with pytest.raises(TraceError):
        trace_kernel(KERNELS[op], SymArith(FP32, PROFILES["ieee"], np.float32, tracer),
                     [row, row, row], (0, 1, 2, 3))


_VALUES = np.array([0.0, -0.0, 1e-45, -1e-45, 1.2e-38, 1.0, -1.0, 0.5, -0.5, 0.25, 2.0,
                    3.4028235e38, -3.4028235e38, np.inf, -np.inf, np.nan, 0.99999994,
                    1.0000001, 16777216.0, 1e20, -7.25, 3.0, 127.99, -128.5, 65504.0,
                    6.1e-5, 1.5, -2.75, 1e-3, 100.0, 0.1, -0.3])


def _lanes(k: int, c: int, dt: np.dtype) -> np.ndarray:
    rng = np.random.default_rng(31 * k + c)
    extra = rng.standard_normal(32) * np.exp2(rng.integers(-20, 20, 32))
    return np.concatenate([np.roll(_VALUES, 3 * k + c), extra]).astype(dt)


_KERNELS = [(op, KERNELS[op]) for op in sorted(traced_opcodes(), key=str)] + \
    [(op, VS_1_1_FORMS[op]) for op in sorted(VS_1_1_FORMS, key=str)]


@pytest.mark.parametrize("fmt", [FP32, FP24, FP16, REF], ids=lambda f: f.name)
@pytest.mark.parametrize("op,kern", _KERNELS, ids=lambda v: str(getattr(v, "value", "")))
def test_a_trace_computes_what_its_kernel_computes(op: Opcode, kern, fmt: Format) -> None:
    info = INSTRUCTIONS[op]
    mask = tuple(range(info.matrix_rows)) if info.matrix_rows else (0, 1, 2, 3)
    storage = np.dtype(np.float32) if float32_repairs(fmt) else np.dtype(fmt.compute_dtype)
    compute = Semantics(kern, fmt, PROFILES["ieee"], False, storage.name).compute()
    n = len(_lanes(0, 0, compute))
    for prof in PROFILES.values():
        tracer = Tracer("t")
        syms, arrays, env_names = [], [], {}
        for k, role in enumerate(info.roles):
            rows = [Sym(tracer, f"a{k}_{c}", compute) for c in range(4)]
            vals = [_lanes(k, c, compute) for c in range(4)]
            for c in range(4):
                env_names[f"a{k}_{c}"] = vals[c]
            if role is Role.MATRIX:   # rows of consecutive registers: the same lanes here
                syms.append([rows] * info.matrix_rows)
                arrays.append([vals] * info.matrix_rows)
            else:
                syms.append(rows)
                arrays.append(vals)
        arith = SymArith(fmt, prof, compute, tracer)
        arith.comparison = Comparison.LE
        traced = trace_kernel(kern, arith, syms, mask)
        real = Arith(fmt, prof, compute)
        real.comparison = Comparison.LE
        with np.errstate(all="ignore"):
            want = kern(real, arrays, mask)
        code = compile("\n".join(tracer.lines) or "pass", f"<{op.value}>", "exec")
        space: dict = {"np": np, "math": math}
        for src in tracer.helpers.values():
            exec(src, space)   # noqa: S102 (the trace's own helpers, un-jitted)
        for lane in range(n):
            env = dict(space, **{name: v[lane] for name, v in env_names.items()})
            with np.errstate(all="ignore"):
                exec(code, env)   # noqa: S102
            for c in range(4):
                got, ref = traced[c], want[c]
                assert (got is None) == (ref is None), (op, prof.name, c)
                if got is None:
                    continue
                ref = np.broadcast_to(np.asarray(ref), (n,))
                value = env[got.name] if isinstance(got, Sym) else np.asarray(got).reshape(-1)[0]
                if isinstance(got, Sym):
                    assert got.dtype == ref.dtype, (op, prof.name, c, got.dtype, ref.dtype)
                g, r = np.asarray(value, ref.dtype), ref[lane]
                same = g.tobytes() == r.tobytes() or (np.isnan(g) and np.isnan(r))
                assert same, (op.value, prof.name, fmt.name, c, lane,
                              [env_names[f"a0_{j}"][lane] for j in range(4)], g, r)
