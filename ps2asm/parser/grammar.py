"""Finding ``sm2.lark`` and building the LALR parser once.

The grammar file lives in ``<checkout>/grammars/``; the wheel ships it as
``ps2asm/grammars/`` (pyproject's force-include), so both places are searched, the
package's own copy first.

Building the LALR tables takes most of a short command's time, so they are cached on disk
(Lark's ``cache=``) in ``$XDG_CACHE_HOME/ps2asm`` or ``~/.cache/ps2asm``.  The file name
carries a hash of the grammar text and Lark's version, and Lark itself checks a hash of the
grammar and options stored in the file, so an edited grammar never loads stale tables.  When
no cache directory can be made the parser is simply built in memory.
"""
from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path

import lark
from lark import Lark

GRAMMAR_NAME = "sm2.lark"
_PACKAGE = Path(__file__).resolve().parent.parent  # .../ps2asm


def grammar_candidates() -> tuple[Path, ...]:
    return (_PACKAGE / "grammars" / GRAMMAR_NAME, _PACKAGE.parent / "grammars" / GRAMMAR_NAME)


# ``start`` parses up to the version line, ``statement_line`` one line after it (each line is
# parsed alone, so error recovery never re-parses from the start)
START_RULES = ("start", "statement_line")


def grammar_path() -> Path:
    for path in grammar_candidates():
        if path.is_file():
            return path
    # Not a user error: the installation itself is broken.
    raise FileNotFoundError(f"{GRAMMAR_NAME} not found in any of: "
                            + ", ".join(str(p) for p in grammar_candidates()))


def cache_dir() -> Path | None:
    """Where the parser tables are cached: ``$XDG_CACHE_HOME/ps2asm`` (an absolute
    XDG_CACHE_HOME only, as the XDG spec says), else ``~/.cache/ps2asm``."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        home = os.path.expanduser("~")  # stays "~" when there is no home to be found
        if not os.path.isabs(home):
            return None
        base = os.path.join(home, ".cache")
    return Path(base) / "ps2asm"


def _cache_file(directory: Path | None, grammar: str) -> str | bool:
    """The cache file for this grammar text in ``directory``, made if need be; False (no
    cache) when the directory cannot be made."""
    if directory is None:
        return False
    key = hashlib.sha256(grammar.encode("utf-8")).hexdigest()[:16]
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    if not os.access(directory, os.W_OK | os.X_OK):
        return False
    return str(directory / f"sm2-{key}-lark{lark.__version__}.lalr")


def build_parser(directory: Path | None) -> Lark:
    """The Lark LALR parser (contextual lexer, positions on every tree node), its tables
    loaded from or saved to ``directory`` (None: not cached)."""
    grammar = grammar_path().read_text(encoding="utf-8")
    # Lark logs (to its own silent-by-default logger) and carries on when the cache file is
    # unreadable, truncated or cannot be written
    return Lark(grammar, parser="lalr", lexer="contextual", propagate_positions=True,
                maybe_placeholders=False, start=list(START_RULES),
                cache=_cache_file(directory, grammar + repr(START_RULES)))


@lru_cache(maxsize=1)
def sm2_parser() -> Lark:
    """The process's parser, built once."""
    return build_parser(cache_dir())
