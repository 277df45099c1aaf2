"""The C-style preprocessor (parser/preprocess.py): directives, macro expansion, #if
expressions, includes, and diagnostics that point at the text as written.

References: GCC's ``cpp`` (run on the same text where it is installed), C's rules for the
hand-written expression values, and Wine's preproc vectors (their DWORDs, decoded here).
"""
from __future__ import annotations

import re
import shutil
import struct
import subprocess

import pytest
from _parser_cases import wine_cases

import ps2asm
from ps2asm.diagnostics import SourceFile
from ps2asm.ir import Profile
from ps2asm.ir.profiles import supports
from ps2asm.parser import parse_program
from ps2asm.parser import preprocess as pp


def expand(text: str, **kw) -> str:
    result = pp.preprocess(SourceFile("t.vsh", text), **kw)
    assert not result.problems, [d.render() for d in result.problems]
    return result.source.text


def errors(text: str, name: str = "bad.vsh", **kw) -> list[str]:
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(text, name, **kw)
    return [d.render() for d in info.value.diagnostics]


# -- Wine's preproc vectors ------------------------------------------------------------
PREPROC = {c["id"]: c for c in wine_cases()["assemble"] if c["id"].startswith("preproc-")}
FILES = {0: "r", 1: "v", 2: "c"}  # D3DSPR_TEMP, D3DSPR_INPUT, D3DSPR_CONST


def decode(dwords: list[str]) -> list[tuple[int, list[str]]]:
    """(opcode, registers) of each instruction of a vs_1_1 token stream: parameter tokens
    have bit 31 set; the register type is bits 28..30 plus 11..12, the number bits 0..10."""
    words = [int(w, 16) for w in dwords]
    assert words[0] == 0xFFFE0101 and words[-1] == 0x0000FFFF
    program: list[tuple[int, list[str]]] = []
    for word in words[1:-1]:
        if word & 0x80000000:
            kind = ((word >> 28) & 7) | ((word >> 8) & 0x18)
            program[-1][1].append(f"{FILES[kind]}{word & 0x7FF}")
        else:
            program.append((word & 0xFFFF, []))
    return program


D3DSIO = {"mov": 1, "add": 2}


def program_of(shader_program) -> list[tuple[int, list[str]]]:
    return [(D3DSIO[ins.opcode.value], [f"{ins.dst.register}"] +
             [f"{src.register}" for src in ins.srcs]) for ins in shader_program.instructions]


def test_the_three_preproc_vectors_are_there():
    assert sorted(PREPROC) == ["preproc-0", "preproc-1", "preproc-2"]


@pytest.mark.parametrize("case_id", sorted(PREPROC))
def test_wine_preproc_vectors_give_the_program_their_dwords_say(case_id):
    """Preprocessed, each vector is vs.1.1 plus the instructions its DWORDs encode.  The
    parser reads the add/mov/c# subset under vs_2_0 until vs_1_1 opens (issue 10, sm1)."""
    case = PREPROC[case_id]
    source = SourceFile("wine.vsh", case["text"])
    scanned_text = pp.preprocess(source).source.text if pp.has_directives(case["text"]) \
        else case["text"]
    if supports("parser", Profile.VS_1_1):
        program = parse_program(SourceFile("wine.vsh", case["text"]))
    else:
        version = re.search(r"(?m)^\s*vs\.1\.1\s*$", scanned_text)
        assert version is not None
        program = parse_program(SourceFile("wine.vsh", scanned_text[:version.start()] + "vs_2_0"
                                           + scanned_text[version.end():]))
    assert program_of(program) == decode(case["dwords"])


def test_preproc_2_joins_the_continued_define():
    text = PREPROC["preproc-2"]["text"]
    assert expand(text).split("\n")[:2] == ["vs.1.1", "mov r0, c0[ 1 + 2 +3 + 4 ]"]


