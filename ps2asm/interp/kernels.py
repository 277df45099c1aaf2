"""Arithmetic semantics of every SM2 instruction, as a table keyed by opcode.

A kernel receives the instruction's sources already read (swizzle and negate applied), each
as four per-component arrays in the run's compute dtype (``None`` for components the
instruction does not consume), and the destination's masked components.  It returns four
entries, ``None`` where it writes nothing.  Every *intermediate* elementary step is rounded
in the instruction's format (``a.r``); the *final* step is left unrounded because the engine
applies ``_sat`` and rounds to the destination's format when it writes the register.

Fixed evaluation orders (the GLSL emitter writes the same ones):
  dot products  ((x0*y0 + x1*y1) + x2*y2) + x3*y3, every product and partial sum rounded
  dp2add        (x0*y0 + x1*y1) + z
  mad           round(round(a*b) + c), never fused
  lrp           s2 + s0*(s1 - s2): t = round(s1 - s2), u = round(s0*t), d = s2 + u
  crs           d.x = round(s0.y*s1.z) - round(s0.z*s1.y) (and cyclically)
  nrm           f = dp3(s, s); k = rsq(f) rounded; d = s * k on all masked components
  pow exp_log   e = round(log2|a|) (log-of-0 rule), m = round(b*e), d = exp2(m)
Profile rules (compiled once per run, never branched on per lane):
  mul_zero 'legacy': 0*x = 0 for any x (inf, NaN) in mul, mad, dp*, m*x*, lrp and crs products
  rcp_zero/rsq_zero 'inf' | 'flt_max': the value of rcp(+-0) / rsq(0); rcp keeps the zero's
                sign unless profile.rcp_zero_signed is False
  log_zero 'inf' | 'flt_max': log(0) = -inf or -FLT_MAX (also logp)
  nrm_zero 'nan' (IEEE 0*inf) | 'zero' (all components 0) | 'flt_max' (k = FLT_MAX)
  cmp_nan 'src2' (s0 >= 0 ? s1 : s2) | 'src1' (s0 < 0 ? s2 : s1)
  minmax 'd3d9' (s0 < s1 ? s0 : s1, NaN picks s1) | 'ieee' (IEEE minNum/maxNum: NaN loses)
FLT_MAX of a profile means the largest finite value of the instruction's format (FLT_MAX
itself does not fit fp24 or fp16).  Transcendentals (rsq, exp, log, pow, sincos, lit's power)
are evaluated in float64 and then rounded, so they are within about half an ulp of the exact
value in every format.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..ir import INSTRUCTIONS, LIT_POWER_LIMIT, MACROS, Comparison, Opcode
from ..ir.registry import registrar
from .quads import quad_difference

if TYPE_CHECKING:
    from ..numerics.formats import Format
    from ..numerics.profiles import HardwareProfile
    from .operands import Rows

# kernel(arith, sources, write-mask components) -> 4 results (None where not computed)
Kernel = Callable[["Arith", "list[Rows]", Sequence[int]], "Rows"]
# one component's values: an ndarray of lanes, or a (1,) array shared by every lane
Value = Any

KERNELS: dict[Opcode, Kernel] = {}


kernel = registrar(KERNELS, "kernels")  # @kernel(Opcode.ADD, ...)


def float32_repairs(fmt: Format) -> bool:
    """Whether ``fmt`` (compute dtype float64) can run in float32 with midpoint repair.

    One op on operands of such a format (p = m + 1 <= 23 bits, 7-bit exponent, no
    subnormals) gives a float32 result y = RN24(exact) that is a normal float32 or zero
    (products, quotients and sums of its values stay within [2**-126, 2**128)).  If y is
    not exactly a midpoint between two neighbours of the format, rounding y gives the
    same as rounding the exact value: the midpoints around y are float32 values, and RN24
    is monotone, so the exact value lies strictly between the same two midpoints.  Lanes
    where y is a midpoint are recomputed in float64 (53 >= 2p + 2 bits: one rounding
    there is correct, Figueroa), which is what the float64 engine computes everywhere.
    """
    return (np.dtype(fmt.dtype) == np.float32 and np.dtype(fmt.compute_dtype) == np.float64
            and fmt.rounding == "nearest_even" and not fmt.denormals
            and fmt.exponent_bits <= 7 and fmt.mantissa_bits <= 22)


class Arith:
    """What a kernel needs to know about one instruction: its format and the profile.

    ``repair``: the instruction's format is computed in float32 (``float32_repairs``);
    ``r`` then notes in ``hits`` the lanes whose float32 step landed on a midpoint of the
    format, for the engine to recompute in float64.
    """

    __slots__ = ("fmt", "profile", "cdt", "maxf", "legacy", "repair", "hits", "_mid", "quad",
                 "comparison")

    def __init__(self, fmt: Format, profile: HardwareProfile, cdt: Any) -> None:
        self.fmt = fmt
        self.profile = profile
        self.cdt = np.dtype(cdt)
        self.maxf = self.cdt.type(fmt.max_finite)  # FLT_MAX of the instruction's format
        self.legacy = profile.mul_zero == "legacy"
        self.repair = self.cdt == np.float32 and float32_repairs(fmt)
        self.hits: np.ndarray | None = None
        # the tile's (rows, width) for instructions that read their quad (Trait.DERIVATIVE);
        # the engine sets it before each call
        self.quad: tuple[int, int] | None = None
        self.comparison: Comparison | None = None  # setp_comp's, set by the engine
        drop = 23 - fmt.mantissa_bits
        self._mid = (np.uint32((1 << drop) - 1), np.uint32(1 << (drop - 1))) \
            if self.repair else None

    def r(self, x: Value) -> np.ndarray:
        """Round one elementary step to the format, staying in the compute dtype."""
        if self.repair:
            self.note_midpoints(x)
        return np.asarray(self.fmt.round(x), dtype=self.cdt)

    def midpoints(self, x: Value) -> np.ndarray | None:
        """Bool lanes where float32 ``x`` is exactly a midpoint of the format, or None."""
        x = np.asarray(x)
        if x.dtype != np.float32:
            return None           # float64 steps (transcendentals) round once: no repair
        assert self._mid is not None  # float32 steps come only from repaired formats
        low, mid = self._mid
        hit = np.equal(np.bitwise_and(x.view(np.uint32), low), mid)
        return hit if np.count_nonzero(hit) else None

    def note_midpoints(self, x: Value) -> None:
        hit = self.midpoints(x)
        if hit is not None:
            self.hits = hit if self.hits is None else (self.hits | hit)

    def wide(self, x: Value) -> np.ndarray:
        """float64 view of a value for the transcendental evaluations."""
        return np.asarray(x, dtype=np.float64)

    def mul(self, a: Value, b: Value) -> Value:
        """a*b, unrounded; legacy profiles give 0 whenever either factor is 0."""
        if self.legacy:
            return np.where((a == 0) | (b == 0), self.cdt.type(0), a * b)
        return a * b


_BITS = {np.dtype(np.float32): np.uint32, np.dtype(np.float64): np.uint64}


def select(cond: Value, x: Value, y: Value) -> Value:
    """``np.where(cond, x, y)`` bit for bit (NaN payloads, signed zeros) for float arrays of
    one dtype, as a bit-mask blend y ^ ((x ^ y) & mask): numpy's where takes a branch per
    lane, which mispredicts on mixed conditions (clamps, frame choices) and then costs
    about five times the few whole-array passes of the blend."""
    if not (isinstance(x, np.ndarray) and isinstance(y, np.ndarray) and
            isinstance(cond, np.ndarray)):
        # scalars (0-d: np.where below anyway) and the compiled engine's traced values,
        # which np.where dispatches on
        return np.where(cond, x, y)
    bits = _BITS.get(x.dtype)
    if bits is None or y.dtype != x.dtype or cond.dtype != bool or \
            min(x.ndim, y.ndim, cond.ndim) == 0:
        return np.where(cond, x, y)
    mask = cond.astype(bits)
    np.negative(mask, out=mask)               # all ones where cond holds
    yb = y.view(bits)
    d = np.bitwise_xor(x.view(bits), yb)
    if d.shape == np.broadcast_shapes(d.shape, mask.shape):
        np.bitwise_and(d, mask, out=d)
    else:
        d = np.bitwise_and(d, mask)
    np.bitwise_xor(d, yb, out=d)
    return d.view(x.dtype)


def _dot(a: Arith, s0: Rows, s1: Rows, comps: Sequence[int]) -> Value:
    """((x0*y0 + x1*y1) + x2*y2) + x3*y3 with every product and partial sum rounded.

    The final sum is returned unrounded (the engine rounds it on the write); a one-term
    "dot" returns the unrounded product.
    """
    acc = a.mul(s0[comps[0]], s1[comps[0]])
    for c in comps[1:]:
        acc = a.r(acc) + a.r(a.mul(s0[c], s1[c]))
    return acc


def _replicate(value: Value, mask: Sequence[int]) -> Rows:
    out: Rows = [None] * 4
    for c in mask:
        out[c] = value
    return out


def _per_component(fn: Callable[..., Value], mask: Sequence[int], *srcs: Rows) -> Rows:
    out: Rows = [None] * 4
    for c in mask:
        out[c] = fn(*(s[c] for s in srcs))
    return out


def _scalar(s: Rows) -> Value:
    """The component a scalar instruction reads (the engine puts it at index 3)."""
    return s[3]


# --- per-component arithmetic -------------------------------------------------------------

@kernel(Opcode.MOV, Opcode.MOVA)
def k_mov(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x: x, mask, s[0])


@kernel(Opcode.ADD)
def k_add(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x, y: x + y, mask, s[0], s[1])


@kernel(Opcode.SUB)
def k_sub(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x, y: x - y, mask, s[0], s[1])


@kernel(Opcode.MUL)
def k_mul(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(a.mul, mask, s[0], s[1])


@kernel(Opcode.MAD)
def k_mad(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x, y, z: a.r(a.mul(x, y)) + z, mask, s[0], s[1], s[2])


@kernel(Opcode.ABS)
def k_abs(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(np.abs, mask, s[0])


def _min(a: Arith) -> Callable[[Value, Value], Value]:
    if a.profile.minmax == "ieee":
        return np.fmin
    return lambda x, y: select(x < y, x, y)


def _max(a: Arith) -> Callable[[Value, Value], Value]:
    if a.profile.minmax == "ieee":
        return np.fmax
    return lambda x, y: select(x >= y, x, y)


@kernel(Opcode.MIN)
def k_min(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(_min(a), mask, s[0], s[1])


@kernel(Opcode.MAX)
def k_max(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(_max(a), mask, s[0], s[1])


@kernel(Opcode.SLT)
def k_slt(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x, y: (x < y).astype(a.cdt), mask, s[0], s[1])


@kernel(Opcode.SGE)
def k_sge(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x, y: (x >= y).astype(a.cdt), mask, s[0], s[1])


@kernel(Opcode.SGN)
def k_sgn(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    # the two scratch operands are ignored: their contents are undefined afterwards anyway
    return _per_component(np.sign, mask, s[0])


@kernel(Opcode.CMP)
def k_cmp(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    if a.profile.cmp_nan == "src1":
        return _per_component(lambda x, y, z: select(x < 0, z, y), mask, s[0], s[1], s[2])
    return _per_component(lambda x, y, z: select(x >= 0, y, z), mask, s[0], s[1], s[2])


@kernel(Opcode.CND)
def k_cnd(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    # ps_1_1-1_3 require s0 = r0.a (the validator), so comparing per component is the one
    # rule of every version; a NaN condition (only from fp24/fp32 inputs) picks s2
    half = a.cdt.type(0.5)
    return _per_component(lambda x, y, z: select(x > half, y, z), mask, s[0], s[1], s[2])


@kernel(Opcode.FRC)
def k_frc(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda x: x - np.floor(x), mask, s[0])


@kernel(Opcode.LRP)
def k_lrp(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _per_component(lambda f, x, y: y + a.r(a.mul(f, a.r(x - y))), mask, s[0], s[1], s[2])


# --- dot products and macros ----------------------------------------------------------------

@kernel(Opcode.DP3)
def k_dp3(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _replicate(_dot(a, s[0], s[1], (0, 1, 2)), mask)


@kernel(Opcode.DP4)
def k_dp4(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _replicate(_dot(a, s[0], s[1], (0, 1, 2, 3)), mask)


@kernel(Opcode.DP2ADD)
def k_dp2add(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _replicate(a.r(_dot(a, s[0], s[1], (0, 1))) + _scalar(s[2]), mask)


def _matrix(comps: tuple[int, ...]) -> Kernel:
    def k(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
        rows = s[1]  # the engine passes the matrix operand as a list of rows
        out: Rows = [None] * 4
        for c in mask:
            out[c] = _dot(a, s[0], rows[c], comps)
        return out
    return k


for _op in MACROS:  # rows x width from the table
    kernel(_op)(_matrix(tuple(range(INSTRUCTIONS[_op].matrix_width))))


# --- scalar and transcendental ------------------------------------------------------------

@kernel(Opcode.RCP)
def k_rcp(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    x = _scalar(s[0])
    one = a.cdt.type(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = one / x
    signed = getattr(a.profile, "rcp_zero_signed", True)
    if a.profile.rcp_zero == "flt_max":
        d = np.where(x == 0, np.copysign(a.maxf, x) if signed else a.maxf, d)
    elif not signed:
        d = np.where(x == 0, a.cdt.type(np.inf), d)
    return _replicate(d, mask)


def _rsq(a: Arith, x: Value) -> Value:
    """1/sqrt(|x|) in float64 (rounded by the caller), with the profile's value for 0."""
    w = np.abs(a.wide(x))
    with np.errstate(divide="ignore", invalid="ignore"):
        d = 1.0 / np.sqrt(w)
    if a.profile.rsq_zero == "flt_max":
        d = np.where(w == 0, float(a.maxf), d)
    return d


