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
    atomic_write_text(target, '{\n "name": "Zürich"\n}\n')
    assert target.read_bytes() == '{\n "name": "Zürich"\n}\n'.encode()
    atomic_write_text(target, "second")  # replaces an existing file
    assert target.read_text(encoding="utf-8") == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_a_callback_writes_the_temporary_path_beside_the_target(tmp_path):
    target = tmp_path / "picture.png"
    target.write_bytes(b"old picture")
    with atomic_path(target) as tmp:
        assert (
            tmp.parent == target.parent and tmp.name.startswith(".picture.png.") and tmp != target
        )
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
    assert (
        _mode(tmp_path / "a.txt")
        == _mode(tmp_path / "b.bin")
        == _mode(tmp_path / "c.txt")
        == expected
    )


def test_output_checks_say_what_is_in_the_way(tmp_path):
    from groupdet.errors import GroupdetError
    from groupdet.fileio import check_output_file, check_output_folder

    a_file = tmp_path / "afile"
    a_file.write_text("x")
    assert check_output_file(tmp_path / "out.json") == tmp_path / "out.json"
    assert check_output_folder(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    with pytest.raises(GroupdetError, match="is a folder, expected a file name"):
        check_output_file(tmp_path, "--json")
    with pytest.raises(GroupdetError, match="is a file, not a folder"):
        check_output_file(a_file / "x.gif", "--out")
    with pytest.raises(GroupdetError, match="folder .* does not exist"):
        check_output_file(tmp_path / "no" / "x.gif")
    with pytest.raises(GroupdetError, match="exists and is not a folder"):
        check_output_folder(a_file, "--out")
    with pytest.raises(GroupdetError, match="afile is a file, not a folder"):
        check_output_folder(a_file / "sub" / "deeper", "--out")
    assert not (tmp_path / "new").exists()  # checks create nothing


@pytest.mark.parametrize(
    "prog,argv",
    [
        (
            "simcrowd",
            ["generate", "campus", "--seeds", "0", "--duration", "2", "--out", "{file}/x"],
        ),
        ("simcrowd", ["run", "plaza", "--duration", "2", "--out", "{file}"]),
        ("simcrowd", ["render", "plaza", "--out", "{file}/x.gif"]),
        ("simcrowd", ["demo", "--out", "{file}/demo.gif"]),
        (
            "groupdet",
            ["eval", "--data", "ucy:zara01", "--model", "baseline:giou", "--toolkit-dir", "{file}"],
        ),
        (
            "groupdet",
            ["eval", "--data", "ucy:zara01", "--model", "baseline:giou", "--json", "{dir}"],
        ),
    ],
)
def test_commands_check_output_paths_before_any_work(tmp_path, capsys, monkeypatch, prog, argv):
    import groupdet.evaluate
    import simcrowd.datasets.record

    def no_work(*a, **k):
        raise AssertionError("work started before the output path was checked")

    monkeypatch.setattr(groupdet.evaluate, "evaluate", no_work)
    monkeypatch.setattr(simcrowd.datasets.record, "simulate_and_sense", no_work)
    a_file = tmp_path / "afile"
    a_file.write_text("x")
    argv = [a.format(file=a_file, dir=tmp_path) for a in argv]
    if prog == "simcrowd":
        from simcrowd.cli import main
    else:
        from groupdet.cli import main
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"{prog} {argv[0]}: error: --" in err and ("afile" in err or "is a folder" in err), err
    assert a_file.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


# --- output paths checked before any work ----------------------------------------------------


def test_a_write_on_a_read_only_file_system_names_the_target_not_a_temporary_file(
    read_only_folder,
):
    target = read_only_folder / "x.json"
    with pytest.raises(OSError) as info:
        atomic_write_text(target, "{}")
    assert info.value.filename == str(target) and ".tmp" not in str(info.value)


def test_output_checks_try_a_file_in_the_folder(read_only_folder):
    from groupdet.errors import GroupdetError
    from groupdet.fileio import check_output_file, check_output_folder

    for check, path in (
        (check_output_file, read_only_folder / "x.json"),
        (check_output_folder, read_only_folder / "out"),
        (check_output_folder, read_only_folder / "out" / "deeper"),
        (check_output_folder, read_only_folder),
    ):
        with pytest.raises(
            GroupdetError, match=f"^--flag {path}: folder {read_only_folder} is not"
        ):
            check(path, "--flag")


def test_output_checks_leave_nothing_behind_and_find_a_file_above(tmp_path):
    from groupdet.errors import GroupdetError
    from groupdet.fileio import check_output_file, check_output_folder

    assert check_output_file(tmp_path / "x.json", "--json") == tmp_path / "x.json"
    assert check_output_folder(tmp_path / "a" / "b", "--out") == tmp_path / "a" / "b"
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "f").write_text("keep")
    for check, path in (
        (check_output_file, tmp_path / "f" / "a" / "b" / "x.json"),
        (check_output_folder, tmp_path / "f" / "a" / "b"),
    ):
        with pytest.raises(GroupdetError, match=f"--out {path}: {tmp_path / 'f'} is a file"):
            check(path, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_an_unrelated_non_empty_folder_is_refused_unless_forced(tmp_path):
    from groupdet.errors import GroupdetError
    from groupdet.fileio import check_output_folder

    def ours(folder):
        return (folder / "manifest.json").is_file()

    (tmp_path / "empty").mkdir()
    assert check_output_folder(tmp_path / "empty", "--out", ours=ours)
    (tmp_path / "theirs").mkdir()
    (tmp_path / "theirs" / "notes.txt").write_text("x")
    with pytest.raises(GroupdetError, match="holds no earlier output.*--force"):
        check_output_folder(tmp_path / "theirs", "--out", ours=ours)
    assert check_output_folder(tmp_path / "theirs", "--out", ours=ours, force=True)
    (tmp_path / "theirs" / "manifest.json").write_text("{}")
    assert check_output_folder(tmp_path / "theirs", "--out", ours=ours)
