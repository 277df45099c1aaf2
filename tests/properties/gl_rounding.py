"""How far two float32 evaluations of a positive straight-line program can part.

For operands >= 0 (no negate, no subtraction), every + and * rounded to nearest multiplies
the exact result by (1 + d), |d| <= u = 2^-24.  Counting roundings per register component
(``rounding_exponents``): a value with exponent e is within a factor (1 +- u)^e of its exact
value, whatever the association order of its sums and whatever common factor was pulled
out of them, as long as no rewrite adds roundings (factoring a*b + a*c into a*(b + c) takes
one away).  Exponents: a product adds its operands' exponents, plus one; a sum takes the
larger, plus one; min, max, abs, mov and _sat keep it.  So two such evaluations differ by at
most 2 * gamma(e) / (1 - gamma(e)) * |either|, gamma(e) = (1 + u)^e - 1 (``relative_bound``).
"""
from __future__ import annotations

import numpy as np

from ps2asm.ir import Opcode, Register

U = 2.0**-24

# Opcodes of the positive programs, with what each result component is made of.
_DOTS = {Opcode.DP3: 3, Opcode.DP4: 4}
_MATRICES = {Opcode.M4X4: (4, 4), Opcode.M4X3: (4, 3), Opcode.M3X4: (3, 4),
             Opcode.M3X3: (3, 3), Opcode.M3X2: (3, 2)}  # (terms per row, rows)
POSITIVE_OPS = ("mov", "add", "mul", "mad", "abs", "min", "max", "dp3", "dp4", "dp2add",
                "m4x4", "m4x3", "m3x4", "m3x3", "m3x2")


def _dot(terms) -> int:
    """Exponent of a sum of products written out left to right."""
    s = terms[0]
    for t in terms[1:]:
        s = max(s, t) + 1
    return s


def rounding_exponents(program) -> dict[str, list[int]]:
    """Output register (e.g. "oT0") -> the rounding exponent of each of its components."""
    regs: dict[Register, list[int]] = {}

    def get(register, comp: int) -> int:
        return regs.get(register, [0] * 4)[comp]  # inputs and constants: 0, exact

    for ins in program.instructions:
        op, srcs = ins.opcode, ins.srcs
        if ins.dst is None:
            continue

        def e(i: int, c: int, row: int = 0, srcs=srcs) -> int:
            s = srcs[i]
            return get(Register(s.register.file, s.register.index + row),
                       s.swizzle.components[c])

        out = []
        for c in range(4):
            if op in (Opcode.MOV, Opcode.ABS):
                out.append(e(0, c))
            elif op in (Opcode.MIN, Opcode.MAX):
                out.append(max(e(0, c), e(1, c)))
            elif op is Opcode.ADD:
                out.append(max(e(0, c), e(1, c)) + 1)
            elif op is Opcode.MUL:
                out.append(e(0, c) + e(1, c) + 1)
            elif op is Opcode.MAD:
                out.append(max(e(0, c) + e(1, c) + 1, e(2, c)) + 1)
            elif op in _DOTS:
                out.append(_dot([e(0, k) + e(1, k) + 1 for k in range(_DOTS[op])]))
            elif op is Opcode.DP2ADD:
                out.append(max(_dot([e(0, k) + e(1, k) + 1 for k in range(2)]), e(2, 3)) + 1)
            elif op in _MATRICES:
                terms, rows = _MATRICES[op]
                row = min(c, rows - 1)
                out.append(_dot([e(0, k) + e(1, k, row) + 1 for k in range(terms)]))
            else:
                raise ValueError(f"{op} is not an operation of the positive programs")
        key = ins.dst.register
        old = regs.get(key, [0] * 4)
        regs[key] = [out[c] if ins.dst.mask.bits >> c & 1 else old[c] for c in range(4)]
    return {str(r): v for r, v in regs.items() if r.file.is_output}


def relative_bound(exponent) -> np.ndarray:
    """2 gamma / (1 - gamma): the relative distance allowed between two evaluations."""
    gamma = np.expm1(np.asarray(exponent, dtype=np.float64) * np.log1p(U))
    return 2 * gamma / (1 - gamma)
