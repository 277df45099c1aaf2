"""Finding ``sm2.lark`` and building the LALR parser once.

The grammar file lives in ``<checkout>/grammars/``; the wheel ships it as
``ps2asm/grammars/`` (pyproject's force-include), so both places are searched, the
package's own copy first.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from lark import Lark

GRAMMAR_NAME = "sm2.lark"
_PACKAGE = Path(__file__).resolve().parent.parent  # .../ps2asm


def grammar_candidates() -> tuple[Path, ...]:
    return (_PACKAGE / "grammars" / GRAMMAR_NAME, _PACKAGE.parent / "grammars" / GRAMMAR_NAME)


def grammar_path() -> Path:
    for path in grammar_candidates():
        if path.is_file():
            return path
    # Not a user error: the installation itself is broken.
    raise FileNotFoundError(f"{GRAMMAR_NAME} not found in any of: "
                            + ", ".join(str(p) for p in grammar_candidates()))


@lru_cache(maxsize=1)
def sm2_parser() -> Lark:
    """The cached Lark LALR parser (contextual lexer, positions on every tree node); its
    start rules are ``start`` (up to the version line) and ``statement_line``."""
    return Lark(grammar_path().read_text(encoding="utf-8"), parser="lalr", lexer="contextual",
                propagate_positions=True, maybe_placeholders=False,
                start=["start", "statement_line"])
