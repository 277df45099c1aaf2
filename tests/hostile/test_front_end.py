"""Hostile text for the front end (lexer, parser, validator walk, diagnostics), issue 15/9.

Each case is the reproducer of a measured fault, run through the real CLI under a time limit
that the old code missed by far (an unclosed ``/*`` took 32 s with 24 lines after it; 24
nested reps took 72 s; a 1,000,000-line shader 553 s).  The limits are generous for a loaded
machine and still far below those figures.
"""
from __future__ import annotations

import importlib.util
import re
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ps2asm
from ps2asm.diagnostics import ShaderError
from ps2asm.ir import Program
from ps2asm.validate import validate


def _suite_helpers():
    """The suite's conftest helpers, loaded by path: this works whether or not
    tests/hostile is a package (conftest modules are not importable by a stable name)."""
    spec = importlib.util.spec_from_file_location("hostile_conftest_helpers",
                                                  Path(__file__).with_name("conftest.py"))
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


_helpers = _suite_helpers()
ROOT, assert_handled, run_cli = _helpers.ROOT, _helpers.assert_handled, _helpers.run_cli

FAST = 20.0  # seconds: each case below takes well under 2 s when nothing is wrong


def _write(tmp_path, name: str, data: str | bytes):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data, encoding="utf-8", newline="")
    return path


def _errors(stderr: str) -> list[str]:
    """The heads of the rendered diagnostics (``FILE:LINE:COL: error: ...``)."""
    return [line for line in stderr.splitlines() if ": error: " in line]


