"""The instruction table's per-profile columns and token numbers against the D3D9 reference.

The expected values are transcribed from the documentation, not computed from the table:
- D3DSHADER_INSTRUCTION_OPCODE_TYPE (d3d9types.h; learn.microsoft.com windows-hardware/
  drivers/ddi/d3d9types/ne-d3d9types-_d3dshader_instruction_opcode_type): the enum's order;
- "ps_1_1, ps_1_2, ps_1_3, ps_1_4 Instructions" (dx9-graphics-reference-asm-ps-instructions-
  ps-1-x): slots and the versions that have each instruction;
- "Instructions - vs_1_1", "ps_2_x Instructions", "ps_3_0 Instructions", "Instructions -
  vs_3_0" and "Vertex Shader Differences" (vs_2_x's new instructions).
"""
from __future__ import annotations

import pytest

from ps2asm.ir import (
    INSTRUCTIONS,
    PROFILES,
    STATEMENT_TOKENS,
    Opcode,
    Profile,
    Role,
    opcode_for_token,
)

# The enum in header order; D3DSIO_DEFI = 48 is followed by D3DSIO_TEXCOORD = 64.
_ENUM_0 = ("nop mov add sub mad mul rcp rsq dp3 dp4 min max slt sge exp log lit dst lrp frc "
           "m4x4 m4x3 m3x4 m3x3 m3x2 call callnz loop ret endloop label DCL pow crs sgn abs nrm "
           "sincos rep endrep if ifc else endif break breakc mova DEFB DEFI").split()
_ENUM_64 = ("texcoord texkill tex texbem texbeml texreg2ar texreg2gb texm3x2pad texm3x2tex "
            "texm3x3pad texm3x3tex RESERVED0 texm3x3spec texm3x3vspec expp logp cnd DEF "
            "texreg2rgb texdp3tex texm3x2depth texdp3 texm3x3 texdepth cmp bem dp2add dsx dsy "
            "texldd setp texldl breakp").split()
DOC_TOKENS = {name: i for i, name in enumerate(_ENUM_0)} | \
    {name: 64 + i for i, name in enumerate(_ENUM_64)} | {"phase": 0xFFFD}


def test_every_instruction_has_its_d3dsio_number():
    # texld/texldp/texldb share D3DSIO_TEX; texcrd shares D3DSIO_TEXCOORD (their docs say so)
    aliases = {"texld": "tex", "texldp": "tex", "texldb": "tex", "texcrd": "texcoord"}
    got = {op.value: info.token for op, info in INSTRUCTIONS.items()}
    want = {op.value: DOC_TOKENS[aliases.get(op.value, op.value)] for op in Opcode}
    assert got == want
    # and every D3DSIO instruction of the header is a row (the statements are apart)
    rows = {aliases.get(op.value, op.value) for op in Opcode}
    assert {n for n in DOC_TOKENS if n.islower()} == rows


def test_statement_tokens():
    assert STATEMENT_TOKENS == {"dcl": DOC_TOKENS["DCL"], "def": DOC_TOKENS["DEF"],
                                "defi": DOC_TOKENS["DEFI"], "defb": DOC_TOKENS["DEFB"],
                                "comment": 0xFFFE, "end": 0xFFFF}
    assert (STATEMENT_TOKENS["dcl"], STATEMENT_TOKENS["def"], STATEMENT_TOKENS["defi"],
            STATEMENT_TOKENS["defb"]) == (31, 81, 48, 47)


