"""How deeply a JSON or TOML document nests, found before (or instead of) parsing it.

Python's json and tomllib parsers recurse once per nested array or table, so a document
nested thousands deep raises RecursionError.  Counting brackets outside strings finds the
first place a document goes deeper than a bound, for a located error.
"""
from __future__ import annotations

import re

import numpy as np

MAX_DEPTH = 64   # scene and mesh files need 3 or 4 levels

JSON_STRINGS = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
# TOML: basic and literal strings (multi-line ones too) and comments
TOML_STRINGS = re.compile(r'"""(?:[^\\]|\\.)*?"""|\'\'\'.*?\'\'\'|"(?:[^"\\\n]|\\.)*"|'
                          r"'[^'\n]*'|#[^\n]*", re.DOTALL)


def too_deep_at(text: str, strings: re.Pattern = JSON_STRINGS,
                limit: int = MAX_DEPTH) -> int | None:
    """The offset of the first bracket that nests deeper than ``limit``, or None."""
    blanked = strings.sub(lambda m: " " * len(m.group(0)), text)   # offsets stay put
    chars = np.frombuffer(blanked.encode("utf-32-le"), np.uint32)
    step = np.isin(chars, (ord("["), ord("{"))).astype(np.int32) - \
        np.isin(chars, (ord("]"), ord("}")))
    over = np.flatnonzero(np.cumsum(step) > limit)
    return int(over[0]) if len(over) else None
