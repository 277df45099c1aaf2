"""The numpy engine's own kernels run on symbolic values: one source of semantics.

``trace_kernel`` calls a kernel of ``interp/kernels.py`` (``KERNELS[op]``, a vs_1_1 form,
a shifted SM1 wrapper: whatever the engine runs) with ``Sym`` sources and a ``SymArith``,
and gets back, per component, the name of a local variable of the generated per-lane loop
whose value is what numpy computes in that lane.  Each numpy operation the kernel performs
on a ``Sym`` (operators, ufuncs through ``__array_ufunc__``, ``np.where``/``np.clip``
through ``__array_function__``) appends one assignment line; the dtype of every value is
numpy's own (``ufunc.resolve_dtypes``, NEP 50 weak Python scalars), and every operand is
cast to the ufunc's loop dtype explicitly, so numba's scalar typing (a float32 plus a
float64 literal is float64 there) never decides a type.  ``SymArith.r`` emits the rounding
of one step to the instruction's format (``rounding.py``); ``mul`` is the engine's own
``Arith.mul``.

What a trace cannot follow raises ``TraceError``: a Python branch on a value (``__bool__``),
``np.asarray``/``np.count_nonzero`` on one, a function or ufunc not listed here.  The step
then stays on numpy with that reason.  Ufuncs whose numba spelling could differ from
numpy's in a corner (``fmin``/``fmax`` at NaN, ``clip``, ``frexp``) go through the small
helpers in ``HELPERS``, written out to match numpy lane for lane; ``sign`` is spelled out
inline.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import numpy as np

from ...ir import INSTRUCTIONS, Comparison, Instruction, Opcode, Role, components_read
from ...numerics.formats import FP16, FP24, Format
from ...numerics.profiles import PROFILES
from ..kernels import KERNELS, Arith, Kernel, float32_repairs, saturate
from . import rounding


class TraceError(Exception):
    """A kernel did something a trace cannot follow (the message says what)."""


_TYPES = {"float32": "np.float32", "float64": "np.float64", "bool": "np.bool_",
          "int32": "np.int32", "int64": "np.int64"}

# numba helpers, written into a generated module when a trace uses them
HELPERS: dict[str, str] = {
    # np.fmin / np.fmax: a NaN operand loses (the other is returned)
    "_fmin": "def _fmin(a, b):\n    if a != a:\n        return b\n    if b != b:\n"
             "        return a\n    return a if a <= b else b\n",
    "_fmax": "def _fmax(a, b):\n    if a != a:\n        return b\n    if b != b:\n"
             "        return a\n    return a if a >= b else b\n",
    # np.minimum / np.maximum (np.clip): a NaN operand wins
    "_minimum": "def _minimum(a, b):\n    if a != a:\n        return a\n    if b != b:\n"
                "        return b\n    return a if a <= b else b\n",
    "_maximum": "def _maximum(a, b):\n    if a != a:\n        return a\n    if b != b:\n"
                "        return b\n    return a if a >= b else b\n",
    # np.frexp: (x, 0) for zeros, infinities and NaN
    "_frexp_m": "def _frexp_m(x):\n    if x == 0 or x != x or x - x != 0:\n        return x\n"
                "    return math.frexp(x)[0]\n",
    "_frexp_e": "def _frexp_e(x):\n    if x == 0 or x != x or x - x != 0:\n"
                "        return np.int32(0)\n    return np.int32(math.frexp(x)[1])\n",
}

_BINARY = {np.add: "+", np.subtract: "-", np.multiply: "*", np.true_divide: "/",
           np.less: "<", np.less_equal: "<=", np.greater: ">", np.greater_equal: ">=",
           np.equal: "==", np.not_equal: "!="}
_LOGICAL = {np.logical_and: "and", np.bitwise_and: "and", np.logical_or: "or",
            np.bitwise_or: "or"}
# one-argument ufuncs numba spells as numpy does (float in, same float out)
_PLAIN = {np.floor: "np.floor", np.sqrt: "np.sqrt", np.exp2: "np.exp2", np.log2: "np.log2",
          np.cos: "np.cos", np.sin: "np.sin", np.absolute: "abs", np.rint: "np.rint",
          np.trunc: "np.trunc"}
_HELPED = {np.fmin: "_fmin", np.fmax: "_fmax", np.minimum: "_minimum",
           np.maximum: "_maximum"}


def literal(value: Any, dtype: np.dtype[Any]) -> str:
    """Source text for ``value`` as a numba scalar of ``dtype`` (exactly that value)."""
    v = dtype.type(value)
    if dtype == np.bool_:
        return "True" if v else "False"
    if dtype.kind in "iu":
        return f"{_TYPES[dtype.name]}({int(v)})"
    f = float(v)
    if f != f:
        text = "np.nan"
    elif f in (np.inf, -np.inf):
        text = "np.inf" if f > 0 else "-np.inf"
    else:
        text = repr(f)
    return f"{_TYPES[dtype.name]}({text})"


class Tracer:
    """The lines one instruction's trace appends, and the helpers they call."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.lines: list[str] = []
        self.helpers: dict[str, str] = {}
        self._count = 0

    def new(self, expr: str, dtype: np.dtype[Any]) -> Sym:
        name = f"{self.prefix}{self._count}"
        self._count += 1
        self.lines.append(f"{name} = {expr}")
        return Sym(self, name, np.dtype(dtype))

    def helper(self, name: str, source: str | None = None) -> str:
        self.helpers[name] = HELPERS[name] if source is None else source
        return name

    # -- operands --------------------------------------------------------------------------
    def operand(self, x: Any) -> tuple[Any, Any]:
        """(what resolve_dtypes takes for it, its value if it is a constant, else None)."""
        if isinstance(x, Sym):
            if x.tracer is not self:
                raise TraceError("a value of another instruction's trace")
            return x.dtype, None
        if isinstance(x, np.generic):   # before float: np.float64 is a float subclass
            return x.dtype, x
        if isinstance(x, bool):
            return np.dtype(np.bool_), x
        if isinstance(x, (int, float)):
            return type(x), x
        if isinstance(x, np.ndarray) and x.size == 1:
            return x.dtype, x.reshape(-1)[0]
        raise TraceError(f"an operand of type {type(x).__name__} (shape "
                         f"{getattr(x, 'shape', None)})")

    def cast(self, x: Any, dtype: np.dtype[Any]) -> str:
        """``x`` as source text of a ``dtype`` scalar."""
        if isinstance(x, Sym):
            if x.dtype == dtype:
                return x.name
            if x.dtype == np.bool_:
                return f"({literal(1, dtype)} if {x.name} else {literal(0, dtype)})"
            if dtype == np.bool_:
                return f"({x.name} != 0)"
            return f"{_TYPES[dtype.name]}({x.name})"
        _, value = self.operand(x)
        return literal(value, dtype)

    # -- numpy's entry points --------------------------------------------------------------
    def ufunc(self, uf: np.ufunc, inputs: Sequence[Any]) -> Any:
        kinds = [self.operand(x)[0] for x in inputs]
        try:
            dts = uf.resolve_dtypes((*kinds, *([None] * uf.nout)))
        except (TypeError, ValueError) as exc:
            raise TraceError(f"np.{uf.__name__} on {kinds}: {exc}") from None
        ins, outs = dts[:uf.nin], dts[uf.nin:]
        args = [self.cast(x, dt) for x, dt in zip(inputs, ins)]
        out = outs[0]
        if uf in _BINARY:
            return self.new(f"({args[0]} {_BINARY[uf]} {args[1]})", out)
        if uf in _LOGICAL:
            if ins[0] != np.bool_:
                raise TraceError(f"np.{uf.__name__} on {ins[0]}")
            return self.new(f"({args[0]} {_LOGICAL[uf]} {args[1]})", out)
        if uf is np.logical_not or (uf is np.invert and ins[0] == np.bool_):
            return self.new(f"(not {args[0]})", out)
        if uf is np.negative:
            return self.new(f"(-{args[0]})", out)
        if uf is np.positive:
            return self.new(args[0], out)
        if uf in _PLAIN:
            return self.new(f"{_TYPES[out.name]}({_PLAIN[uf]}({args[0]}))", out)
        if uf in _HELPED:
            name = self.helper(_HELPED[uf])
            return self.new(f"{_TYPES[out.name]}({name}({', '.join(args)}))", out)
        if uf is np.sign:   # +0 for both zeros, NaN stays NaN
            one, zero, x = literal(1, out), literal(0, out), args[0]
            return self.new(f"({one} if {x} > {zero} else (-{one} if {x} < {zero} else "
                            f"({zero} if {x} == {zero} else {x})))", out)
        if uf is np.isnan:
            return self.new(f"({args[0]} != {args[0]})", out)
        if uf is np.copysign:
            return self.new(f"{_TYPES[out.name]}(math.copysign({args[0]}, {args[1]}))", out)
        if uf is np.power:
            return self.new(f"{_TYPES[out.name]}(np.power({args[0]}, {args[1]}))", out)
        if uf is np.frexp:
            m = self.new(f"{self.helper('_frexp_m')}({args[0]})", outs[0])
            return m, self.new(f"{self.helper('_frexp_e')}({args[0]})", outs[1])
        raise TraceError(f"np.{uf.__name__} is not traced")

    def function(self, func: Callable[..., Any], args: Sequence[Any],
                 kwargs: dict[str, Any]) -> Any:
        if kwargs:
            raise TraceError(f"np.{func.__name__} with keywords {sorted(kwargs)}")
        if func is np.where and len(args) == 3:
            cond, x, y = args
            kinds = [self.operand(v)[0] for v in (x, y)]
            dt = np.result_type(*[k if isinstance(k, np.dtype) else k(0) for k in kinds])
            if any(not isinstance(k, np.dtype) for k in kinds):   # weak Python scalars
                dt = np.where(np.zeros(1, bool), *[np.zeros(1, k) if isinstance(k, np.dtype)
                                                   else k(0) for k in kinds]).dtype
            c = self.cast(cond, np.dtype(np.bool_))
            return self.new(f"({self.cast(x, dt)} if {c} else {self.cast(y, dt)})", dt)
        if func is np.clip and len(args) == 3:
            return np.minimum(np.maximum(args[0], args[1]), args[2])
        raise TraceError(f"np.{getattr(func, '__name__', func)} is not traced")