# "ps_1_1, ps_1_2, ps_1_3, ps_1_4 Instructions": slots in each of 1_1, 1_2, 1_3, 1_4 (None:
# not in that version).  cmp and dp4: "1 slot in ps_1_4; 2 slots in ps_1_2 and ps_1_3";
# texbeml: "1 + 1" (one texture and one arithmetic instruction).
PS_1_X = {
    "add": (1, 1, 1, 1), "bem": (None, None, None, 2), "cmp": (None, 2, 2, 1),
    "cnd": (1, 1, 1, 1), "dp3": (1, 1, 1, 1), "dp4": (None, 2, 2, 1), "lrp": (1, 1, 1, 1),
    "mad": (1, 1, 1, 1), "mov": (1, 1, 1, 1), "mul": (1, 1, 1, 1), "nop": (0, 0, 0, 0),
    "sub": (1, 1, 1, 1), "tex": (1, 1, 1, None), "texbem": (1, 1, 1, None),
    "texbeml": (2, 2, 2, None), "texcoord": (1, 1, 1, None), "texcrd": (None, None, None, 1),
    "texdepth": (None, None, None, 1), "texdp3": (None, 1, 1, None),
    "texdp3tex": (None, 1, 1, None), "texkill": (1, 1, 1, 1), "texld": (None, None, None, 1),
    "texm3x2depth": (None, None, 1, None), "texm3x2pad": (1, 1, 1, None),
    "texm3x2tex": (1, 1, 1, None), "texm3x3": (None, 1, 1, None),
    "texm3x3pad": (1, 1, 1, None), "texm3x3spec": (1, 1, 1, None),
    "texm3x3tex": (1, 1, 1, None), "texm3x3vspec": (1, 1, 1, None),
    "texreg2ar": (1, 1, 1, None), "texreg2gb": (1, 1, 1, None),
    "texreg2rgb": (None, 1, 1, None), "phase": (None, None, None, 0),
}

# "Instructions - vs_1_1": every instruction and its slots.
VS_1_1 = {"add": 1, "dp3": 1, "dp4": 1, "dst": 1, "exp": 10, "expp": 1, "frc": 3, "lit": 1,
          "log": 10, "logp": 1, "m3x2": 2, "m3x3": 3, "m3x4": 4, "m4x3": 3, "m4x4": 4,
          "mad": 1, "max": 1, "min": 1, "mov": 1, "mul": 1, "nop": 1, "rcp": 1, "rsq": 1,
          "sge": 1, "slt": 1, "sub": 1}


def _column(profile: str) -> dict[str, int]:
    return {op.value: info.slots(profile) for op, info in INSTRUCTIONS.items()
            if info.available(profile)}


@pytest.mark.parametrize("i, profile", list(enumerate(["ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4"])))
def test_ps_1_x_columns(i, profile):
    assert _column(profile) == {n: s[i] for n, s in PS_1_X.items() if s[i] is not None}


def test_vs_1_1_column():
    assert _column("vs_1_1") == VS_1_1


# "ps_3_0 Instructions" (texld 1, texldp 3, texldl 2 without a cube map; texkill 2)
PS_3_0 = {"abs": 1, "add": 1, "break": 1, "breakc": 3, "breakp": 3, "call": 2, "callnz": 3,
          "cmp": 1, "crs": 2, "dp2add": 2, "dp3": 1, "dp4": 1, "dsx": 2, "dsy": 2, "else": 1,
          "endif": 1, "endloop": 2, "endrep": 2, "exp": 1, "frc": 1, "if": 3, "ifc": 3,
          "label": 0, "log": 1, "loop": 3, "lrp": 2, "m3x2": 2, "m3x3": 3, "m3x4": 4,
          "m4x3": 3, "m4x4": 4, "mad": 1, "max": 1, "min": 1, "mov": 1, "mul": 1, "nop": 1,
          "nrm": 3, "pow": 3, "rcp": 1, "rep": 3, "ret": 1, "rsq": 1, "setp": 1, "sincos": 8,
          "sub": 1, "texkill": 2, "texld": 1, "texldb": 6, "texldl": 2, "texldd": 3,
          "texldp": 3}


def test_ps_3_0_column():
    assert _column("ps_3_0") == PS_3_0


def test_ps_2_x_is_ps_2_0_plus_flow_gradients_and_predication():
    # "ps_2_x Instructions": new are the static and dynamic flow control, dsx/dsy, texldd,
    # setp_comp (texld/texldp/texldb/texkill cost 1 without NOTEXINSTRUCTIONLIMIT)
    new = set(_column("ps_2_x")) - set(_column("ps_2_0"))
    assert new == {"break", "breakc", "breakp", "call", "callnz", "else", "endif", "endrep",
                   "if", "ifc", "label", "rep", "ret", "setp", "dsx", "dsy", "texldd"}
    assert not set(_column("ps_2_0")) - set(_column("ps_2_x"))


