"""The fast line reader (parser/fast_lines.py) against the grammar of record.

Every text is parsed twice, ``parse_program(fast=True)`` and ``fast=False`` (every line
through Lark and the builder), and the outcomes must be the same: the same program with
every span (spans are left out of IR equality, so ``located`` spells them out), or the
same diagnostics (message, rule, start and end).  Inputs: random programs of every model
(``ps2asm.testing.strategies``), printed and respelt (case, blanks, comments); every file
of the repository's shader corpus and of Wine's assembler and visual vectors; and
character- and token-level mutations of those (test_parser_fuzz's edits), which are
mostly malformed lines.  The fast reader must also take the common lines: a test counts
the lines it leaves to Lark on the shipped shaders.
"""
from __future__ import annotations

import dataclasses
import json
import math
import re
import struct
import time
from pathlib import Path

import pytest
from _parser_cases import CONFORMANCE, EDGE_CASES, wine_cases
from hypothesis import given
from hypothesis import strategies as st
from test_parser_fuzz import SNIPPETS, TOKEN

from ps2asm.diagnostics import ShaderError, SourceFile, Span
from ps2asm.ir import Profile
from ps2asm.ir.printer import print_program
from ps2asm.parser import fast_lines, parse
from ps2asm.parser.parse import parse_program
from ps2asm.testing.strategies import DRAWN_PROFILES, programs

ROOT = Path(__file__).resolve().parents[2]
SHADERS = {p.name: p.read_text(encoding="utf-8")
           for p in sorted((ROOT / "shaders").glob("*.[pv]sh"))}


def _visual_texts() -> dict[str, str]:
    out = {}
    for name in ("cases.json", "cases_sm1_sm3.json"):
        path = CONFORMANCE / "wine_visual" / name
        if not path.is_file():
            continue
        for case in json.loads(path.read_text(encoding="utf-8"))["cases"]:
            for stage in ("vs", "ps"):
                if isinstance(case.get(stage), str) and case[stage].strip():
                    out[f"{case['id']}.{stage}"] = case[stage]
    return out


WINE = {f"{group}/{c['id']}": c["text"] for group in ("assemble", "must_fail")
        for c in wine_cases()[group]}
CORPUS = {**SHADERS, **{f"edge/{k}": v for k, v in EDGE_CASES.items()}, **WINE,
          **{f"visual/{k}": v for k, v in _visual_texts().items()}}


def located(node: object) -> object:
    """A node as plain data with every span (``(start, end)``) and float bits kept."""
    if isinstance(node, Span):
        return ("span", node.start, node.end)
    if isinstance(node, float):
        return ("float", "nan" if math.isnan(node) else struct.pack("<d", node))
    if dataclasses.is_dataclass(node) and not isinstance(node, type):
        return (type(node).__name__, tuple((f.name, located(getattr(node, f.name)))
                                           for f in dataclasses.fields(node)
                                           if f.name != "source"))
    if isinstance(node, (tuple, list)):
        return tuple(located(x) for x in node)
    return node


def outcome(text: str, fast: bool) -> object:
    source = SourceFile("<t>", text)
    try:
        program = parse_program(source, fast=fast)
    except ShaderError as exc:
        return ("error", tuple((d.message, d.rule, d.span and (d.span.start, d.span.end),
                                d.echo) for d in exc.diagnostics))
    for stmt in program.statements:  # every span points into the (preprocessed) text
        assert stmt.span is not None and stmt.span.source is program.span.source
    return ("program", located(program), located(program.comments))


def same_outcome(text: str) -> object:
    parse.forget_parsed_lines()
    fast = outcome(text, fast=True)
    slow = outcome(text, fast=False)
    assert fast == slow, text
    return fast


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_every_corpus_file_reads_the_same(name):
    same_outcome(CORPUS[name])


def test_the_corpus_is_there():
    # 7 shipped shaders, 184 + 48 Wine assembler cases, the visual cases' shaders
    assert len(SHADERS) >= 6 and len(WINE) == 232 and len(CORPUS) > 400


@pytest.mark.parametrize("name", sorted(SHADERS))
def test_the_shipped_shaders_need_no_lark(name, monkeypatch):
    """Every statement line of the shipped shaders is the fast reader's (the benchmark's
    figure depends on it); the version line too."""
    def refuse(*args, **kwargs):
        raise AssertionError(f"a line went to Lark: {args}")
    monkeypatch.setattr(parse, "_parsed_line", refuse)
    monkeypatch.setattr(parse, "sm2_parser", refuse)
    parse_program(SourceFile(name, SHADERS[name]))