class Sym:
    """One lane's value of a traced computation: a local variable of the generated loop."""

    __slots__ = ("tracer", "name", "dtype")
    __array_priority__ = 1000

    def __init__(self, tracer: Tracer, name: str, dtype: np.dtype[Any]) -> None:
        self.tracer = tracer
        self.name = name
        self.dtype = dtype

    def __array_ufunc__(self, uf: np.ufunc, method: str, *inputs: Any, **kwargs: Any) -> Any:
        if method != "__call__" or kwargs:
            raise TraceError(f"np.{uf.__name__}.{method} with {sorted(kwargs)}")
        return self.tracer.ufunc(uf, inputs)

    def __array_function__(self, func: Callable[..., Any], types: Any, args: Any,
                           kwargs: Any) -> Any:
        return self.tracer.function(func, args, kwargs)

    def __array__(self, *args: Any, **kwargs: Any) -> np.ndarray:
        raise TraceError("a traced value turned into an array (np.asarray, a reduction)")

    def __bool__(self) -> bool:
        raise TraceError("a Python branch on a traced value")

    def astype(self, dtype: Any) -> Sym:
        dt = np.dtype(dtype)
        return self if dt == self.dtype else self.tracer.new(self.tracer.cast(self, dt), dt)

    def __repr__(self) -> str:
        return f"Sym({self.name}: {self.dtype})"

    __hash__ = object.__hash__

    def __add__(self, o: Any) -> Any: return np.add(self, o)
    def __radd__(self, o: Any) -> Any: return np.add(o, self)
    def __sub__(self, o: Any) -> Any: return np.subtract(self, o)
    def __rsub__(self, o: Any) -> Any: return np.subtract(o, self)
    def __mul__(self, o: Any) -> Any: return np.multiply(self, o)
    def __rmul__(self, o: Any) -> Any: return np.multiply(o, self)
    def __truediv__(self, o: Any) -> Any: return np.true_divide(self, o)
    def __rtruediv__(self, o: Any) -> Any: return np.true_divide(o, self)
    def __pow__(self, o: Any) -> Any: return np.power(self, o)
    def __neg__(self) -> Any: return np.negative(self)
    def __pos__(self) -> Any: return self
    def __abs__(self) -> Any: return np.absolute(self)
    def __lt__(self, o: Any) -> Any: return np.less(self, o)
    def __le__(self, o: Any) -> Any: return np.less_equal(self, o)
    def __gt__(self, o: Any) -> Any: return np.greater(self, o)
    def __ge__(self, o: Any) -> Any: return np.greater_equal(self, o)
    def __eq__(self, o: Any) -> Any: return np.equal(self, o)  # type: ignore[override]
    def __ne__(self, o: Any) -> Any: return np.not_equal(self, o)  # type: ignore[override]
    def __and__(self, o: Any) -> Any: return np.bitwise_and(self, o)
    def __rand__(self, o: Any) -> Any: return np.bitwise_and(o, self)
    def __or__(self, o: Any) -> Any: return np.bitwise_or(self, o)
    def __ror__(self, o: Any) -> Any: return np.bitwise_or(o, self)
    def __invert__(self) -> Any: return np.invert(self)