# -- 1. an unclosed /* cannot make the lexer backtrack --
@pytest.mark.parametrize("lines_after", [24, 10_000])
def test_unclosed_block_comment_is_one_located_error(tmp_path, lines_after):
    text = "ps_2_0\n/* unclosed\n" + "mov r0, c0\n" * lines_after
    out = run_cli(["check", _write(tmp_path, "a.psh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    errors = _errors(out.stderr)
    assert len(errors) == 1 and ":2:1: error: this /* comment is never closed" in errors[0]


def test_hologram_with_a_slash_star_typed_for_a_slash_slash(tmp_path):
    text = (ROOT / "shaders" / "hologram.psh").read_text(encoding="utf-8")
    first = text.index("//")
    broken = text[:first] + "/*" + text[first + 2:]
    line = text.count("\n", 0, first) + 1
    for command in ("check", "fmt"):
        out = run_cli([command, _write(tmp_path, "h.psh", broken)], timeout=FAST)
        assert_handled(out, expect=(1,))
        assert _errors(out.stderr) == [
            f"{tmp_path / 'h.psh'}:{line}:{first - text.rfind(chr(10), 0, first)}: error: this "
            "/* comment is never closed with */ [syntax]"]


# -- 2. nested rep/loop: each body is walked once --
def _nested(depth: int, opener: str, closer: str) -> str:
    return ("vs_2_0\ndefi i0, 2, 0, 0, 0\ndefb b0, true\ndcl_position v0\nmov r0, v0\n"
            + f"{opener}\n" * depth + "add r0, r0, c0\n" + f"{closer}\n" * depth
            + "mov oPos, r0\n")


@pytest.mark.parametrize("depth", [24, 100])
def test_nested_reps_report_each_nesting_once(tmp_path, depth):
    out = run_cli(["check", _write(tmp_path, "n.vsh", _nested(depth, "rep i0", "endrep"))],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    errors = _errors(out.stderr)
    # every rep inside the first one is a loop-nesting error, on its own line, once
    assert [int(e.split(":")[1]) for e in errors if "[loop-nesting]" in e] == \
        list(range(7, 6 + depth))
    assert {re.search(r"\[([a-z-]+)\]$", e).group(1) for e in errors} <= \
        {"loop-nesting", "flow-count", "slot-limit"}


def _deep_program(depth: int, opener: str, closer: str) -> Program:
    """An IR program nested ``depth`` deep, built without the parser (whose statement cap
    would stop a text this long before the validator sees it)."""
    small = ps2asm.parse(_nested(1, opener, closer), validate=False).program
    head, (open_, body, close), tail = small.statements[:4], small.statements[4:7], \
        small.statements[7:]
    return Program(small.profile, head + (open_,) * depth + (body,) + (close,) * depth + tail)


@pytest.mark.parametrize("opener, closer", [("if b0", "endif"), ("rep i0", "endrep"),
                                            ("loop aL, i0", "endloop")])
def test_validator_handles_nesting_far_beyond_the_recursion_limit(opener, closer):
    start = time.perf_counter()
    with pytest.raises(ShaderError) as info:
        validate(_deep_program(5000, opener, closer))
    assert time.perf_counter() - start < FAST
    rules = {d.rule for d in info.value.diagnostics}
    assert rules <= {"flow-count", "loop-nesting", "slot-limit"}, rules


# -- 3. parse cost is bounded --
def test_a_million_line_shader_stops_at_the_slot_limits(tmp_path):
    text = "ps_2_0\ndcl t0\n" + "add r0, r0, c0\n" * 1_000_000 + "mov oC0, r0\n"
    out = run_cli(["check", _write(tmp_path, "big.psh", text)], timeout=60)
    assert_handled(out, expect=(1,))
    errors = _errors(out.stderr)
    assert len(errors) == 1 and "[slot-limit]" in errors[0], errors
    # the 1025th instruction that costs a slot: line 2 + 1025
    assert f"big.psh:{2 + 1025}:1:" in errors[0]


def test_syntax_errors_do_not_reparse_a_long_file(tmp_path):
    from ps2asm.parser.parse import MAX_SYNTAX_ERRORS
    # (lines that cost no slot, so the slot cap does not end the reading first)
    good = "def c1, 1, 2, 3, 4\n" + "// a comment line\n" * 998
    text = "ps_2_0\n" + ("mov r0 c0\n" + good) * 20 + "mov oC0, r0\n"  # 20,000 lines
    out = run_cli(["check", _write(tmp_path, "e.psh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    errors = [e for e in _errors(out.stderr) if "[syntax]" in e]
    assert [int(e.split(":")[1]) for e in errors] == \
        [2 + 1000 * k for k in range(MAX_SYNTAX_ERRORS)]


def test_thousands_of_bad_statements_are_reported_in_linear_time(tmp_path):
    from ps2asm.parser.parse import MAX_STATEMENTS
    text = "ps_2_0\n" + "mov r0, q0\n" * 20_000  # a bad register on every line
    out = run_cli(["check", _write(tmp_path, "q.psh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    errors = _errors(out.stderr)
    assert len(errors) == MAX_STATEMENTS + 1
    assert "[size-limit]" in errors[-1] and f"q.psh:{MAX_STATEMENTS + 2}:1:" in errors[-1]


def test_a_long_continued_preprocessor_line_is_one_statement(tmp_path):
    text = "ps_2_0\n" + "#define X \\\n" * 100_000 + "\nmov oC0, c0\n"
    out = run_cli(["check", _write(tmp_path, "pp.psh", text)], timeout=FAST)
    assert_handled(out, expect=(0,))  # one #define whose body runs 100,000 lines
    assert ": ok (ps_2_0, 1 instruction" in out.stdout


def test_the_largest_slot_limit_matches_the_validator():
    from ps2asm.parser.parse import LARGEST_SLOT_LIMIT
    from ps2asm.validate.limits import PS_ARITHMETIC_SLOTS, PS_TEXTURE_SLOTS, VS_SLOTS
    assert LARGEST_SLOT_LIMIT == max(VS_SLOTS, PS_ARITHMETIC_SLOTS + PS_TEXTURE_SLOTS)


# -- 4. a thousand nested ifs --
def test_a_thousand_nested_ifs_are_diagnosed(tmp_path):
    out = run_cli(["check", _write(tmp_path, "if.vsh", _nested(1000, "if b0", "endif"))],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    assert any("[flow-count]" in e or "[slot-limit]" in e for e in _errors(out.stderr))


def test_three_hundred_nested_ifs_reach_the_validator(tmp_path):
    out = run_cli(["check", _write(tmp_path, "if.vsh", _nested(300, "if b0", "endif"))],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    errors = _errors(out.stderr)
    assert any("[flow-count]" in e for e in errors)  # the validator ran to the flow rules


# -- 5. no false "never closed" after error recovery --
@pytest.mark.parametrize("text, line, column", [
    ("ps_2_0\n/* a\n b */ mov r0, ,c0\nmov oC0, r0\n", 3, 15),
    ("ps_2_0\nmov r0, c0 /* a\n b */ , ,\nmov oC0, r0\n", 3, 9),
])
def test_no_false_unclosed_comment_after_recovery(tmp_path, text, line, column):
    out = run_cli(["check", _write(tmp_path, "r.psh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    errors = _errors(out.stderr)
    assert len(errors) == 1 and f":{line}:{column}: error: expected a register" in errors[0]
    assert "never closed" not in out.stderr


# -- 6. control bytes are escaped --
def test_control_bytes_are_echoed_escaped(tmp_path):
    out = run_cli(["check", _write(tmp_path, "c.psh", "ps_2_0\nmov r0, c0\x1b[31m\x07\n")],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    assert "\x1b" not in out.stderr and "\x07" not in out.stderr
    assert "    mov r0, c0\\x1b[31m\\x07\n" in out.stderr
    # the caret sits under the escaped ESC, four columns wide
    assert "\n              ^~~~\n" in out.stderr


def test_rendering_escapes_bytes_and_keeps_the_caret_under_them():
    from ps2asm.diagnostics import Diagnostic, SourceFile, Span, render
    source = SourceFile("x\x1b.psh", "ps_2_0\nmov r0,\t\udcb2c0\x07x\n")
    text = render(Diagnostic("bad \x1b here", Span(source, 15, 17), "syntax"))
    assert text == ("x\\x1b.psh:2:9: error: bad \\x1b here [syntax]\n"
                    "    mov r0,\t\\xb2c0\\x07x\n"
                    "           \t^~~~~")
    assert render(Diagnostic("hidden", Span(source, 0, 1), "not-a-shader", echo=False)) == \
        "x\\x1b.psh:1:1: error: hidden [not-a-shader]"


# -- 7. files that are not shaders are not echoed --
PNG_HEAD = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x01\x00"


@pytest.mark.parametrize("name, data", [
    ("image.png", PNG_HEAD),
    ("scene.toml", (ROOT / "shaders" / "hologram.scene.toml").read_bytes()),
    ("utf16.psh", "ps_2_0\nmov oC0, c0\n".encode("utf-16")),
])
def test_a_file_that_is_not_a_shader_is_not_echoed(tmp_path, name, data):
    out = run_cli(["check", _write(tmp_path, name, data)], timeout=FAST)
    assert_handled(out, expect=(1,))
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{tmp_path / name}:1:1: error: this is "
                                                   "not a shader"), out.stderr
    assert "[not-a-shader]" in lines[0]


def test_a_shader_missing_its_version_line_still_gets_the_syntax_error(tmp_path):
    out = run_cli(["check", _write(tmp_path, "v.psh", "mov oC0, c0\n")], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert "expected the version line (vs_2_0 or ps_2_0), found 'mov'" in out.stderr
    assert "    mov oC0, c0" in out.stderr


# -- 8. text encodings --
def test_a_utf8_byte_order_mark_is_skipped(tmp_path):
    out = run_cli(["check", _write(tmp_path, "b.psh", b"\xef\xbb\xbfps_2_0\nmov oC0, c0\n")],
                  timeout=FAST)
    assert_handled(out, expect=(0,))
    assert "ok (ps_2_0, 1 instruction," in out.stdout


def test_latin1_bytes_in_comments_are_read_as_latin1(tmp_path):
    data = b"ps_2_0\n// c0 = (x\xb2, y\xb2)\nmov oC0, c0 ; \xe9t\xe9\n/* \xb0 */\n"
    path = _write(tmp_path, "l.psh", data)
    out = run_cli(["check", path], timeout=FAST)
    assert_handled(out, expect=(0,))
    out = run_cli(["fmt", path], timeout=FAST, env={"PYTHONIOENCODING": "utf-8"})
    assert_handled(out, expect=(0,))
    assert out.stdout == "ps_2_0\n// c0 = (x\u00b2, y\u00b2)\nmov oC0, c0  ; \u00e9t\u00e9\n" \
                         "/* \u00b0 */\n"


@pytest.mark.parametrize("data, where, byte", [
    (b"ps_2_0\nmov oC0, \xb2c0\n", "2:10", "0xB2"),
    (b"\xfe\xff\xfeps_2_0\nmov oC0, c0\n", "1:1", "0xFE"),
    (b"ps_2_0\nmov oC0, c0\xff\n", "2:12", "0xFF"),
])
def test_a_byte_that_is_not_utf8_outside_comments_is_located(tmp_path, data, where, byte):
    path = _write(tmp_path, "u.psh", data)
    out = run_cli(["check", path], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert f"{path}:{where}: error: byte {byte} is not UTF-8 text" in out.stderr
    assert "(byte " not in out.stderr


# -- 9. fmt keeps comments --
FXC_LISTING = """\
//
// Generated by Microsoft (R) HLSL Shader Compiler 9.29.952.3111
//
// Parameters:
//
//   float4 tint;
//
// Registers:
//
//   Name         Reg   Size
//   ------------ ----- ----
//   tint         c0       1
//

    ps_2_0
    dcl t0.xy   // the coordinate
    DCL_2D s0
    /* sample, then
       tint */
    texld r0, t0, s0
    mul r0, r0, c0 ; tint
    mov oC0, r0

// approximately 3 instruction slots used (1 texture, 2 arithmetic)
"""


def test_fmt_keeps_comments_where_they_were(tmp_path):
    path = _write(tmp_path, "fxc.psh", FXC_LISTING)
    out = run_cli(["fmt", path], timeout=FAST)
    assert_handled(out, expect=(0,))
    header = FXC_LISTING[:FXC_LISTING.index("\n\n") + 1]
    assert out.stdout == header + (
        "ps_2_0\n"
        "dcl t0.xy  // the coordinate\n"
        "dcl_2d s0\n"
        "/* sample, then\n       tint */\n"
        "texld r0, t0, s0\n"
        "mul r0, r0, c0  ; tint\n"
        "mov oC0, r0\n"
        "\n"
        "// approximately 3 instruction slots used (1 texture, 2 arithmetic)\n")
    # the program is unchanged, and fmt is idempotent
    assert ps2asm.parse(out.stdout).program == ps2asm.parse(FXC_LISTING).program
    again = run_cli(["fmt", _write(tmp_path, "again.psh", out.stdout)], timeout=FAST)
    assert again.stdout == out.stdout


def test_comments_stay_out_of_program_equality():
    with_comments = ps2asm.parse(FXC_LISTING).program
    without = ps2asm.parse(re.sub(r"//[^\n]*|;[^\n]*|/\*.*?\*/", "", FXC_LISTING,
                                  flags=re.S)).program
    assert with_comments.comments and not without.comments
    assert with_comments == without and hash(with_comments) == hash(without)


# -- 10. plurals --
@pytest.mark.parametrize("body, summary", [
    ("mov oC0, c0\n", "1 instruction,"),
    ("mov r0, c0\nmov oC0, r0\n", "2 instructions,"),
])
def test_check_summary_counts_with_the_right_plural(tmp_path, body, summary):
    out = run_cli(["check", _write(tmp_path, "p.psh", "ps_2_0\n" + body)], timeout=FAST)
    assert_handled(out, expect=(0,))
    assert summary in out.stdout


def test_plural_helper():
    from ps2asm.diagnostics import plural
    assert [plural(n, "slot") for n in (0, 1, 2)] == ["0 slots", "1 slot", "2 slots"]
    assert plural(1, "matrix", "matrices") == "1 matrix"
    assert plural(3, "matrix", "matrices") == "3 matrices"


# -- check's time is linear in the input --
PIECES = {
    "instruction": "add r0, r0, c0\n",
    "comment": "// a comment with /* and */ and ; inside\n",
    "block": "/* a block\n comment */ mov r1, c1\n",
    "unclosed": "/* never closed\n",
    "syntax": "mov r0,, c0\n",
    "rep": "rep i0\n",
    "endrep": "endrep\n",
    "if": "if b0\n",
    "blank": "\n",
    "control": "mov r0, c0\x1b\n",
}


def _check_seconds(text: str) -> float:
    # CPU time of this process: on a loaded machine a run of a few ms is interrupted by
    # other processes far more often than a sub-ms one, which wall time would count as a
    # superlinear cost (measured: 1 ms -> 50 ms wall for 8x the text, 8.5x in CPU time)
    best = float("inf")
    for _ in range(3):  # the best of three takes the machine's load out
        start = time.process_time()
        try:
            ps2asm.parse(text)
        except ShaderError:
            pass
        best = min(best, time.process_time() - start)
    return best


@settings(max_examples=6, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.lists(st.sampled_from(sorted(PIECES)), min_size=1, max_size=8))
def test_check_time_is_linear_in_input_size(unit):
    head = "vs_2_0\ndefi i0, 2, 0, 0, 0\ndefb b0, true\ndcl_position v0\nmov r0, v0\n"
    block = "".join(PIECES[name] for name in unit)
    n = max(1, 400 // len(unit))  # at least 400 lines, so timer noise cannot decide
    small = _check_seconds(head + block * n)
    large = _check_seconds(head + block * (8 * n))
    # linear cost gives 8 (less once the statement caps stop reading); quadratic gives 64
    assert large <= 24 * small + 0.05, (unit, small, large)