def test_preproc_1_line_directive_names_the_file():
    text = PREPROC["preproc-1"]["text"] + "mov r0, q1\n"
    source = pp.preprocess(SourceFile("wine.vsh", text)).source
    file, offset, name, shift = source.original(source.text.index("q1"))
    assert (name, file.location(offset)[0] + shift) == ("vertex.vsh", 2)


# -- directives against GCC's cpp --------------------------------------------------------
CPP_CASES = [
    "#define A r0\n#define B(x, y) add x, y, A\nB(r1, c0)\nmov A, B\n",
    "#define F(x) F(x x)\nF(r0)\n",  # not re-expanded inside itself
    "#define X Y\n#define Y X\nmov X, Y\n",  # mutual recursion stops
    "#define N 3\n#if N * 2 == 6 && defined(N)\nyes\n#elif 1\nno\n#else\nnever\n#endif\n",
    "#if 0\n#if 1\nno\n#endif\n#elif defined N\nno2\n#else\nyes\n#endif\n",
    "#define G(a) a + 1\n#define H G(G(2))\nmov r0, c[H]\n",
    "#define V 1\n#undef V\n#ifdef V\nno\n#endif\n#ifndef V\nyes V\n#endif\n",
    "#define LONG add r0, \\\n  r1, r2\nLONG\n",
    "#define E()  nop\nE() E ( )\n",
    "#define P(a, b) (a) * (b)\nP((1, 2), 3)\n",
]


@pytest.mark.skipif(shutil.which("cpp") is None, reason="GCC's cpp is not installed")
@pytest.mark.parametrize("text", CPP_CASES)
def test_expansion_matches_gcc_cpp(text):
    run = subprocess.run(["cpp", "-P", "-undef", "-nostdinc", "-"], input=text,
                         capture_output=True, text=True, timeout=30, check=True)
    ours = expand(text)
    assert re.sub(r"\s+", "", ours) == re.sub(r"\s+", "", run.stdout)
    # the line structure is kept too: one output line per program line
    assert len(ours.splitlines()) == len([ln for ln in run.stdout.splitlines() if ln.strip()])


# -- #if expressions: values as C computes them --------------------------------------------
EXPRESSIONS = [
    ("1 + 2 * 3", 7), ("(1 + 2) * 3", 9), ("7 / -2", -3), ("-7 % 3", -1), ("-7 / 2", -3),
    ("1 << 2 + 1", 8), ("1 < 2 == 1", 1), ("2 | 1 ^ 3 & 1", 2), ("0 || 1 && 0", 0),
    ("1 ? 2 : 3 ? 4 : 5", 2), ("0 ? 2 : 0 ? 4 : 5", 5), ("!0 + ~0", 0), ("0x10 + 010", 24),
    ("10 - 2 - 3", 5), ("100 / 10 / 5", 2), ("-(-3)", 3), ("1u + 2L", 3), ("UNDEFINED + 1", 1),
    ("9223372036854775807 + 1", -9223372036854775808), ("3 > 2 > 1", 0), ("- - 4", 4),
    # C does not evaluate these operands, so they raise nothing
    ("0 && 1 / 0", 0), ("1 || 1 % 0", 1), ("1 ? 2 : 1 / 0", 2), ("0 ? 1 << 99 : 3", 3),
    ("0 && (1 / 0 || 1)", 0),
]


@pytest.mark.parametrize("text, value", EXPRESSIONS)
def test_if_expressions_follow_c(text, value):
    assert pp.evaluate(text) == value


@pytest.mark.parametrize("text", ["1 / 0", "1 && 1 / 0", "0 || 1 % 0", "(1", "1 +", "", "1 2",
                                  "1 << 64", "@",
                                  "(" * 10_000 + "1" + ")" * 10_000, "!" * 10_000 + "1"])
def test_bad_expressions_are_errors(text):
    with pytest.raises(pp.ExpressionError):
        pp.evaluate(text)


def test_a_bad_if_is_a_located_error():
    (message,) = errors("vs_2_0\n#if 4 / (2 - 2)\n#endif\n")
    assert message.startswith("bad.vsh:2:1: error: #if: division by zero [preprocessor]")


