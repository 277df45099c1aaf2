"""Rendered syntax diagnostics, pinned in tests/snapshots/syntax_diagnostics.txt.

The snapshot is what a user sees (``ShaderError.__str__``); every entry was read and checked
by hand when it was written: file, line, column, caret under the right text, rule name.
"""
from __future__ import annotations

import pytest

import ps2asm

BAD_INPUTS = [
    ("empty file", ""),
    ("no version line", "mov r0, c0\n"),
    ("unsupported profile", "// header\nps_4_0\ntexld r0, t0\n"),
    ("unsupported profile, dotted", "vs.4.0\ndcl_position o0\n"),
    ("statement on the version line", "ps_2_0 mov r0, c0\n"),
    ("missing source", "ps_2_0\nmov r0,\n"),
    ("missing comma, then more errors", "ps_2_0\nmov r0, r1 r2\nadd r0, r1\nmvo r0, r1\n"),
    ("bad character", "ps_2_0\nmov r0, r1 @ r2\n"),
    ("unterminated block comment", "ps_2_0\nmov r0, r1 /* never closed\nmov r1, r0\n"),
    ("macro expanding to a bad register", "vs_2_0\n#define SCALE q4\nmul r0, v0, SCALE\n"),
    ("#error, unknown directive, unclosed #if",
     "vs_2_0\n#if 0\n#else\n#error no fallback\n#endif\n#frobnicate\n#ifdef X\n"),
    ("#line, then a syntax error", '#line 40 "orig.vsh"\nvs_2_0\nmov r0,, c0\n'),
    ("co-issue", "ps_2_0\nadd r0.rgb, r0, r1\n+add r0.a, r0, v1\n"),
    ("predication", "vs_2_0\n(p0) add r0, r0, v0\n"),
    ("complement source modifier", "ps_2_0\nmov r2, 1 - r0\n"),
    ("sm1 source modifier", "ps_2_0\nmov r0, r1_bx2\n"),
    ("sm3 source modifier", "vs_2_0\nadd r0, -c4_abs.y, r1\n"),
    ("shift modifier", "ps_2_0\nadd_x4 r0, r0, r1\n"),
    ("repeated modifier", "ps_2_0\nadd_sat_pp_sat r0, r0, r1\n"),
    ("unknown modifier", "ps_2_0\nadd_foo r0, r0, r1\n"),
    ("foreign instruction", "ps_2_0\ntexm3x3vspec t3, t0\n"),
    ("foreign instruction with underscore", "vs_2_0\nif_gt r0.x, r1.x\n"),
    ("unknown instruction", "vs_2_0\nmadd r0, r1, r2, r3\n"),
    ("too many operands", "vs_2_0\nmov r0, r1, r2\n"),
    ("too few operands", "ps_2_0\nmad r0, r1, r2\n"),
    ("bad swizzle letters", "vs_2_0\nmov r0, r1.abcd\n"),
    ("five swizzle letters", "vs_2_0\nmov r0, r1.xyzwx\n"),
    ("empty swizzle", "vs_2_0\nmov r0, r1.\n"),
    ("mask out of order", "vs_2_0\nmov r0.xxyz, r1\n"),
    ("relative input without number", "vs_2_0\nadd r0, v[ a0.x ], r1\n"),
    ("relative through a temp", "vs_2_0\nmov r0, c0[ r0.x ]\n"),
    ("float offset", "vs_2_0\nmov r2, c[ aL + 3.4 ]\n"),
    ("swizzled aL", "vs_2_0\nmov r0, c0[aL.x]\n"),
    ("two address registers", "vs_2_0\nmov r0, c0[a0.x + aL]\n"),
    ("float in defi", "vs_2_0\ndefi i0, 1.0, 1, 10, 0\n"),
    ("expression in defi", "vs_2_0\ndefi i0, -1 - 1, 1, 10, 0\n"),
    ("number in defb", "vs_2_0\ndefb b0, 1\n"),
    ("word in def", "vs_2_0\ndef c0, 1, 2, pi, 4\n"),
    ("three def values", "vs_2_0\ndef c0, 1, 2, 3\n"),
    ("masked def", "vs_2_0\ndef c0.x, 1, 2, 3, 4\n"),
    ("negated destination", "vs_2_0\nmov -r0, r1\n"),
    ("bang on a float register", "vs_2_0\nmov r0, !r1\n"),
    ("minus on a boolean", "vs_2_0\nif -b0\nendif\n"),
    ("sm3 output register", "vs_2_0\nmov o0, r0\n"),
    ("unknown register", "vs_2_0\nmov r0, q1\n"),
    ("bad declaration suffix", "ps_2_0\ndcl_texcoord0_sat t0\n"),
    ("second version line", "ps_2_0\nps_2_0\n"),
    ("unclosed bracket at end of file", "vs_2_0\nmov r0, c0[a0.x"),
    ("tab-indented error", "ps_2_0\n\tmov\tr0,\tr1.q\n"),
]


def render(name: str, text: str) -> str:
    try:
        ps2asm.parse(text, "bad.asm", validate=False)
    except ps2asm.ShaderError as exc:
        return f"== {name} ==\n{exc}\n"
    pytest.fail(f"{name!r} parsed without a diagnostic")


def test_syntax_diagnostics(snapshot):
    assert len(BAD_INPUTS) >= 15
    snapshot("syntax_diagnostics", "\n".join(render(n, t) for n, t in BAD_INPUTS))


@pytest.mark.parametrize("name, text", BAD_INPUTS, ids=[n for n, _ in BAD_INPUTS])
def test_each_diagnostic_is_located_and_named(name, text):
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(text, "bad.asm", validate=False)
    for diag in info.value.diagnostics:
        assert diag.rule and diag.span is not None
        # preprocessed text: the span maps back into the text as written
        written, start, _, _ = diag.span.source.original(diag.span.start)
        assert written.text == text and 0 <= start <= len(text)
        assert 0 <= diag.span.start <= diag.span.end <= len(diag.span.source.text)


def test_every_bad_line_is_reported_up_to_the_cap():
    from ps2asm.parser.parse import MAX_SYNTAX_ERRORS
    text = "ps_2_0\n" + "mov r0 r1\nmov r0, r1\n" * 30
    with pytest.raises(ps2asm.ShaderError) as info:
        ps2asm.parse(text, validate=False)
    lines = [d.span.line for d in info.value.diagnostics]
    assert lines == list(range(2, 2 + 2 * MAX_SYNTAX_ERRORS, 2))