# -- random programs of every model, printed and respelt ----------------------------------
PROFILES = sorted(p.value for p in DRAWN_PROFILES)


@st.composite
def respelt(draw, program_text: str) -> str:
    """The printed program with words in random case (the grammar is case-insensitive
    but the IR keeps no spelling), random blanks between tokens, comments, and a relative
    address's offset moved into the brackets (``c7[aL]`` as ``c[aL + 7]`` or ``c[7 + aL]``)."""
    def offset_inside(match: re.Match[str]) -> str:
        index, address = match.group(1), match.group(2)
        form = draw(st.integers(0, 2))
        return match.group(0) if form == 0 else \
            f"c[{address} + {index}]" if form == 1 else f"c[{index} + {address}]"
    program_text = re.sub(r"\bc(\d+)\[([^\]]*)\]", offset_inside, program_text)
    pieces = []
    for match in TOKEN.finditer(program_text):
        token = match.group(0)
        if token[0].isalpha() and draw(st.integers(0, 3)) == 0:
            token = token.upper()
        pieces.append(token)
        if token in (",", "[", "]", "+", "(", ")", "-") and draw(st.integers(0, 2)) == 0:
            pieces.append(draw(st.sampled_from([" ", "\t", "  ", " /* c */ "])))
        if token == "\n" and draw(st.integers(0, 5)) == 0:
            pieces.insert(len(pieces) - 1, draw(st.sampled_from(["  // x", " ; y", "\r"])))
    return "".join(pieces)


@given(st.sampled_from(PROFILES).flatmap(lambda p: programs(p, max_instructions=10))
       .flatmap(lambda program: respelt(print_program(program))))
def test_random_programs_of_every_model_read_the_same(text):
    kind, *_ = same_outcome(text)
    assert kind == "program", text  # the drawn programs are valid


@given(st.sampled_from(PROFILES).flatmap(lambda p: programs(p, max_instructions=6)))
def test_random_programs_need_no_lark(program):
    """The printed form of any drawn program is read by the fast reader alone, except the
    shapes it leaves to Lark by design (``1 - r0``)."""
    text = print_program(program)
    seen = []
    reader = fast_lines.FastLines
    original = reader.statement

    def statement(self, start, end):
        read = original(self, start, end)
        if read is None:
            seen.append(self.code[start:end])
        return read
    reader.statement = statement  # type: ignore[method-assign]
    try:
        parse_program(SourceFile("<t>", text))
    finally:
        reader.statement = original  # type: ignore[method-assign]
    assert all(re.search(r"\b1\s*-", line) for line in seen), seen


# -- malformed lines: the same diagnostics ---------------------------------------------
TEXTS = sorted(CORPUS.values())


@given(st.sampled_from(TEXTS), st.lists(st.tuples(st.sampled_from(["delete", "insert",
                                                                  "replace"]),
                                                 st.floats(0, 1), st.integers(1, 8),
                                                 st.sampled_from(SNIPPETS)),
                                       min_size=1, max_size=4))
def test_character_mutations_read_the_same(text, edits):
    for kind, where, length, snippet in edits:
        at = int(where * len(text))
        if kind == "delete":
            text = text[:at] + text[at + length:]
        elif kind == "insert":
            text = text[:at] + snippet + text[at:]
        else:
            text = text[:at] + snippet + text[at + len(snippet):]
    same_outcome(text)


@given(st.sampled_from(TEXTS), st.lists(st.tuples(st.sampled_from(["drop", "repeat", "swap",
                                                                  "insert"]),
                                                 st.floats(0, 1), st.sampled_from(SNIPPETS)),
                                       min_size=1, max_size=4))
def test_token_mutations_read_the_same(text, edits):
    tokens = [m.group(0) for m in TOKEN.finditer(text)]
    for kind, where, snippet in edits:
        if not tokens:
            break
        i = int(where * (len(tokens) - 1))
        if kind == "drop":
            del tokens[i]
        elif kind == "repeat":
            tokens.insert(i, tokens[i])
        elif kind == "swap" and i + 1 < len(tokens):
            tokens[i], tokens[i + 1] = tokens[i + 1], tokens[i]
        else:
            tokens.insert(i, snippet)
    same_outcome("".join(tokens))