def test_vs_2_x_and_vs_3_0_add_what_the_differences_page_lists():
    # "Vertex Shader Differences": vs_2_x adds break, break_comp, breakp, callnz pred,
    # if_comp, if pred, setp_comp; vs_3_0 adds texldl
    assert set(_column("vs_2_x")) - set(_column("vs_2_0")) == \
        {"break", "breakc", "breakp", "ifc", "setp"}
    assert set(_column("vs_3_0")) - set(_column("vs_2_x")) == {"texldl"}
    assert _column("vs_3_0")["texldl"] == 2


def test_columns_cover_every_profile_and_nothing_else():
    assert PROFILES == tuple(p.value for p in Profile)
    for info in INSTRUCTIONS.values():
        assert {p for p, _ in info.profile_slots} <= set(PROFILES)
        assert info.profile_slots, info.opcode  # every row exists somewhere


@pytest.mark.parametrize("token, profile, controls, opcode", [
    (66, "ps_1_1", 0, Opcode.TEX), (66, "ps_1_3", 0, Opcode.TEX),
    (66, "ps_1_4", 0, Opcode.TEXLD), (66, "ps_2_0", 0, Opcode.TEXLD),
    (66, "ps_2_0", 1, Opcode.TEXLDP), (66, "ps_3_0", 2, Opcode.TEXLDB),
    (64, "ps_1_2", 0, Opcode.TEXCOORD), (64, "ps_1_4", 0, Opcode.TEXCRD),
    (41, "vs_3_0", 3, Opcode.IFC), (94, "ps_2_x", 5, Opcode.SETP),
    (95, "vs_3_0", 0, Opcode.TEXLDL), (37, "ps_3_0", 0, Opcode.SINCOS),
    (66, "vs_2_0", 0, None), (95, "ps_2_0", 0, None), (80, "ps_2_0", 0, None),
    (200, "ps_3_0", 0, None)])
def test_one_token_means_one_instruction_per_profile(token, profile, controls, opcode):
    assert opcode_for_token(token, profile, controls) is opcode


def test_no_two_rows_share_a_token_in_one_profile():
    for p in PROFILES:
        seen = {}
        for op, info in INSTRUCTIONS.items():
            if info.available(p):
                key = (info.token, info.token_controls)
                assert key not in seen, (p, op, seen.get(key))
                seen[key] = op


def test_sincos_takes_one_source_in_shader_model_3():
    info = INSTRUCTIONS[Opcode.SINCOS]
    assert info.roles_in("vs_3_0") == info.roles_in("ps_3_0") == (Role.SCALAR,)
    assert info.roles_in("vs_2_0") == (Role.SCALAR, Role.SINCOS_CONST, Role.SINCOS_CONST)
    assert info.roles_in("ps_2_x") == info.roles
    assert INSTRUCTIONS[Opcode.TEXLD].roles_in("ps_1_4") == (Role.COORD,)
    assert INSTRUCTIONS[Opcode.TEXLD].reads_in("ps_1_4") == ("coord",)


def test_comparison_instructions():
    cmp_ops = {op for op, info in INSTRUCTIONS.items() if info.compares}
    assert cmp_ops == {Opcode.IFC, Opcode.BREAKC, Opcode.SETP}
    assert {INSTRUCTIONS[op].mnemonic for op in cmp_ops} == \
        {"if_comp", "break_comp", "setp_comp"}


def test_sm2_profiles_lack_every_new_instruction():
    new = {Opcode.TEX, Opcode.TEXBEM, Opcode.CND, Opcode.BEM, Opcode.PHASE, Opcode.TEXLDL,
           Opcode.TEXLDD, Opcode.DSX, Opcode.DSY, Opcode.SETP, Opcode.BREAK, Opcode.BREAKC,
           Opcode.BREAKP, Opcode.IFC, Opcode.TEXCRD, Opcode.TEXDEPTH}
    for op in new:
        assert not INSTRUCTIONS[op].available(Profile.VS_2_0), op
        assert not INSTRUCTIONS[op].available(Profile.PS_2_0), op
