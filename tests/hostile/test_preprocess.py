"""Hostile preprocessor input: every case ends in bounded time with a located error (exit 1)
or a result (exit 0), never a hang, a traceback or an internal error."""
from __future__ import annotations

import importlib.util
import os
import re
import sys
from pathlib import Path

import pytest


def _suite_helpers():
    """The suite's conftest helpers, loaded by path (as test_front_end.py does)."""
    spec = importlib.util.spec_from_file_location("hostile_conftest_helpers",
                                                  Path(__file__).with_name("conftest.py"))
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


_helpers = _suite_helpers()
assert_handled, run_cli = _helpers.assert_handled, _helpers.run_cli

FAST = 20.0  # seconds; each case takes well under 2 s when nothing is wrong


def _write(folder, name: str, text: str):
    path = folder / name
    path.write_text(text, encoding="utf-8", newline="")
    return path


def _errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if ": error: " in line]


def test_a_doubling_macro_bomb_is_stopped_with_a_located_error(tmp_path):
    # A40 would expand to 2**40 copies of 'r0'.
    lines = ["vs_2_0", "#define A0 r0"] + [f"#define A{k} A{k - 1} A{k - 1}"
                                           for k in range(1, 41)] + ["mov oPos, A40"]
    out = run_cli(["check", _write(tmp_path, "bomb.vsh", "\n".join(lines) + "\n")],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    (error,) = _errors(out.stderr)
    assert error.startswith(f"{tmp_path / 'bomb.vsh'}:43:11: error: ")
    assert "macro expansion" in error or "macro expansions" in error
    assert out.seconds < FAST


def test_function_macro_bomb_is_stopped(tmp_path):
    lines = ["vs_2_0", "#define F0(x) x x"] + [f"#define F{k}(x) F{k - 1}(F{k - 1}(x))"
                                               for k in range(1, 30)] + ["mov oPos, F29(c0)"]
    out = run_cli(["check", _write(tmp_path, "fbomb.vsh", "\n".join(lines) + "\n")],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    assert len(_errors(out.stderr)) == 1


@pytest.mark.parametrize("defines", [
    "#define X X X\n",  # itself: not expanded again
    "#define X Y\n#define Y X\n",  # each other
    "#define X(a) X(a X(a))\n",
])
def test_recursive_macros_end(tmp_path, defines):
    out = run_cli(["check", _write(tmp_path, "rec.vsh", f"vs_2_0\n{defines}mov oPos, X(c0)\n")],
                  timeout=FAST)
    assert_handled(out, expect=(1,))  # what is left ('X X') is a located syntax error
    assert _errors(out.stderr)


def test_a_long_chain_of_macros_is_a_located_error_not_a_recursion_crash(tmp_path):
    lines = ["vs_2_0"] + [f"#define M{k} M{k + 1}" for k in range(5000)] + \
        ["#define M5000 c0", "mov oPos, M0"]
    out = run_cli(["check", _write(tmp_path, "chain.vsh", "\n".join(lines) + "\n")],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    (error,) = _errors(out.stderr)
    assert "levels deep" in error


def test_a_file_that_includes_itself_is_an_include_cycle(tmp_path):
    path = _write(tmp_path, "self.vsh", 'vs_2_0\n#include "self.vsh"\nmov oPos, c0\n')
    out = run_cli(["check", path], timeout=FAST)
    assert_handled(out, expect=(1,))
    (error,) = _errors(out.stderr)
    assert error.startswith(f"{path}:2:1: error: an include cycle: self.vsh -> self.vsh")


def test_two_files_including_each_other_are_a_cycle(tmp_path):
    _write(tmp_path, "a.h", '#include "b.h"\n')
    _write(tmp_path, "b.h", '#include "a.h"\n')
    path = _write(tmp_path, "s.vsh", 'vs_2_0\n#include "a.h"\nmov oPos, c0\n')
    out = run_cli(["check", path], timeout=FAST)
    assert_handled(out, expect=(1,))
    (error,) = _errors(out.stderr)
    assert re.search(r"an include cycle: ([ab])\.h -> (?!\1)[ab]\.h -> \1\.h \[include\]$", error)


def test_an_include_fan_out_bomb_is_capped(tmp_path):
    # each level includes the next twice: 2**30 inclusions without a cap
    for k in range(30):
        _write(tmp_path, f"f{k}.h", f'#include "f{k + 1}.h"\n#include "f{k + 1}.h"\n')
    _write(tmp_path, "f30.h", "\n")
    path = _write(tmp_path, "s.vsh", 'vs_2_0\n#include "f0.h"\nmov oPos, c0\n')
    out = run_cli(["check", path], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert "more than 256 includes" in out.stderr


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_including_a_fifo_or_a_device_does_not_hang(tmp_path):
    os.mkfifo(tmp_path / "pipe")
    path = _write(tmp_path, "s.vsh", 'vs_2_0\n#include "pipe"\n#include "/dev/zero"\n'
                  '#include "."\nmov oPos, c0\n')
    out = run_cli(["check", path], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert [e.split(": error: ")[1] for e in _errors(out.stderr)] == [
        "cannot read include file 'pipe': not a regular file [include]",
        "cannot read include file '/dev/zero': not a regular file [include]",
        "cannot read include file '.': not a regular file [include]"]


def test_deeply_nested_ifs_and_parentheses(tmp_path):
    text = "vs_2_0\n" + "#if 1\n" * 10_000 + "mov oPos, c0\n" + "#endif\n" * 10_000
    out = run_cli(["check", _write(tmp_path, "ifs.vsh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert "nested #if groups" in out.stderr
    text = "vs_2_0\n#if " + "(" * 100_000 + "1" + ")" * 100_000 + "\n#endif\nmov oPos, c0\n"
    out = run_cli(["check", _write(tmp_path, "parens.vsh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert "nested deeper than" in out.stderr


def test_unclosed_macro_arguments_and_bad_directives(tmp_path):
    text = ("vs_2_0\n#define F(a, b) add a, b\nF(r0, (c0\n#define\n#define G(1) x\n"
            "#undef\n#include\n#line x\n#ifdef\n#if\n#endif\n#elif 1\n")
    out = run_cli(["check", _write(tmp_path, "bad.vsh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert len(_errors(out.stderr)) >= 5


def test_a_huge_continued_program_line_with_macros_is_linear(tmp_path):
    text = "vs_2_0\n#define R r0\nmov R, \\\n" + "R \\\n" * 50_000 + "\n"
    out = run_cli(["check", _write(tmp_path, "cont.vsh", text)], timeout=FAST)
    assert_handled(out, expect=(1,))
    assert out.seconds < FAST


def test_many_lines_each_just_under_the_line_cap_meet_the_total_cap(tmp_path):
    # A13 makes 8,192 words: under the per-line cap, but 3,000 such lines would be 1e9 chars
    lines = ["vs_2_0", "#define A0 r0"] + [f"#define A{k} A{k - 1} A{k - 1}"
                                           for k in range(1, 14)] + ["mov oPos, A13"] * 3000
    out = run_cli(["check", _write(tmp_path, "wide.vsh", "\n".join(lines) + "\n")],
                  timeout=FAST)
    assert_handled(out, expect=(1,))
    (error,) = _errors(out.stderr)
    assert error.endswith(" in the whole text [preprocessor]")  # a total cap, not a line cap
    assert out.seconds < FAST
