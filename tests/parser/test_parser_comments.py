"""The comment pre-pass (``ps2asm.parser.comments``) against a character-by-character
reference, and comments surviving ``fmt`` (``print_program``) without changing the program."""
from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

import ps2asm
from ps2asm.ir import print_program
from ps2asm.parser.comments import scan


def reference_scan(text: str):
    """A plain state machine, one character at a time: (code, comment texts, unclosed at)."""
    code, comments, i, n = [], [], 0, len(text)
    while i < n:
        two = text[i:i + 2]
        if two == "/*":
            j = i + 2
            while j < n and text[j:j + 2] != "*/":
                j += 1
            if j >= n:
                comments.append(text[i:])
                code.append(" " * (n - i))
                return "".join(code), comments, i
            comments.append(text[i:j + 2])
            code.append(" " * (j + 2 - i))
            i = j + 2
        elif two == "//" or text[i] == ";":
            j = i
            while j < n and text[j] != "\n":
                j += 1
            if j > i and text[j - 1] == "\r":
                j -= 1
            comments.append(text[i:j])
            code.append(" " * (j - i))
            i = j
        else:
            code.append(text[i])
            i += 1
    return "".join(code), comments, None


TEXT = st.text(alphabet="ab /*;\n\r", max_size=60)


@settings(max_examples=400)
@given(TEXT)
def test_scan_agrees_with_a_character_by_character_reference(text):
    scanned = scan(text)
    code, comments, unclosed = reference_scan(text)
    assert scanned.code == code and len(scanned.code) == len(text)
    assert [c.text for c in scanned.comments] == [c.replace("\r\n", "\n") for c in comments]
    assert scanned.unclosed_comment == unclosed
    for c in scanned.comments:
        assert text[c.start:c.end].replace("\r\n", "\n") == c.text


def test_a_long_unclosed_comment_is_found_in_linear_time():
    import time
    text = "ps_2_0\n/*" + "\n mov r0, c0 *" * 200_000
    start = time.perf_counter()
    assert scan(text).unclosed_comment == 7
    assert time.perf_counter() - start < 2.0


BODY = ["mov r0, c0", "add r0, r0, c1", "mov oC0, r0"]
COMMENTS = st.sampled_from(["// line", "; semi", "/* block */", "/* two\nlines */", ""])


@settings(max_examples=150)
@given(st.lists(st.tuples(COMMENTS, COMMENTS, st.booleans()), min_size=3, max_size=3),
       COMMENTS)
def test_fmt_keeps_every_comment_and_is_idempotent(decorations, tail):
    lines = ["ps_2_0"]
    for stmt, (before, after, blank) in zip(BODY, decorations):
        if blank:
            lines.append("")
        if before:
            lines.append(before)
        trailing = after if not after.startswith("/* two") else "/* one */"
        lines.append(f"{stmt} {trailing}" if trailing else stmt)
    lines.append(tail)
    text = "\n".join(lines) + "\n"
    program = ps2asm.parse(text).program
    printed = print_program(program)
    assert ps2asm.parse(printed).program == program
    assert print_program(ps2asm.parse(printed).program) == printed
    # every comment, in source order, and nothing else added
    written = [c.text for c in scan(text).comments]
    assert [c.text for c in scan(printed).comments] == written
    assert scan(printed).code.split() == scan(print_program(ps2asm.parse(
        scan(text).code).program)).code.split()
