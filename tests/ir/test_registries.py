"""Every per-opcode registry covers every opcode the instruction table says it must.

The opcodes a registry deliberately leaves out are derived from table columns (kind, has_dst,
roles), each with its reason, never listed by hand.  The second half checks the table's own
columns against facts that do not come from the table (mnemonics, the kernels' values).
"""
from __future__ import annotations

import re

import numpy as np
import pytest

import ps2asm
from ps2asm.analysis.origins import REPLAY
from ps2asm.glsl.rules import RULES
from ps2asm.interp.flow import FLOW_OPCODES
from ps2asm.interp.kernels import KERNELS, Arith
from ps2asm.interp.sm1_texture import STEPS as SM1_STEPS
from ps2asm.interp.stages import PS_1_X
from ps2asm.ir import (
    ENGINE_SUPPORT,
    INSTRUCTIONS,
    MACROS,
    TEXTURE_LOOKUPS,
    Kind,
    Lookup,
    Opcode,
    Register,
    RegisterFile,
    RegisterFiles,
    Role,
    Roles,
    Trait,
    undefined_after,
)
from ps2asm.numerics.formats import get_format
from ps2asm.numerics.profiles import get_profile
from ps2asm.passes.transfer import TRANSFERS
from ps2asm.testing.sm1_programs import drawn_opcodes
from ps2asm.testing.strategies import BUILDERS, DYNAMIC_FLOW, FLOW_CLOSER
from ps2asm.validate.operands import OPCODE_CHECKS

ALL = set(Opcode)


def needed(engine: str, kind: Kind | None = None, with_dst: bool | None = None) -> set[Opcode]:
    """The opcodes available in some profile ``engine`` supports (ir.profiles.ENGINE_SUPPORT),
    optionally of one kind or with/without a destination: what its registry must cover.
    Instructions of other models get their semantics with the engines' support for them."""
    return {op for op, info in INSTRUCTIONS.items()
            if any(info.available(p) for p in ENGINE_SUPPORT[engine])
            and (kind is None or info.kind is kind)
            and (with_dst is None or info.has_dst == with_dst)}


def covers(registry, engine: str, **kw) -> None:
    want = needed(engine, **kw)
    assert want, "an engine with no profile has nothing to check"
    assert want <= set(registry), sorted(want - set(registry))
    assert set(registry) <= ALL


def test_the_table_has_one_row_per_opcode():
    assert set(INSTRUCTIONS) == ALL
    assert all(info.opcode is op for op, info in INSTRUCTIONS.items())


def test_interpreter_kernels_cover_the_arithmetic():
    # texture instructions run in interp/texturing.py (ps_1_x: interp/sm1_texture.py), flow
    # control in interp/flow.py; the arithmetic that reads texture-stage state (bem) and the
    # ps_1_4 phase marker (it changes registers) run in sm1_texture.py too
    stage_state = {op for op, info in INSTRUCTIONS.items() if Trait.STAGE_STATE in info.traits}
    covers(set(KERNELS) | (stage_state & set(SM1_STEPS)), "interpreter", kind=Kind.ARITHMETIC)
    covers(FLOW_OPCODES | {Opcode.PHASE} & set(SM1_STEPS), "interpreter", kind=Kind.FLOW)
    # and nothing of another kind slipped in
    assert all(INSTRUCTIONS[op].kind is Kind.ARITHMETIC for op in KERNELS)
    assert all(INSTRUCTIONS[op].kind is Kind.FLOW for op in FLOW_OPCODES)
    assert not stage_state & set(KERNELS)


def test_sm1_steps_cover_the_ps_1_x_texture_instructions():
    ps1 = ("ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4")
    texture = {op for op, info in INSTRUCTIONS.items()
               if info.kind is Kind.TEXTURE and any(info.available(p) for p in ps1)}
    stage_state = {op for op, info in INSTRUCTIONS.items() if Trait.STAGE_STATE in info.traits}
    assert set(SM1_STEPS) == texture | stage_state | {Opcode.PHASE}


def test_glsl_rules_cover_every_opcode():
    covers(RULES, "glsl")


def test_range_transfer_covers_every_instruction_with_a_destination():
    # the ones without a destination write no register, so have no result facts; the passes
    # run on what the validator accepted
    covers(TRANSFERS, "interpreter", with_dst=True)  # specialize runs what the interpreter runs


