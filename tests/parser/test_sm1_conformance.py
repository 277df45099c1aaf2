"""Wine's SM1 vectors (tests/conformance/wine_asm, wine_visual/cases_sm1_sm3.json).

* Every ``assemble`` case of vs_1_1 and ps_1_x parses into the IR, and the IR agrees with the
  expected DWORDs token by token.  The tokens are decoded here from the D3D9 formats
  (D3DSHADER_INSTRUCTION_OPCODE_TYPE, "Instruction Token", "Destination Parameter Token",
  "Source Parameter Token" in the Windows driver docs): the opcode number and the co-issue
  bit (30) of each instruction token, and of each parameter its register type (bits 28-30 and
  11-12), number (0-10), write mask (16-19), result modifier (20: saturate), shift (24-27),
  swizzle (16-23) and source modifier (24-27).  (The bytecode writer will check the DWORDs
  themselves; until then this is the independent check.)
* Every SM1 ``must_fail`` case is refused, by the parser or by the validator, with the rule
  that names its reason.
* The SM1 stage texts of the visual cases parse and validate.
* Printing every parsed program and parsing it again gives the same program.
"""
from __future__ import annotations

import json
import struct
from pathlib import Path

import pytest

import ps2asm
from ps2asm.ir import Declaration, Definition, Instruction, Opcode, Profile, print_program
from ps2asm.ir.opcodes import STATEMENT_TOKENS, opcode_for_token
from ps2asm.ir.registers import REGISTER_TYPE

CONFORMANCE = Path(__file__).resolve().parents[1] / "conformance"
SM1 = ("vs_1_1", "ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4")
NEEDS_PREPROCESSOR: set[str] = set()  # preproc-1/-2 (#line, #define) parse since preprocess.py


def _wine() -> dict:
    return json.loads((CONFORMANCE / "wine_asm" / "cases.json").read_text())


ASSEMBLE = [c for c in _wine()["assemble"] if c["profile"] in SM1]
MUST_FAIL = [c for c in _wine()["must_fail"] if c["profile"] in SM1]


def test_the_sm1_vectors_are_all_here():
    counts: dict[str, int] = {}
    for case in ASSEMBLE:
        counts[case["profile"]] = counts.get(case["profile"], 0) + 1
    assert counts == {"vs_1_1": 29, "ps_1_1": 3, "ps_1_3": 36, "ps_1_4": 20}
    fails: dict[str, int] = {}
    for case in MUST_FAIL:
        fails[case["profile"]] = fails.get(case["profile"], 0) + 1
    assert fails == {"vs_1_1": 7, "ps_1_3": 4, "ps_1_4": 1}


# -- decoding the expected tokens ------------------------------------------------------------

def _register(token: int) -> tuple[int, int]:
    kind = (token >> 28) & 7 | ((token >> 11) & 3) << 3
    return kind, token & 0x7FF


def _decode(words: list[int]) -> list[dict]:
    """The statements of an SM1 token stream (after the version token, up to END).  SM1
    instruction tokens carry no length: parameters are the following tokens with bit 31 set,
    except def's four raw values and dcl's usage token."""
    out, k = [], 1
    while words[k] != 0x0000FFFF:
        token = words[k]
        op = token & 0xFFFF
        k += 1
        if op == STATEMENT_TOKENS["def"]:
            out.append({"def": _register(words[k]), "values": words[k + 1:k + 5]})
            k += 5
            continue
        if op == STATEMENT_TOKENS["dcl"]:
            usage = words[k]
            out.append({"dcl": _register(words[k + 1]), "usage": (usage & 0x1F,
                                                                 (usage >> 16) & 0xF)})
            k += 2
            continue
        params = []
        while words[k] >> 31:
            params.append(words[k])
            k += 1
        out.append({"op": op, "coissue": bool(token >> 30 & 1), "params": params})
    return out


def _register_of(reg, profile: Profile) -> tuple[int, int]:
    kind, fixed = REGISTER_TYPE[reg.file]
    return kind, fixed if fixed is not None else reg.index


_USAGES = ("position", "blendweight", "blendindices", "normal", "psize", "texcoord",
           "tangent", "binormal", "tessfactor", "positiont", "color", "fog", "depth", "sample")


