"""Facts about an instruction's results from facts about its sources (see ``facts``).

Only arithmetic whose results are bounded by simple interval rules gets a range; every
transcendental, ``nrm``, ``sincos``, ``crs``, ``lit``, ``dst`` and ``sgn`` result is unknown
(``TOP``), which is always sound.
"""
from __future__ import annotations

from ..ir import INSTRUCTIONS, Instruction, Opcode, Register, RegisterFile, Src
from . import facts as F

SCALAR_OUTPUTS = frozenset({RegisterFile.DEPTH_OUT, RegisterFile.FOG_OUT,
                            RegisterFile.POINT_SIZE_OUT})


def written_components(ins: Instruction) -> tuple[int, ...]:
    """Register components an instruction's destination really holds afterwards."""
    if ins.dst is None:
        return ()
    if ins.dst.register.file in SCALAR_OUTPUTS:
        return (0,)
    return ins.dst.mask.components


def source_facts(src: Src, reg_fact) -> list:
    """Four facts, one per result position, after swizzle and negate."""
    if src.relative is not None:
        return [F.TOP] * 4
    out = []
    for p in range(4):
        f = reg_fact(src.register, src.swizzle[p])
        out.append(F.neg(f) if src.negate else f)
    return out


def result_facts(ins: Instruction, reg_fact, sampler_fact=None,
                 legacy: bool = False) -> dict[int, F.Fact]:
    """{component: fact} for the components ``ins`` writes (``reg_fact(register, comp)``)."""
    comps = written_components(ins)
    if not comps:
        return {}
    op = ins.opcode
    info = INSTRUCTIONS[op]
    s = [source_facts(src, reg_fact) for src in ins.srcs]
    per: dict[int, F.Fact] = {}
    if op in (Opcode.MOV, Opcode.MOVA, Opcode.ABS, Opcode.FRC):
        # (mova: the source's fact; the folder keeps it only for an exact integer)
        fn = {Opcode.ABS: F.absolute, Opcode.FRC: F.fraction}.get(op, lambda f: f)
        per = {c: fn(s[0][c]) for c in comps}
    elif op is Opcode.ADD:
        per = {c: F.add(s[0][c], s[1][c]) for c in comps}
    elif op is Opcode.SUB:
        per = {c: F.add(s[0][c], F.neg(s[1][c])) for c in comps}
    elif op is Opcode.MUL:
        per = {c: F.dot([(s[0][c], s[1][c])], None, legacy) for c in comps}
    elif op is Opcode.MAD:
        per = {c: F.dot([(s[0][c], s[1][c])], s[2][c], legacy) for c in comps}
    elif op in (Opcode.MIN, Opcode.MAX):
        fn = F.minimum if op is Opcode.MIN else F.maximum
        per = {c: fn(s[0][c], s[1][c]) for c in comps}
    elif op in (Opcode.SLT, Opcode.SGE):
        per = {c: F.compare(s[0][c], s[1][c], op is Opcode.SLT) for c in comps}
    elif op is Opcode.CMP:
        per = {c: F.select_ge0(s[0][c], s[1][c], s[2][c]) for c in comps}
    elif op is Opcode.LRP:
        per = {c: F.lerp(s[0][c], s[1][c], s[2][c], legacy) for c in comps}
    elif op in (Opcode.DP3, Opcode.DP4):
        n = 3 if op is Opcode.DP3 else 4
        v = F.dot([(s[0][i], s[1][i]) for i in range(n)], None, legacy)
        per = {c: v for c in comps}
    elif op is Opcode.DP2ADD:
        v = F.dot([(s[0][0], s[1][0]), (s[0][1], s[1][1])], s[2][3], legacy)
        per = {c: v for c in comps}
    elif info.matrix_rows and ins.srcs[1].relative is None:
        n = 4 if op in (Opcode.M4X4, Opcode.M4X3) else 3
        base = ins.srcs[1].register
        for c in comps:
            row = Register(base.file, base.index + c)
            per[c] = F.dot([(s[0][i], reg_fact(row, i)) for i in range(n)], None, legacy)
    elif op in (Opcode.TEXLD, Opcode.TEXLDP, Opcode.TEXLDB) and sampler_fact is not None:
        f = sampler_fact(ins.srcs[1].register.index)
        per = {c: f for c in comps}
    else:
        per = {c: F.TOP for c in comps}
    if ins.saturate:
        per = {c: F.saturate(f) for c, f in per.items()}
    return per