def test_exact_replay_covers_every_instruction_with_a_destination():
    # the ones without a destination write nothing a deviation could appear in
    covers(REPLAY, "interpreter", with_dst=True)


def test_the_completeness_rule_follows_engine_support():
    # the rule is derived, not a hand list: the interpreter (SM1, SM2, 2_x and SM3) needs
    # exactly the instructions of those models
    models = ("vs_1_1", "ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4",
              "vs_2_0", "ps_2_0", "vs_2_x", "ps_2_x", "vs_3_0", "ps_3_0")
    runs = {op for op, info in INSTRUCTIONS.items() if any(info.available(p) for p in models)}
    assert needed("interpreter") == runs
    assert Opcode.TEXBEM in runs and Opcode.SETP in runs and Opcode.TEXLDL in runs
    # and a table row that no model the interpreter runs has is not asked of it
    assert needed("glsl") == {op for op, info in INSTRUCTIONS.items()
                              if any(info.available(p) for p in ENGINE_SUPPORT["glsl"])}


def test_exact_replay_docstring_names_the_modelled_instructions():
    import ps2asm.analysis.origins as origins
    line = re.search(r"Modelled exactly: ([a-z0-9 ]+) and _sat", origins.__doc__)[1]
    traced = REPLAY[Opcode.NRM]  # the rule of an instruction that is not modelled
    modelled = {op.value for op, rule in REPLAY.items() if rule is not traced}
    assert set(line.split()) == modelled


def test_program_strategies_draw_every_body_instruction():
    # programs() draws for the profiles the interpreter runs: ps_1_x from sm1_programs (its
    # drawn_opcodes, read from the choices the drawer makes), the others from BUILDERS
    assert set(BUILDERS) <= ALL
    for profile in ENGINE_SUPPORT["interpreter"]:
        body = {op for op, info in INSTRUCTIONS.items() if info.available(profile)
                and info.kind in (Kind.ARITHMETIC, Kind.TEXTURE)}
        if profile in PS_1_X:
            # nop takes no slot of ps_1_x's budgets, so a budgeted draw never holds one
            slotless = {op for op in body if not INSTRUCTIONS[op].slots(profile)}
            assert slotless == {Opcode.NOP}, profile
            assert body - slotless <= drawn_opcodes(profile), (profile, body - slotless -
                                                                drawn_opcodes(profile))
            flow = {op for op, info in INSTRUCTIONS.items() if info.available(profile)
                    and info.kind is Kind.FLOW}
            assert flow <= drawn_opcodes(profile), profile  # ps_1_4's phase
        else:
            assert body <= set(BUILDERS), (profile, body - set(BUILDERS))
    # flow control comes from flow_block: rep/loop/if blocks with their closers and else
    drawn = set(FLOW_CLOSER) | set(FLOW_CLOSER.values()) | {Opcode.IF, Opcode.ELSE,
                                                            Opcode.ENDIF} | set(DYNAMIC_FLOW)
    # subroutines (the ops taking a label operand) and ret come from call() and subroutines()
    flow = {op for op, info in INSTRUCTIONS.items() if info.kind is Kind.FLOW and any(
        info.available(p) for p in ENGINE_SUPPORT["interpreter"] - PS_1_X)}
    subroutines = {op for op in flow if Role.LABEL in INSTRUCTIONS[op].roles}
    assert drawn | subroutines | {Opcode.RET} == flow
    assert not drawn & subroutines


def test_validator_checks_the_paired_operands():
    # the per-opcode rules: two operands of one role that must name different registers
    # (sincos's two constants, sgn's two scratch temporaries); everything else the
    # validator checks from the table's columns
    paired = {op for op in needed("validator")
              if any(INSTRUCTIONS[op].roles.count(r) == 2
                     for r in (Role.SINCOS_CONST, Role.SCRATCH))}
    assert set(OPCODE_CHECKS) == paired == {Opcode.SINCOS, Opcode.SGN}


# -- the columns against facts from elsewhere ------------------------------------------------

def test_matrix_shape_is_what_the_mnemonic_says():
    # m<width>x<rows>: src0 . row for each of <rows> consecutive registers
    for op in Opcode:
        info = INSTRUCTIONS[op]
        m = re.fullmatch(r"m(\d)x(\d)", op.value)
        if m is None:
            assert (info.matrix_rows, info.matrix_width) == (0, 0)
            continue
        assert op in MACROS
        assert (info.matrix_width, info.matrix_rows) == (int(m[1]), int(m[2]))
        assert info.reads[0] == "xyzw"[:int(m[1])]


