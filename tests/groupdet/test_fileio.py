"""The atomic writers: a target appears complete or not at all, an old file survives a failed
write, no temporary file is left, and results get ordinary file permissions."""

from __future__ import annotations

import os
import stat
from contextlib import contextmanager
from pathlib import Path

import pytest

from groupdet.fileio import atomic_path, atomic_write_text


@contextmanager
def umask(mask: int):
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_text_is_written_as_utf8_with_newline_line_ends(tmp_path):
    target = tmp_path / "report.json"
    atomic_write_text(target, "{\n \"name\": \"Zürich\"\n}\n")
    assert target.read_bytes() == "{\n \"name\": \"Zürich\"\n}\n".encode("utf-8")
    atomic_write_text(target, "second")  # replaces an existing file
    assert target.read_text(encoding="utf-8") == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_a_callback_writes_the_temporary_path_beside_the_target(tmp_path):
    target = tmp_path / "picture.png"
    target.write_bytes(b"old picture")
    with atomic_path(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.startswith(".picture.png.") and tmp != target
        tmp.write_bytes(b"new picture, part 1")
        with open(tmp, "ab") as fh:
            fh.write(b" and part 2")
        # Until the block ends the old file is what a reader sees.
        assert target.read_bytes() == b"old picture"
    assert target.read_bytes() == b"new picture, part 1 and part 2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["picture.png"]


class WriterFailed(Exception):
    pass


@pytest.mark.parametrize("existing", [True, False])
def test_a_failure_mid_write_leaves_the_old_file_and_no_temporary_file(tmp_path, existing):
    target = tmp_path / "labels.json"
    if existing:
        target.write_text("old, complete")
    with pytest.raises(WriterFailed):
        with atomic_path(target) as tmp:
            tmp.write_text("half of the new cont")
            raise WriterFailed("disk full")
    assert (target.read_text() == "old, complete") if existing else not target.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == (["labels.json"] if existing else [])


def test_atomic_write_text_failing_while_writing_keeps_the_old_file(tmp_path):
    target = tmp_path / "scores.txt"
    target.write_text("old")
    with pytest.raises(UnicodeEncodeError):
        atomic_write_text(target, "new text with a lone surrogate \ud800")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scores.txt"]


def test_an_interrupt_also_removes_the_temporary_file(tmp_path):
    target = tmp_path / "model.onnx"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"\x00" * 100)
            raise KeyboardInterrupt
    assert not list(tmp_path.iterdir())


def test_a_missing_folder_is_an_error_and_creates_nothing(tmp_path):
    with pytest.raises(FileNotFoundError):
        atomic_write_text(tmp_path / "no" / "such" / "folder.txt", "x")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("mask, expected", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_results_get_ordinary_file_permissions(tmp_path, mask, expected):
    # Ordinary: 0o666 less the umask, as open() would give, not the temporary file's 0o600.
    with umask(mask):
        atomic_write_text(tmp_path / "a.txt", "x")
        with atomic_path(tmp_path / "b.bin") as tmp:
            tmp.write_bytes(b"x")
        (tmp_path / "c.txt").write_text("x")  # what a plain write gives
    assert _mode(tmp_path / "a.txt") == _mode(tmp_path / "b.bin") == _mode(tmp_path / "c.txt") == expected
