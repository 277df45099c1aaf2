"""fp24 runs its arithmetic in float32 and recomputes in float64 the lanes whose float32
result is exactly an fp24 midpoint (engine.Repair).  These operands are chosen so that the
float32 result IS such a midpoint while the exact result is not: rounding the float32 value
to fp24 would then round twice and be off by one fp24 ULP.  Expected values come from exact
Fraction arithmetic (interp_reference.round_to), not from ps2asm."""
from __future__ import annotations

from fractions import Fraction as Q

import numpy as np
import pytest
from interp_reference import round_to

import ps2asm

LANES = 256


def _fp24_values(rng, n, lo_exp, hi_exp):
    """Random fp24 values: 17-bit significands, exponents in [lo_exp, hi_exp], both signs."""
    sig = rng.integers(1 << 16, 1 << 17, n)
    exp = rng.integers(lo_exp, hi_exp + 1, n)
    sign = rng.choice([-1.0, 1.0], n)
    return sign * np.ldexp(sig.astype(np.float64), exp - 16)


def _is_double_rounding_trap(exact64):
    """float32(x) is an fp24 midpoint (low 7 of its 23 fraction bits are 1000000) != x."""
    f32 = exact64.astype(np.float32)
    mid = (f32.view(np.uint32) & np.uint32(0x7F)) == np.uint32(0x40)
    return mid & (f32.astype(np.float64) != exact64)


def _pick(rng, make, want):
    """Operand tuples from ``make(rng, n)`` whose float64 result (exact) is a trap."""
    found = None
    while found is None or found[0].shape[0] < want:
        ops, exact = make(rng, 1 << 16)
        keep = _is_double_rounding_trap(exact)
        got = [o[keep] for o in ops]
        found = got if found is None else [np.concatenate([f, g]) for f, g in zip(found, got)]
    return [f[:want] for f in found]


def _products(rng, n):
    a, b = _fp24_values(rng, n, -3, 3), _fp24_values(rng, n, -3, 3)
    return (a, b), a * b                     # exact: 34-bit significands fit float64


def _sums(rng, n):
    a = _fp24_values(rng, n, -2, 2)
    b = _fp24_values(rng, n, -30, -10)        # far below a: the float32 sum is inexact
    return (a, b), a + b                      # exact: at most 17 + 32 + 1 bits


def _quotients(rng, n):
    x = _fp24_values(rng, n, -3, 3)
    return (x,), 1.0 / x      # not exact in float64: only picks cases; want is exact


def _run(line, srcs):
    # sources t0, t1, ... are moved to r1, r2, ... (ps_2_0 reads one t# per instruction)
    decl = "".join(f"dcl t{i}\n" for i in range(len(srcs)))
    movs = "".join(f"mov r{i + 1}, t{i}\n" for i in range(len(srcs)))
    sh = ps2asm.parse(f"ps_2_0\n{decl}{movs}{line}\nmov oC0, r0\n")
    inputs = {f"t{i}": np.repeat(s[:, None], 4, axis=1).astype(np.float32)
              for i, s in enumerate(srcs)}
    return sh.run(inputs=inputs, precision="fp24")["oC0"][:, 0].astype(np.float64)


def _check(got, want, srcs):
    bad = np.flatnonzero(got != np.array(want))
    assert bad.size == 0, [(tuple(float(s[i]) for s in srcs), got[i], want[i])
                           for i in bad[:5]]


def test_products_on_float32_midpoints_round_once():
    a, b = _pick(np.random.default_rng(1), _products, LANES)
    want = [round_to(Q(x) * Q(y), "fp24") for x, y in zip(a, b)]
    _check(_run("mul r0, r1, r2", [a, b]), want, [a, b])
    # mad's product is an intermediate step: R(R(a*b) + 0)
    zero = np.zeros_like(a)
    _check(_run("mad r0, r1, r2, r3", [a, b, zero]), want, [a, b])


def test_sums_on_float32_midpoints_round_once():
    a, b = _pick(np.random.default_rng(2), _sums, LANES)
    want = [round_to(Q(x) + Q(y), "fp24") for x, y in zip(a, b)]
    _check(_run("add r0, r1, r2", [a, b]), want, [a, b])
    _check(_run("sub r0, r1, -r2", [a, b]), want, [a, b])


def test_reciprocals_on_float32_midpoints_round_once():
    (x,) = _pick(np.random.default_rng(3), _quotients, LANES // 4)
    want = [round_to(1 / Q(v), "fp24") for v in x]
    _check(_run("rcp r0, r1.x", [x]), want, [x])


@pytest.mark.parametrize("lanes", [5, 3000])
def test_dot_product_steps_on_midpoints(lanes):
    # every product of dp3 lands on a trap; the partial sums are rounded too
    rng = np.random.default_rng(4)
    a, b = _pick(rng, _products, 3 * lanes)
    x = a.reshape(3, lanes)
    y = b.reshape(3, lanes)
    sh = ps2asm.parse("ps_2_0\ndcl t0\ndcl t1\nmov r1, t0\nmov r2, t1\ndp3 r0, r1, r2\n"
                      "mov oC0, r0\n")
    got = sh.run(inputs={"t0": np.stack(list(x) + [x[0]], -1).astype(np.float32),
                         "t1": np.stack(list(y) + [y[0]], -1).astype(np.float32)},
                 precision="fp24")["oC0"][:, 0].astype(np.float64)

    def R(q):
        return Q(round_to(q, "fp24"))
    want = [float(R(R(R(Q(x[0, i]) * Q(y[0, i])) + R(Q(x[1, i]) * Q(y[1, i])))
                    + R(Q(x[2, i]) * Q(y[2, i])))) for i in range(lanes)]
    assert got.tolist() == want


def test_few_traps_among_ordinary_lanes():
    # a few trap lanes among many ordinary ones: only those lanes are recomputed (the
    # gathering path, not the whole-instruction float64 fallback)
    rng = np.random.default_rng(5)
    a, b = _pick(rng, _products, 8)
    n = 2048
    x, y = _fp24_values(rng, n, -3, 3), _fp24_values(rng, n, -3, 3)
    where = rng.choice(n, 8, replace=False)
    x[where], y[where] = a, b
    want = [round_to(Q(p) * Q(q), "fp24") for p, q in zip(x, y)]
    _check(_run("mul r0, r1, r2", [x, y]), want, [x, y])
