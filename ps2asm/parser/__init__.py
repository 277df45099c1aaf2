"""The front end: SM2 assembly text → ``ir.Program`` (Lark LALR grammar ``grammars/sm2.lark``).

Parsing never validates: register ranges, per-profile availability and operand roles are the
validator's job.  The parser reports what the IR cannot hold (a missing destination, a bad
swizzle letter, an unknown word) and the constructs of other shader models by name.

Choices where the sources leave room (sm2-reference.md §1):

* the version line stands alone (``ps_2_0 mov r0, c0`` is an error); a later line may hold
  several instructions one after another (``mov r0.x, t0.x  mov r0.y, t0.y``, cut where an
  instruction word follows a complete operand); a ``/* */`` comment may span lines but does
  not separate statements;
* text with a ``#`` directive at a line start is run through a C-style preprocessor first
  (``preprocess``); its diagnostics point at the file and line as written;
* words are case-insensitive (``MOV``, ``OPOS``, ``TRUE``); printing is canonical;
* a ``def`` value is the float32 nearest to the decimal text (ties to even); ``nan`` is the
  one canonical quiet NaN, with or without a sign; ``inf`` and ``-0`` keep their signs;
* ``c0[a0]`` and ``c0[a0.xyww]`` parse with the swizzle kept (the validator wants a
  replicate); ``v[a0.x]``, ``c0[r0]``, ``c[aL + 3.4]`` are parse errors;
* other profiles (``ps_1_4``, ``vs_3_0``, ``ps_2_x``...) stop at the version line with one
  ``unsupported-profile`` diagnostic, whatever follows;
* comments are cut before the grammar by a scan that cannot backtrack (``comments``); an
  unclosed ``/*`` is an error at the ``/*``; bytes that are not UTF-8 are read as Latin-1
  inside comments and are errors elsewhere; a leading byte-order mark is skipped;
* every line is parsed on its own, so after a syntax error parsing goes on with the next
  line: one run reports the errors of up to ``MAX_SYNTAX_ERRORS`` lines plus every bad
  statement among them, and reading stops once the profile's limits are certainly exceeded;
* the common statement lines are read by hand (``fast_lines``) to exactly the IR and spans
  the grammar's path builds; any other line, and every line with a problem, goes through
  Lark and the builder, so the diagnostics are theirs.
"""
from .grammar import grammar_path, sm2_parser
from .parse import parse_program

__all__ = ["grammar_path", "parse_program", "sm2_parser"]
