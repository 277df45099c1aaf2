"""ps2asm.files.output: atomic regular files, modes, failures that leave the old file."""
from __future__ import annotations

import errno
import os
import stat

import pytest

from ps2asm.files import FileError, output_path, write_bytes, write_text
from ps2asm.files.errors import reason


@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield
    os.umask(old)


def test_new_file_gets_the_umask_mode(tmp_path, umask_027):
    path = write_text(tmp_path / "sub" / "a.txt", "hello\n")
    assert path.read_text() == "hello\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


def test_replacing_keeps_the_old_mode(tmp_path, umask_027):
    path = tmp_path / "a.txt"
    path.write_text("old")
    path.chmod(0o604)
    write_text(path, "new")
    assert path.read_text() == "new"
    assert stat.S_IMODE(path.stat().st_mode) == 0o604


def test_a_failing_writer_leaves_the_old_file_and_no_temp(tmp_path):
    path = tmp_path / "a.bin"
    path.write_bytes(b"old")
    with pytest.raises(FileError) as info, output_path(path) as target:
        target.write_bytes(b"half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert str(info.value) == f"{path}: error: cannot write: no space left on device [io]"
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin"]


def test_an_interrupt_leaves_the_old_file_and_no_temp(tmp_path):
    path = tmp_path / "a.bin"
    path.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt), output_path(path) as target:
        target.write_bytes(b"half")
        raise KeyboardInterrupt
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin"]


def test_other_errors_pass_through_unchanged(tmp_path):
    with pytest.raises(RuntimeError), output_path(tmp_path / "x"):
        raise RuntimeError("a bug stays a bug")
    assert list(tmp_path.iterdir()) == []


def test_directory_and_file_as_parent_are_located_errors(tmp_path):
    with pytest.raises(FileError, match="is a directory"):
        write_bytes(tmp_path, b"x")
    (tmp_path / "plain").write_text("x")
    with pytest.raises(FileError, match="is not a directory"):
        write_bytes(tmp_path / "plain" / "child.bin", b"x")


def test_symlink_target_is_replaced_and_the_link_kept(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real.name)
    write_text(link, "new")
    assert link.is_symlink() and os.readlink(link) == "real.txt"
    assert real.read_text() == "new"


@pytest.mark.parametrize("code, words", [
    (errno.EACCES, "permission denied"), (errno.EISDIR, "is a directory"),
    (errno.ENOSPC, "no space left on device"), (errno.EROFS, "read-only file system"),
])
def test_reasons_are_plain_words(code, words):
    assert reason(OSError(code, os.strerror(code))) == words