# -- diagnostics point at the text as written ----------------------------------------------
def test_a_syntax_error_after_a_macro_keeps_its_column():
    (message,) = errors("vs_2_0\n#define TEMP r0\nmov TEMP, q1\n")
    assert message.splitlines() == ["bad.vsh:3:11: error: unknown register 'q1' "
                                    "[unknown-register]", "    mov TEMP, q1", "              ^~"]


def test_an_error_inside_a_macro_points_at_its_use():
    (message,) = errors("vs_2_0\n#define BAD(x) mov x, q9\n\n  BAD(r0)\n")
    assert message.splitlines()[0].startswith("bad.vsh:4:3: error: unknown register 'q9'")
    assert message.splitlines()[2] == "      ^~~~~~~"  # the whole call BAD(r0)


def test_a_validation_error_points_at_the_original_line(tmp_path):
    (tmp_path / "regs.h").write_text("// the output\n#define COLOR oC0\n")
    shader = tmp_path / "s.psh"
    shader.write_text('ps_2_0\n#include "regs.h"\n\nmov r0, COLOR\nmov COLOR, r0\n')
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.load(shader)
    (diag,) = info.value.diagnostics
    assert diag.rule == "register-type" and diag.span.line == 4
    assert diag.render().splitlines() == [
        f"{shader}:4:9: error: oC0 is an output and cannot be read [register-type]",
        "    mov r0, COLOR", "            ^~~~~"]


def test_an_error_in_an_included_file_names_that_file(tmp_path):
    (tmp_path / "body.h").write_text("mov r0, c0\n\nmov oC0, q3\n")
    shader = tmp_path / "s.psh"
    shader.write_text('ps_2_0\n#include "body.h"\n')
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.load(shader)
    assert info.value.diagnostics[0].render().startswith(f"{tmp_path / 'body.h'}:3:10: error:")


def test_a_continued_program_line_maps_to_its_second_line():
    (message,) = errors("vs_2_0\n#define UNUSED\nmov r0, \\\n    q1\n")
    assert message.startswith("bad.vsh:4:5: error: unknown register 'q1'")


def test_error_directive_and_unknown_directive():
    messages = errors("vs_2_0\n#pragma pack\n#error  no  go\n#bogus\n")
    assert messages[0].startswith("bad.vsh:3:1: error: #error  no  go [preprocessor-error]")
    assert messages[1].startswith("bad.vsh:4:2: error: unknown preprocessor directive '#bogus'")


def test_unbalanced_conditionals_are_located():
    messages = errors("vs_2_0\n#else\n#endif\n#if 1\n#else\n#else\n#endif\n#ifdef A\n")
    assert [m.split(": error: ")[0] for m in messages] == [
        "bad.vsh:2:1", "bad.vsh:3:1", "bad.vsh:6:1", "bad.vsh:8:1"]
    assert "#else without #if" in messages[0] and "never closed" in messages[3]


# -- includes -------------------------------------------------------------------------------
def test_include_looks_beside_the_file_then_in_the_search_path(tmp_path):
    (tmp_path / "inc").mkdir()
    (tmp_path / "src").mkdir()
    (tmp_path / "inc" / "a.h").write_text("#define WHO c1\n")
    (tmp_path / "src" / "a.h").write_text("#define WHO c2\n")
    shader = tmp_path / "src" / "s.vsh"
    shader.write_text('vs_2_0\n#include "a.h"\nmov oPos, WHO\n')
    loaded = ps2asm.load(shader, include_dirs=[tmp_path / "inc"])
    assert str(loaded.program.instructions[0].srcs[0].register) == "c2"  # beside it wins
    shader.write_text("vs_2_0\n#include <a.h>\nmov oPos, WHO\n")
    loaded = ps2asm.load(shader, include_dirs=[tmp_path / "inc"])
    assert str(loaded.program.instructions[0].srcs[0].register) == "c1"  # <> : path only