class SymArith(Arith):
    """``Arith`` for a trace: ``r`` emits the rounding of one step to the instruction's
    format, ``wide`` a float64 conversion; ``mul`` and the rest are the engine's own.
    ``cdt`` is the dtype the trace computes in (float64 for a format the numpy engine
    repairs: its results are the float64 engine's, kernels.float32_repairs)."""

    __slots__ = ("tracer",)

    def __init__(self, fmt: Format, profile: Any, cdt: Any, tracer: Tracer) -> None:
        super().__init__(fmt, profile, cdt)
        self.repair = False
        self.tracer = tracer

    def r(self, x: Any) -> Any:
        return round_to(self.tracer, x, self.fmt, self.cdt)

    def wide(self, x: Any) -> Any:
        if isinstance(x, Sym):
            return x.astype(np.float64)
        return np.asarray(x, np.float64)

    def midpoints(self, x: Any) -> None:
        return None   # the trace computes repaired formats in float64: nothing to repair

    def note_midpoints(self, x: Any) -> None:
        return None


def round_to(tracer: Tracer, x: Any, fmt: Format, cdt: np.dtype[Any]) -> Any:
    """``np.asarray(fmt.round(x), cdt)`` as the engine computes it (Arith.r)."""
    if not isinstance(x, Sym):
        return np.asarray(fmt.round(np.asarray(x)), cdt)
    native = fmt._native
    if native == "ref" or (native == "fp32" and x.dtype == np.float32):
        return x.astype(cdt)   # the identity: fmt.round returns x itself
    if native == "fp32":
        return x.astype(np.float32).astype(cdt)
    if x.dtype.kind != "f":
        raise TraceError(f"rounding a {x.dtype} value")
    wide = tracer.new(tracer.cast(x, np.dtype(np.float64)), np.dtype(np.float64))
    rounded = tracer.new("0.0", np.dtype(np.float64))   # named here, set by the lines below
    lines = rounding.rounding_lines(fmt, wide.name, rounded.name, f"{rounded.name}_")
    if lines is None:
        raise TraceError(f"no compiled rounding to {fmt.name}")
    tracer.lines[-1:] = lines
    return rounded.astype(cdt)