# Lines at the edge of what the fast reader takes: each must read as Lark reads it.
EDGES = {
    "ps_2_0": ["mov r0, c0.", "mov r0., c0", "mov r0 , c0 ,", "mov r0,c0", "mov\tr0 ,\tc0.x ",
               "def c0, 1, 2, 3", "def c0, 1, 2, 3, 4, 5", "def c0.x, 1, 2, 3, 4",
               "def c0, 0x3f800000, -0x1, 1.5e3f, .5", "def c0, 1.5.3, 0, 0, 0",
               "def c0, - 1, -inf, nan, -nan", "def c0, 1e, 0, 0, 0", "def_sat c0, 1, 2, 3, 4",
               "defi i0, 1, 2, 3, 0xffffffff", "defi i0, 1.5, 2, 3, 4", "defb b0, true",
               "defb b0, -true", "dcl_2d s0", "dcl_pp_pp t0", "dcl t0, t1", "dcl_cube s1.x",
               "mov r0, -b0", "mov r0, !c0", "mov -r0, c0", "mov r0, c0[a0.x]",
               "mov r0, c[2]", "mov r0, c0 .x", "mov r0, c0.xyzwx", "mov r0.yx, c0",
               "add_sat_sat r0, r1, r2", "add_x2 r0, r1, r2", "texld r0, t0, s0, s1",
               "mov r0, r1_bx2", "mov r0, r1_abs", "mov r0, v0", "mov oC0, r0 mov oC1, r0",
               "(p0) mov r0, r1", "+ mov r0, r1", "ps_2_0", "mov r0, c0 // x", "nop r0",
               "endif", "mov r0, c0,", "mov r0, c00", "mov r0, c9999999", "mOv R0, C0.XyZw",
               "mov r0, c0[", "mov r0, c0]", "mov r0, c0[a0.x + ]", "mov r0, 1 - r1",
               "mov r0, ٣", "mov r0, c\u00b2", "def c0, ٣, 0, 0, 0", "mov r0,\u00a0c0"],
    "vs_2_0": ["mov r0, c[a0.x + 12]", "mov r0, c[12 + a0.x + 3]", "mov r0, c4[aL]",
               "mov r0, c[aL + 3]", "mov r0, c[a0.x + a0.y]", "mov r0, c[a0.x - 1]",
               "mov r0, c[a0.x + 1.5]", "mov r0, c[r0.x]", "mov r0, c0[a0]",
               "mov r0, c0[a0.xyww]", "mov r0, v[a0.x]", "mov r0[a0.x], c0", "m4x4 oPos, v0, c0",
               "mova a0.x, c0.x", "mov r0, c[2 + 10 + 12]", "mov r0, c[ a0.x+12 ]",
               "mov r0, c[0x10]", "mov r0, c[aL.x]", "mov r0, c[999999999]",
               "mov oPos, c0 mov oT0, c1", "if b0", "if !b0", "loop aL, i0", "callnz l0, !b0"],
    "vs_3_0": ["(p0) mov r0, r1", "(!p0.x) add r1, r2, r3", "( p0 . x ) mov r0, r1",
               "(-p0) mov r0, r1", "(p0[a0.x]) mov r0, r1", "(r0) mov r0, r1",
               "(p0) dcl_texcoord o0", "(p0) def c0, 1, 2, 3, 4", "mov o[a0.x], r0",
               "mov r0, v[aL + 2]", "mov r0, r1_abs", "mov r0_abs, r1", "setp_gt p0, r0, r1",
               "if_lt r0.x, r1.x", "break_ne r0.x, c0.x", "mov r0, !p0", "mov r0, -p0",
               "dcl_texcoord3 o3.xy", "texldl r0, r1, s0", "(p0) + mov r0, r1"],
    "ps_1_4": ["+ mov r0.a, r1", "mov r0, 1 - r1", "add_x2 r0, r1_bx2, r2_bias",
               "add_x2_d2 r0, r1, r2", "texld r0, t0_dz", "phase", "+ dcl t0",
               "mov_sat r0, -r1_bx2", "mov r0, r1_x2", "mov r0, r1_abs", "mov r0, -r1_dw.xyz",
               "texcrd r0.rgb, t0_db"],
    "ps_1_1": ["tex t0", "texm3x3pad t1, t0_bx2", "+mov r0.a, t0", "mov r0, c0 +mov r0.a, c1",
               "cnd r0, r0.a, r1, r2"],
}