def test_lookup_kinds():
    kinds = {op: INSTRUCTIONS[op].lookup for op in Opcode}
    assert {op for op, k in kinds.items() if k is not Lookup.NONE} == TEXTURE_LOOKUPS == \
        {Opcode.TEXLD, Opcode.TEXLDP, Opcode.TEXLDB, Opcode.TEXLDL, Opcode.TEXLDD}
    assert [kinds[op] for op in (Opcode.TEXLD, Opcode.TEXLDP, Opcode.TEXLDB, Opcode.TEXLDL,
                                 Opcode.TEXLDD)] == \
        [Lookup.PLAIN, Lookup.PROJECTED, Lookup.BIASED, Lookup.LOD, Lookup.GRADIENTS]
    assert kinds[Opcode.TEXKILL] is Lookup.NONE


def _ins(text: str, profile: str = "vs_2_0"):
    head = "vs_2_0\ndcl_position v0\n" if profile == "vs_2_0" else "ps_2_0\n"
    return ps2asm.parse(head + text + "\n", validate=False).program.instructions[0]


def test_sgn_leaves_its_scratch_registers_undefined():
    ins = _ins("sgn r0.xy, v0, r1, r2")
    t = RegisterFile.TEMP
    assert set(undefined_after(ins)) == {(Register(t, n), c) for n in (1, 2) for c in range(4)}


def test_sincos_leaves_the_rest_of_xyz_undefined():
    ins = _ins("sincos r0.y, v0.x, c8, c9")
    r0 = Register(RegisterFile.TEMP, 0)
    assert set(undefined_after(ins)) == {(r0, 0), (r0, 2)}  # w is kept
    assert undefined_after(_ins("mad r0.y, v0, v0, v0")) == ()


def test_only_the_undefining_and_a0_writing_ops_do_not_fold():
    assert {op for op, info in INSTRUCTIONS.items() if not info.folds} == \
        {op for op, info in INSTRUCTIONS.items() if info.leaves_undefined} | {Opcode.MOVA}


_RNG = np.random.default_rng(9)


def _sources(n: int, lanes: int = 64):
    vals = np.concatenate([_RNG.uniform(-3, 3, lanes - 8).astype(np.float32),
                           np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 1.0, -1.0, 0.5],
                                    np.float32)])
    return [[_RNG.permutation(vals) for _ in range(4)] for _ in range(n)]


@pytest.mark.parametrize("op", sorted(op for op in needed("interpreter")
                                      if INSTRUCTIONS[op].exact_result))
@pytest.mark.parametrize("profile", ["ieee", "d3d9", "r300"])
def test_exact_results_need_no_rounding(op, profile):
    """What the interpreter's no-rounding shortcut relies on: a ``selects`` result is one of
    the selected sources up to sign, bit for bit; a small-integer result is -1, 0 or 1."""
    info = INSTRUCTIONS[op]
    prof = get_profile(profile)
    a = Arith(get_format("fp32"), prof, np.float32)
    s = _sources(len(info.roles))
    out = KERNELS[op](a, s, (0, 1, 2, 3))
    for c in range(4):
        got = np.asarray(out[c], np.float32).view(np.uint32) & 0x7FFFFFFF  # sign dropped
        if info.selects:
            ok = np.zeros(got.shape, bool)
            for k in info.selects:
                ok |= got == (s[k][c].view(np.uint32) & 0x7FFFFFFF)
        else:
            v = np.asarray(out[c], np.float32)
            ok = np.isin(v, (-1.0, 0.0, 1.0)) | (np.isnan(v) & np.isnan(s[0][c]))
        assert ok.all(), (op, c)


@pytest.mark.parametrize("plain,enum", [(RegisterFiles, RegisterFile), (Roles, Role)])
def test_plain_member_tables_list_every_member_itself(plain, enum):
    # ir.RegisterFiles and ir.Roles are the enums' members as plain attributes (hot loops
    # read them): every member, the very same objects, nothing else
    listed = {name: value for name, value in vars(plain).items() if not name.startswith("_")}
    assert listed.keys() == enum.__members__.keys()
    assert all(listed[name] is member for name, member in enum.__members__.items())
