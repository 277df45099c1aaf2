"""The LALR tables cached on disk: written once, loaded after, keyed by the grammar's text,
and never a reason to fail (an unwritable or corrupt cache only costs the build)."""
from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from ps2asm.parser import grammar


class _Lines:
    """hologram.psh as the front end feeds it to Lark: the version line through ``start``,
    then each statement line alone through ``statement_line`` (comments cut beforehand)."""

    def __init__(self, text: str):
        code = [re.sub(r"//.*", "", line).strip() for line in text.splitlines()]
        self.lines = [line for line in code if line]

    def parse(self, parser):
        version, *rest = self.lines
        return [parser.parse(version, start="start")] + \
            [parser.parse(line, start="statement_line") for line in rest]


@pytest.fixture(scope="module")
def hologram(root):
    return _Lines((root / "shaders" / "hologram.psh").read_text())


def test_tables_are_written_then_loaded_and_parse_the_same(tmp_path, hologram):
    reference = hologram.parse(grammar.build_parser(None))
    first = grammar.build_parser(tmp_path)
    (cache,) = tmp_path.iterdir()
    stamp = cache.stat().st_mtime_ns, cache.read_bytes()
    second = grammar.build_parser(tmp_path)
    assert (cache.stat().st_mtime_ns, cache.read_bytes()) == stamp  # loaded, not rebuilt
    for parser in (first, second):
        trees = hologram.parse(parser)
        assert trees == reference
        # positions survive the cache (diagnostics need them)
        assert [(t.line, t.column) for tree in trees for t in tree.scan_values(lambda _: True)] \
            == [(t.line, t.column) for tree in reference for t in tree.scan_values(lambda _: True)]


def test_the_cache_file_is_named_by_the_grammar_text(tmp_path):
    text = grammar.grammar_path().read_text(encoding="utf-8")
    one = grammar._cache_file(tmp_path, text)
    assert one == grammar._cache_file(tmp_path, text)
    assert one != grammar._cache_file(tmp_path, text + "\n// edited\n")


def test_a_corrupt_cache_file_is_rebuilt(tmp_path, hologram):
    grammar.build_parser(tmp_path)
    (cache,) = tmp_path.iterdir()
    cache.write_bytes(b"not a cache\n\x00garbage")
    parser = grammar.build_parser(tmp_path)
    assert hologram.parse(parser) == hologram.parse(grammar.build_parser(None))


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into read-only folders")
def test_a_read_only_cache_folder_is_skipped(tmp_path, hologram):
    tmp_path.chmod(0o500)
    try:
        assert hologram.parse(grammar.build_parser(tmp_path)) is not None
        assert list(tmp_path.iterdir()) == []
    finally:
        tmp_path.chmod(0o700)


def test_a_cache_folder_that_cannot_be_made_is_skipped(tmp_path, hologram):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the folder would go")
    assert grammar._cache_file(blocker / "ps2asm", "grammar") is False
    assert hologram.parse(grammar.build_parser(blocker / "ps2asm")) is not None


def test_the_cache_folder_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert grammar.cache_dir() == tmp_path / "ps2asm"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")  # ignored, as the XDG spec says
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert grammar.cache_dir() == tmp_path / "home" / ".cache" / "ps2asm"
    monkeypatch.setattr(grammar.os.path, "expanduser", lambda path: path)  # no home at all
    assert grammar.cache_dir() is None


def test_check_fills_the_user_cache_and_works_when_it_is_unusable(root, tmp_path):
    # the complement modifier ``1 - v0`` is read by the Lark path (parser/fast_lines.py reads
    # the plain lines without Lark's tables, so hologram.psh alone would never build them)
    shader = tmp_path / "complement.psh"
    shader.write_text("ps_1_1\ntex t0\nmul r0, t0, 1 - v0\n", encoding="utf-8")
    blocked = tmp_path / "blocked"
    blocked.write_text("")
    for cache_home, files in ((tmp_path / "cache", 1), (blocked, 0)):
        env = dict(os.environ, XDG_CACHE_HOME=str(cache_home))
        run = subprocess.run([sys.executable, "-m", "ps2asm", "check", str(shader)], env=env,
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0 and run.stderr == ""
        if files:
            assert len(list((cache_home / "ps2asm").iterdir())) == files