def _agree(statement, want: dict, profile: Profile) -> None:
    if isinstance(statement, Definition):
        assert want.get("def") == _register_of(statement.register, profile)
        assert [struct.unpack("<I", struct.pack("<f", v))[0] for v in statement.values] == \
            want["values"]
        return
    if isinstance(statement, Declaration):
        assert want.get("dcl") == _register_of(statement.register, profile)
        assert statement.usage is not None
        assert want["usage"] == (_USAGES.index(statement.usage.value), statement.usage_index)
        return
    assert isinstance(statement, Instruction)
    assert opcode_for_token(want["op"], profile) is statement.opcode
    assert want["coissue"] == statement.coissue
    params = list(want["params"])
    if statement.opcode is Opcode.TEXKILL:  # its operand is written as a destination token
        (token,) = params
        assert _register(token) == _register_of(statement.srcs[0].register, profile)
        assert (token >> 16) & 0xF == 0xF and statement.srcs[0].swizzle.is_identity
        return
    if statement.dst is not None:
        dst = params.pop(0)
        assert _register(dst) == _register_of(statement.dst.register, profile)
        assert (dst >> 16) & 0xF == statement.dst.mask.bits
        assert bool(dst >> 20 & 1) == statement.saturate
        shift = (dst >> 24) & 0xF
        assert (shift - 16 if shift >= 8 else shift) == statement.shift
    assert len(params) == len(statement.srcs)
    for token, src in zip(params, statement.srcs):
        assert _register(token) == _register_of(src.register, profile)
        letters = [(token >> (16 + 2 * i)) & 3 for i in range(4)]
        assert tuple(letters) == src.swizzle.components
        assert (token >> 24) & 0xF == src.modifier.token(src.negate)
        assert bool(token >> 13 & 1) == (src.relative is not None)


@pytest.mark.parametrize("case", [c for c in ASSEMBLE if c["id"] not in NEEDS_PREPROCESSOR],
                         ids=lambda c: c["id"])
def test_assemble_vectors_parse_to_the_expected_tokens(case):
    shader = ps2asm.parse(case["text"], case["id"], validate=False)
    profile = shader.profile
    words = [int(w, 16) for w in case["dwords"]]
    assert words[0] == profile.version_token
    decoded = _decode(words)
    assert len(decoded) == len(shader.program.statements)
    for statement, want in zip(shader.program.statements, decoded):
        _agree(statement, want, profile)
    # and the printer writes it back
    printed = print_program(shader.program)
    again = ps2asm.parse(printed, "<printed>", validate=False).program
    assert again == shader.program, printed
    assert print_program(again) == printed


# Which rule refuses each must_fail case, from its stated reason.
REFUSED_BY = {
    "failure-1": "coissue",  # co-issue in a vertex shader
    "failure-3": "predication",  # (p0) below vs_2_x
    "failure-5": "register-type",  # s0 in vs_1_1
    "failure-8": "duplicate-modifier",  # two shifts
    "failure-9": "operand-count",  # mov r0, r1, r2
    "failure-10": "source-modifier",  # -r2_dz
    "failure-15": "source-modifier",  # _x2 in a vertex shader
    "failure-16": "source-modifier",  # _abs below vs_3_0
    "failure-22": "register-index",  # r5 in ps_1_3
    "failure-26": "register-type",  # oC0 in ps_1_x
    "failure-32": "register-index",  # t5 in ps_1_3
    "failure-38": "address-swizzle",  # c0[a0] in vs_1_1
}


@pytest.mark.parametrize("case", MUST_FAIL, ids=lambda c: c["id"])
def test_must_fail_vectors_are_refused_with_their_reason(case):
    with pytest.raises(ps2asm.ShaderError) as err:
        ps2asm.parse(case["text"], case["id"])
    rules = [d.rule for d in err.value.diagnostics]
    assert REFUSED_BY[case["id"]] in rules, str(err.value)
    assert all(d.span is not None for d in err.value.diagnostics)


def test_every_must_fail_case_has_its_rule():
    assert set(REFUSED_BY) == {c["id"] for c in MUST_FAIL}


# -- Wine's visual tests ---------------------------------------------------------------------

def _visual_stages() -> list[tuple[str, str]]:
    data = json.loads((CONFORMANCE / "wine_visual" / "cases_sm1_sm3.json").read_text())
    out = []
    for case in data["cases"]:
        for stage in ("vs", "ps"):
            text = case.get(stage)
            if text and Profile.parse(text.split("\n", 1)[0]).major == 1:
                out.append((f"{case['id']}:{stage}", text))
    return out


# Stage texts that validate only with lenient=True, and why.
LENIENT_ONLY = {
    # "def - ps" puts ps_1_x constants in [-1, 1]; this test checks that the runtime
    # clamps a def of 1.25 and 2.0, so the runtime takes it: rule constant-range (lenient)
    "constant_clamp_ps_test/ps_1_4:ps": "constant-range",
}


@pytest.mark.parametrize("name,text", _visual_stages(), ids=lambda v: v if "\n" not in v else "")
def test_visual_stage_texts_validate(name, text):
    if name in LENIENT_ONLY:
        with pytest.raises(ps2asm.ShaderError) as err:
            ps2asm.parse(text, name)
        assert {d.rule for d in err.value.diagnostics} == {LENIENT_ONLY[name]}
        shader = ps2asm.parse(text, name, lenient=True)
    else:
        shader = ps2asm.parse(text, name)
    assert shader.info is not None
    again = ps2asm.parse(print_program(shader.program), validate=False).program
    assert again == shader.program


def test_there_are_sm1_visual_stages():
    assert len(_visual_stages()) == 65
