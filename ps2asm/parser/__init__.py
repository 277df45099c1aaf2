"""The front end: SM2 assembly text → ``ir.Program`` (Lark LALR grammar ``grammars/sm2.lark``).

Parsing never validates: register ranges, per-profile availability and operand roles are the
validator's job.  The parser reports what the IR cannot hold (a missing destination, a bad
swizzle letter, an unknown word) and the constructs of other shader models by name.
"""
from .grammar import grammar_path, sm2_parser
from .parse import parse_program, parse_tree

__all__ = ["grammar_path", "parse_program", "parse_tree", "sm2_parser"]