def test_a_missing_include_is_a_located_error(tmp_path):
    (message,) = errors('vs_2_0\n\n#include "nowhere.h"\n')
    assert message.startswith("bad.vsh:3:1: error: cannot find include file 'nowhere.h'")
    assert message.split("\n")[0].endswith("[include]")


def test_guarded_headers_may_include_each_other(tmp_path):
    (tmp_path / "a.h").write_text('#ifndef A_H\n#define A_H\n#include "b.h"\n#endif\n')
    (tmp_path / "b.h").write_text('#ifndef B_H\n#define B_H\n#include "a.h"\n'
                                  "#define OUT oPos\n#endif\n")
    shader = tmp_path / "s.vsh"
    shader.write_text('vs_2_0\n#include "a.h"\n#include "b.h"\nmov OUT, c0\n')
    assert len(ps2asm.load(shader).program.instructions) == 1


def test_check_takes_include_dirs(tmp_path):
    (tmp_path / "inc").mkdir()
    (tmp_path / "inc" / "o.h").write_text("#define OUT oC0\n")
    shader = tmp_path / "s.psh"
    shader.write_text("ps_2_0\n#include <o.h>\nmov OUT, c0\n")
    from ps2asm.cli import main
    assert main(["check", "-q", "-I", str(tmp_path / "inc"), str(shader)]) == 0


# -- zero cost when there is no directive ------------------------------------------------------
def test_text_without_directives_is_not_preprocessed(monkeypatch):
    def refuse(*args, **kw):
        raise AssertionError("preprocessed")
    monkeypatch.setattr("ps2asm.parser.parse.preprocess", refuse)
    shader = ps2asm.parse("ps_2_0 // #define X\n/*\n#if 0 */ mov oC0, c0 ; #endif\n")
    assert len(shader.program.instructions) == 1
    assert shader.program.comments  # comments are kept where nothing was preprocessed


# -- hexadecimal def literals -------------------------------------------------------------------
def float_of_bits(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def test_hex_def_values_are_float32_bit_patterns():
    shader = ps2asm.parse("vs_2_0\ndef c1, 0xbf000000, 0x3F800000, 0x00000001, -0x40490fdb\n"
                          "mov oPos, c1\n")
    values = shader.program.statements[0].values
    assert values == (-0.5, 1.0, float_of_bits(1), -float_of_bits(0x40490FDB))
    assert values[2] == 2.0 ** -149  # the smallest subnormal, exactly


def test_hex_defi_values_are_32_bit_integers():
    shader = ps2asm.parse("vs_2_0\ndefi i0, 0xff, 0x10, -0x10, 0x0\nmov oPos, c0\n")
    assert shader.program.statements[0].values == (255, 16, -16, 0)
    lenient = ps2asm.parse("vs_2_0\ndefi i0, 0xffffffff, 0, 0, 0\n", validate=False)
    assert lenient.program.statements[0].values[0] == -1  # two's complement


@pytest.mark.parametrize("text, rule", [
    ("vs_2_0\ndef c1, 0x100000000, 0, 0, 0\n", "number"),
    ("vs_2_0\ndefb b0, 0x1\n", "number"),
    ("vs_2_0\ndef c1, 0xg, 0, 0, 0\n", "syntax"),
])
def test_bad_hex_literals_are_located(text, rule):
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(text, validate=False)
    assert [d.rule for d in info.value.diagnostics] == [rule]
    assert info.value.diagnostics[0].span.line == 2


def test_no_macro_expands_inside_an_include_name(tmp_path):
    (tmp_path / "colors.h").write_text("#define OUT oC0\n")
    shader = tmp_path / "s.psh"
    shader.write_text('ps_2_0\n#define colors nothing\n#include "colors.h"\n'
                      "#define NAME <colors.h>\nmov OUT, c0\n")
    assert len(ps2asm.load(shader).program.instructions) == 1
    shader.write_text('ps_2_0\n#define HEADER "colors.h"\n#include HEADER\nmov OUT, c0\n')
    assert len(ps2asm.load(shader).program.instructions) == 1  # a macro naming the file