def trace_kernel(kern: Kernel, arith: SymArith, srcs: list[Any], mask: Sequence[int]
                 ) -> list[Any]:
    """The kernel's four results on symbolic sources (``TraceError`` if it cannot be)."""
    try:
        with np.errstate(all="ignore"):
            out = kern(arith, srcs, mask)
    except TraceError:
        raise
    except Exception as exc:   # anything else a kernel does to a Sym that numpy refuses
        raise TraceError(f"{type(exc).__name__}: {exc}") from None
    return list(out)


# --- one instruction ------------------------------------------------------------------------

@dataclass(frozen=True)
class Semantics:
    """What the numpy engine runs for one instruction (engine.CompiledOp): its kernel, its
    format, the profile, whether its sources are rounded to that format as they are read
    (``_pp`` in a wider program) and the dtype of the registers (the run's compute dtype)."""

    kernel: Kernel
    fmt: Format
    profile: Any
    narrow: bool
    storage: str

    def compute(self) -> np.dtype[Any]:
        """The dtype the trace computes in: the registers', or float64 for a format the
        numpy engine runs in float32 with midpoint repair (its results are float64's)."""
        storage = np.dtype(self.storage)
        if storage == np.float32 and float32_repairs(self.fmt):
            return np.dtype(np.float64)
        return storage