@kernel(Opcode.RSQ)
def k_rsq(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _replicate(_rsq(a, _scalar(s[0])), mask)


@kernel(Opcode.EXP, Opcode.EXPP)
def k_exp(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    with np.errstate(over="ignore"):
        return _replicate(np.exp2(a.wide(_scalar(s[0]))), mask)


def _log(a: Arith, x: Value) -> Value:
    w = np.abs(a.wide(x))
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.log2(w)
    if a.profile.log_zero == "flt_max":
        d = np.where(w == 0, -float(a.maxf), d)
    return d


@kernel(Opcode.LOG, Opcode.LOGP)
def k_log(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return _replicate(_log(a, _scalar(s[0])), mask)


@kernel(Opcode.POW)
def k_pow(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    base, e = _scalar(s[0]), _scalar(s[1])
    with np.errstate(all="ignore"):
        if a.profile.pow_mode == "exp_log":
            lg = a.r(_log(a, base))
            d = np.exp2(a.wide(a.r(e * lg)))
        else:
            d = np.power(np.abs(a.wide(base)), a.wide(e))
    return _replicate(d, mask)


@kernel(Opcode.NRM)
def k_nrm(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    v = s[0]
    f = a.r(_dot(a, v, v, (0, 1, 2)))
    zero_rule = a.profile.nrm_zero
    with np.errstate(all="ignore"):
        k = a.r(1.0 / np.sqrt(np.abs(a.wide(f))))  # IEEE: inf at 0, then the nrm rule
        if zero_rule == "flt_max":
            k = np.where(f == 0, a.maxf, k)
        out: Rows = [None] * 4
        for c in mask:
            d = v[c] * k
            if zero_rule == "zero":
                d = np.where(f == 0, a.cdt.type(0), d)
            out[c] = d
    return out


@kernel(Opcode.SINCOS)
def k_sincos(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    # the SM2 constant operands (Taylor coefficients) are ignored: cos/sin are evaluated
    # directly; components outside .xy are undefined by the docs and left untouched
    x = a.wide(_scalar(s[0]))
    out: Rows = [None] * 4
    if 0 in mask:
        out[0] = np.cos(x)
    if 1 in mask:
        out[1] = np.sin(x)
    return out


@kernel(Opcode.CRS)
def k_crs(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    x, y = s[0], s[1]
    out: Rows = [None] * 4
    for c in mask:
        if c == 3:
            continue  # crs never writes w
        i, j = (c + 1) % 3, (c + 2) % 3
        out[c] = a.r(a.mul(x[i], y[j])) - a.r(a.mul(x[j], y[i]))
    return out


@kernel(Opcode.DST)
def k_dst(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    x, y = s[0], s[1]
    vals = {0: None, 1: None, 2: x[2] if 2 in mask else None, 3: y[3] if 3 in mask else None}
    if 0 in mask:
        vals[0] = np.ones(1, a.cdt)
    if 1 in mask:
        vals[1] = a.mul(x[1], y[1])
    return [vals[c] if c in mask else None for c in range(4)]


@kernel(Opcode.LIT)
def k_lit(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    v = s[0]
    out: Rows = [None] * 4
    zero = a.cdt.type(0)
    if 0 in mask:
        out[0] = np.ones(1, a.cdt)
    if 3 in mask:
        out[3] = np.ones(1, a.cdt)
    if 1 in mask:
        out[1] = np.where(v[0] > 0, v[0], zero)
    if 2 in mask:
        p = np.clip(a.wide(v[3]), -LIT_POWER_LIMIT, LIT_POWER_LIMIT)
        with np.errstate(all="ignore"):
            power = np.power(a.wide(v[1]), p)
        out[2] = np.where((v[0] > 0) & (v[1] > 0), power, 0.0)
    return out


def _lanes(s: Rows, mask: Sequence[int]) -> int:
    """The tile's lane count as the sources show it (1 when every value is uniform)."""
    return max((np.size(s[c]) for c in mask if s[c] is not None), default=1)


def _derivative(axis: int) -> Kernel:
    def k(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
        n = max(_lanes(s[0], mask), a.quad[0] * a.quad[1] if a.quad is not None else 1)
        return _per_component(lambda x: quad_difference(x, a.quad, n, axis), mask, s[0])
    return k


# dsx/dsy: f(x+1) - f(x) (f(y+1) - f(y)) inside the 2x2 quad, fine (quads.py), exact in
# float64 and rounded once when written
kernel(Opcode.DSX)(_derivative(0))
kernel(Opcode.DSY)(_derivative(1))


@kernel(Opcode.NOP)
def k_nop(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    return [None] * 4


# vs_1_1 forms of expp and logp ("expp - vs", "logp - vs": the 1_1 rows), all four
# components; the engine uses them for vs_1_1 instead of the replicating SM2 kernels.  The
# partial-precision z is computed as exactly as exp/log are (the docs promise at least 10
# bits; the exact value is one every conforming device may return; docs/shader-models.md).
def k_expp_1_1(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    w = a.wide(_scalar(s[0]))
    fl = np.floor(w)
    with np.errstate(over="ignore", invalid="ignore"):
        vals = {0: np.exp2(fl), 1: w - fl, 2: np.exp2(w), 3: np.ones(1, a.cdt)}
    return [vals[c] if c in mask else None for c in range(4)]


def k_logp_1_1(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    v = np.abs(a.wide(_scalar(s[0])))
    m, e = np.frexp(v)                     # v = m * 2**e, m in [0.5, 1)
    zero = v == 0
    low = -float(a.maxf) if a.profile.log_zero == "flt_max" else -np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        vals = {0: np.where(zero, low, (e - 1).astype(np.float64)),
                1: np.where(zero, 1.0, 2 * m),
                2: _log(a, _scalar(s[0])), 3: np.ones(1, a.cdt)}
    return [vals[c] if c in mask else None for c in range(4)]


VS_1_1_FORMS: dict[Opcode, Kernel] = {Opcode.EXPP: k_expp_1_1, Opcode.LOGP: k_logp_1_1}


def mova_round(x: Value) -> np.ndarray:
    """a0 = round to nearest, ties away from zero (Wine's floor(|x| + 0.5) * sign(x)).

    NaN gives 0; values beyond the int32 range saturate.  a0 is an integer register.
    """
    w = np.asarray(x, dtype=np.float64)
    r = np.sign(w) * np.floor(np.abs(w) + 0.5)
    r = np.nan_to_num(r, nan=0.0, posinf=2**31 - 1, neginf=-2**31)
    a0: np.ndarray = np.clip(r, -2**31, 2**31 - 1).astype(np.int32)
    return a0


def saturate(x: Value) -> Value:
    """_sat: clamp to [0, 1]; NaN becomes 0 (GPU min/max semantics); -0 becomes +0.

    (numpy's fmax(-0, 0) gives +0 in its vector loops but -0 in the scalar loop that
    float64 arrays use for their last few lanes: adding +0 makes every lane alike.)"""
    r = np.fmin(np.fmax(x, 0), 1)
    r += 0.0
    return r


# --- comparisons (setp_comp here; if_comp and break_comp in the flow runner) ---------------

# IEEE ordered comparisons: every one but ne is false when either side is NaN
COMPARE: dict[Comparison, Callable[[Value, Value], Value]] = {
    Comparison.GT: np.greater, Comparison.LT: np.less, Comparison.GE: np.greater_equal,
    Comparison.LE: np.less_equal, Comparison.EQ: np.equal, Comparison.NE: np.not_equal,
}


@kernel(Opcode.SETP)
def _setp(a: Arith, s: list[Rows], mask: Sequence[int]) -> Rows:
    """p0.c = s0.c <comp> s1.c per masked component (bool rows, not rounded)."""
    assert a.comparison is not None  # the engine sets it for every setp
    return _per_component(COMPARE[a.comparison], mask, s[0], s[1])
