"""The files shaders come in, told apart by their content (the suffix only names effect files):

* raw bytecode (``.cso``, ``.vso``, ``.pso``, ``.bin``, or any name): the first DWORD is a
  version token;
* fxc ``/Fh`` C headers: a ``const BYTE``/``const DWORD`` array; the listing fxc writes inside
  ``#if 0`` is kept so the caller can cross-check it;
* a text file of hex DWORDs (``0xfffe0200, 0x0200001f ...`` or bare 8-digit words);
* assembly text, fxc ``/Fc`` listings included (their extra lines are ``//`` comments);
* effect files (``.fx`` source, or fx_2_0 binaries): a clear error naming what to do instead.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from ..diagnostics import Diagnostic, ShaderError
from ..ir import Profile
from .reader import dwords_from_bytes

EFFECT_BINARY_TOKEN = 0xFEFF0901  # fx_2_0 (D3DX effect) binaries start with this DWORD
EFFECT_HINT = ("compile each shader on its own (fxc /T ps_2_0 /E main /Fo shader.pso, or "
               "/Fc for a listing) and give ps2asm that file")

_C_ARRAY = re.compile(r"const\s+(BYTE|DWORD|unsigned\s+char|unsigned\s+int|uint8_t|uint32_t)"
                      r"\s+\w+\s*\[\s*\w*\s*\]\s*=\s*\{([^}]*)\}", re.IGNORECASE)
_HEX_WORD = re.compile(r"(?:0x)?[0-9a-fA-F]{1,8}")
_NUMBER = re.compile(r"0x[0-9a-fA-F]+|\d+")
_LISTING = re.compile(r"#if\s+0\s*\n(.*?)#endif", re.DOTALL)
_EFFECT_WORDS = re.compile(r"^\s*(technique\d*|pass)\b|\basm\s*\{|\bcompile\s+[vp]s_",
                           re.IGNORECASE | re.MULTILINE)


@dataclass(frozen=True)
class Contents:
    """What a file holds: bytecode DWORDs (with the /Fh listing, if any) or assembly text."""

    dwords: tuple[int, ...] | None = None
    text: str | None = None
    listing: str | None = None  # the assembly inside an /Fh header's '#if 0'
    form: str = "text"  # "bytecode", "hex", "header" or "text"


def looks_like_bytecode(data: bytes) -> bool:
    if len(data) < 4:
        return False
    try:
        Profile.from_token(int.from_bytes(data[:4], "little"))
    except ValueError:
        return False
    return True


def _error(message: str, filename: str, rule: str) -> ShaderError:
    return ShaderError(Diagnostic(message, None, rule, filename=filename, echo=False))


def read_contents(data: bytes, filename: str) -> Contents:
    """Tell the file's form and return its bytecode or text; ShaderError for effect files,
    malformed arrays and hex words that are not DWORDs."""
    if looks_like_bytecode(data):
        return Contents(dwords=tuple(dwords_from_bytes(data, filename)), form="bytecode")
    if len(data) >= 4 and int.from_bytes(data[:4], "little") == EFFECT_BINARY_TOKEN:
        raise _error(f"this is a compiled effect (fx_2_0), not a shader: {EFFECT_HINT}",
                     filename, "effect-file")
    text = data.removeprefix(b"\xef\xbb\xbf").decode("utf-8", errors="surrogateescape")
    array = _C_ARRAY.search(text)
    if array is not None:
        return _header(text, array, filename)
    hex_words = _hex_words(text)
    if hex_words is not None:
        return Contents(dwords=hex_words, form="hex")
    if filename.lower().endswith((".fx", ".fxh")) or _EFFECT_WORDS.search(_strip_comments(text)):
        raise _error(f"this is an effect file (techniques, passes, asm blocks), not a shader: "
                     f"{EFFECT_HINT}", filename, "effect-file")
    return Contents(text=text)


def _strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*|;[^\n]*|/\*.*?\*/", " ", text, flags=re.DOTALL)


def _hex_words(text: str) -> tuple[int, ...] | None:
    """The DWORDs of a text that is nothing but hex words (commas, comments allowed), whose
    first is a version token; None for any other text."""
    words = _strip_comments(text).replace(",", " ").split()
    if not words or not all(_HEX_WORD.fullmatch(w) for w in words):
        return None
    if not words[0].lower().startswith("0x") and len(words[0]) != 8:
        return None
    values = tuple(int(w, 16) for w in words)
    try:
        Profile.from_token(values[0])
    except ValueError:
        return None
    return values


def _header(text: str, array: re.Match[str], filename: str) -> Contents:
    kind = array.group(1).lower()
    numbers = _strip_comments(array.group(2)).replace(",", " ").split()
    values = []
    for word in numbers:
        if not _NUMBER.fullmatch(word):
            raise _error(f"'{word}' in the array '{array.group(0)[:40]}...' is not a number",
                         filename, "bytecode-header")
        values.append(int(word, 0))
    if kind in ("byte", "unsigned char", "uint8_t"):
        if any(v > 0xFF for v in values):
            raise _error("a BYTE array holds a value over 255", filename, "bytecode-header")
        dwords = tuple(dwords_from_bytes(bytes(values), filename))
    else:
        if any(v > 0xFFFFFFFF for v in values):
            raise _error("a DWORD array holds a value over 0xFFFFFFFF", filename,
                         "bytecode-header")
        dwords = tuple(values)
    listing = _LISTING.search(text[:array.start()])
    return Contents(dwords=dwords, listing=listing.group(1) if listing else None, form="header")