@pytest.mark.parametrize("profile,line", [(p, line) for p, lines in EDGES.items()
                                          for line in lines])
def test_edge_lines_read_the_same(profile, line):
    same_outcome(f"{profile}\n{line}\n")
    same_outcome(f"  {profile.upper()}  \r\n  {line}\r\n")


@pytest.mark.parametrize("version", ["ps_2_0", "PS.2.0", "ps_2_0 ", "ps_9_9", "ps_2_0 mov",
                                     "ps_2_0x", "pſ_2_0", "ps_1_0", "vs.3.0", "ps_2_sw"])
def test_version_lines_read_the_same(version):
    same_outcome(f"{version}\nmov r0, c0\n")


def test_a_fast_line_has_every_span():
    program = parse_program(SourceFile("<t>", "vs_3_0\n (!p0.y) add_sat r1.xy, -c[a0.x + 2]"
                                                  ".x, r2_abs\n"))
    (ins,) = program.statements
    text = program.span.source.text
    assert text[ins.span.start:ins.span.end] == "(!p0.y) add_sat r1.xy, -c[a0.x + 2].x, r2_abs"
    assert text[ins.opcode_span.start:ins.opcode_span.end] == "add_sat"
    assert ins.predicate is not None
    assert text[ins.predicate.span.start:ins.predicate.span.end] == "!p0.y"
    assert text[ins.dst.span.start:ins.dst.span.end] == "r1.xy"
    assert [text[s.span.start:s.span.end] for s in ins.srcs] == ["-c[a0.x + 2].x", "r2_abs"]
    assert ins.srcs[0].register.index == 2 and ins.srcs[1].modifier.value == "abs"
    assert Profile(program.profile) is Profile.VS_3_0


def test_nodes_built_field_by_field_are_the_constructors_nodes(monkeypatch):
    """fast_lines fills the instance dicts of Span/Src/Dst/Instruction itself (their frozen
    __init__ is most of a line's cost): the nodes must be the ones the constructors make,
    field for field, and the plain constructors must take over when the check fails."""
    assert fast_lines._DIRECT  # the fields named there are the dataclasses' own
    text = SHADERS["hologram.psh"]
    direct = outcome(text, fast=True)
    monkeypatch.setattr(fast_lines, "_DIRECT", False)
    assert outcome(text, fast=True) == direct == outcome(text, fast=False)
    line = "vs_3_0\n(!p0.x) add_sat r1.xy, -c[a0.x + 2].x, r2_abs\n"
    program = parse_program(SourceFile("<t>", line))
    monkeypatch.setattr(fast_lines, "_DIRECT", True)
    again = parse_program(SourceFile("<t>", line))
    (ins,), (built,) = program.statements, again.statements
    for node, other in [(ins, built), (ins.dst, built.dst), (ins.srcs[0], built.srcs[0]),
                        (ins.span, built.span)]:
        assert type(node) is type(other) and vars(node).keys() == vars(other).keys()
        assert located(node) == located(other) and node == other and hash(node) == hash(other)


def _parse_seconds(text: str) -> float:
    """Best CPU time of three parses (CPU time: wall time on a loaded machine counts the
    other processes that interrupt the longer run)."""
    best = float("inf")
    for _ in range(3):
        start = time.process_time()
        try:
            parse_program(SourceFile("<t>", text))
        except ShaderError:
            pass
        best = min(best, time.process_time() - start)
    return best


@pytest.mark.parametrize("prefix,suffix", [("mov", "("), ("mov r0.x", ")"), ("mov r0, c[", "1 x]"),
                                           ("(p0", "x"), ("def c0,", "-"), ("", "x(")])
def test_long_blank_runs_cost_linear_time(prefix, suffix):
    """A line whose blanks run long before a character that fails the fast reader's match
    (a block comment becomes blanks) is given up in one pass: 8 times the blanks cost about
    8 times the time (a quadratic retry of every split of the run would cost 64 times)."""
    def text(blanks: int) -> str:
        return f"ps_2_0\n{prefix}{' ' * blanks}{suffix}\n" * 20
    small, large = _parse_seconds(text(2000)), _parse_seconds(text(16000))
    assert large <= 24 * small + 0.05, (small, large)