@dataclass(frozen=True)
class Traced:
    """One instruction's trace: the lines computing it from its loaded sources
    (``s{k}_{p}``, matrix rows ``m{k}_{r}_{p}``, in ``compute``), {component: expression of
    the value to store, in the storage dtype}, and the helpers the lines call."""

    lines: tuple[str, ...]
    results: tuple[tuple[int, str], ...]
    helpers: tuple[tuple[str, str], ...]
    compute: str


# kernels a trace cannot follow, and why: every other arithmetic opcode's kernel is traced
# (tests/interp/test_jit_registry.py checks that this table and the trace agree)
UNTRACED: dict[Opcode, str] = {
    Opcode.DSX: "reads the other lanes of its 2x2 quad (quads.quad_difference)",
    Opcode.DSY: "reads the other lanes of its 2x2 quad (quads.quad_difference)",
    Opcode.BEM: "reads texture-stage state: a step of sm1_texture.py, not a kernel",
}


@lru_cache(maxsize=4096)
def trace_instruction(ins: Instruction, sem: Semantics, prefix: str = "t") -> Traced:
    """The kernel of ``ins`` traced on its symbolic sources (``TraceError`` if it cannot)."""
    if ins.opcode in UNTRACED:
        raise TraceError(UNTRACED[ins.opcode])
    info = INSTRUCTIONS[ins.opcode]
    mask = ins.dst.mask.components if ins.dst is not None else ()
    storage = np.dtype(sem.storage)
    compute = sem.compute()
    tracer = Tracer(prefix)

    def source(name: str) -> Any:
        v = Sym(tracer, name, compute)
        return round_to(tracer, v, sem.fmt, compute) if sem.narrow else v

    srcs: list[Any] = []
    for k, role in enumerate(info.roles[:len(ins.srcs)]):
        comps = components_read(info, k, mask)
        if role is Role.MATRIX:
            srcs.append([[source(f"m{k}_{r}_{p}") if p in comps else None for p in range(4)]
                         for r in range(info.matrix_rows)])
        elif role in (Role.VALUE, Role.SCALAR):
            srcs.append([source(f"s{k}_{p}") if p in comps else None for p in range(4)])
        else:
            srcs.append([None] * 4)
    arith = SymArith(sem.fmt, sem.profile, compute, tracer)
    arith.comparison = ins.comparison
    vals = trace_kernel(sem.kernel, arith, srcs, mask)
    # a result that is one of the (rounded) sources, its negation, 0 or 1, in the registers'
    # format, is not rounded again (the numpy engine's ``selecting`` store)
    selecting = info.exact_result and not sem.narrow and not ins.shift
    results = []
    for c in mask:
        v = vals[c]
        if v is None:
            continue
        if ins.saturate:
            v = saturate(v)
        v = v.astype(storage) if selecting and isinstance(v, Sym) else \
            round_to(tracer, v, sem.fmt, storage)
        if isinstance(v, Sym) and v.dtype.kind != "f":
            raise TraceError(f"a {v.dtype} result")
        results.append((c, tracer.cast(v, storage)))
    return Traced(tuple(tracer.lines), tuple(results), tuple(tracer.helpers.items()),
                  compute.name)


@cache
def traced_opcodes() -> frozenset[Opcode]:
    """The opcodes whose kernels trace, on every profile's rules with its own full format
    and with fp24 and fp16: the compiled engine's instruction set, derived from the
    kernels themselves rather than listed."""
    found = set()
    for op in KERNELS:
        if op not in UNTRACED and all(_probe(op, prof, fmt) for prof in PROFILES.values()
                                      for fmt in {prof.full, FP24, FP16}):
            found.add(op)
    return frozenset(found)


def _probe(op: Opcode, profile: Any, fmt: Format) -> bool:
    info = INSTRUCTIONS[op]
    storage = np.dtype(fmt.compute_dtype) if not float32_repairs(fmt) else np.dtype(np.float32)
    sem = Semantics(KERNELS[op], fmt, profile, False, storage.name)
    tracer = Tracer("p")
    compute = sem.compute()
    row = [Sym(tracer, f"x{c}", compute) for c in range(4)]
    srcs = [[row] * info.matrix_rows if role is Role.MATRIX else row for role in info.roles]
    mask = tuple(range(info.matrix_rows)) if info.matrix_rows else (0, 1, 2, 3)
    arith = SymArith(fmt, profile, compute, tracer)
    arith.comparison = Comparison.GT
    try:
        trace_kernel(sem.kernel, arith, srcs, mask)
    except TraceError:
        return False
    return True
