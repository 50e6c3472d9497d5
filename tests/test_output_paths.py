"""Every command of both command lines that writes checks its output path before any work.

Each writing command is run with an output path it cannot write: one under a regular file
(root ignores permissions, so a file in the way is the portable case) and one on a read-only
file system (a tmpfs mounted read-only; skipped where mounting is not permitted). Each must
exit 2 with one line that names the flag, print nothing of its work, and write nothing.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from groupdet.cli import main as groupdet_main
from simcrowd.cli import main as simcrowd_main

GT_ROW = "0 15 10 10 50 90 1 1 0\n"
DET_ROW = "0 15 10 10 50 90 1 1 0.9\n"


def _jrdb_files(folder: Path) -> list[str]:
    (folder / "gt.txt").write_text(GT_ROW)
    (folder / "det.txt").write_text(DET_ROW)
    return ["--gt", str(folder / "gt.txt"), "--det", str(folder / "det.txt")]


#: (id, command line, argv before the output flag, the output flag, a file (True) or a folder).
COMMANDS = [
    ("eval-json", groupdet_main, ["eval", "--data", "ucy:zara01", "--model", "baseline:giou"], "--json", True),
    ("eval-toolkit", groupdet_main, ["eval", "--data", "ucy:zara01", "--model", "baseline:giou"], "--toolkit-dir", False),
    ("jrdb-eval", groupdet_main, ["jrdb-eval", "JRDB"], "--json", True),
    ("export", groupdet_main, ["export", "--model", "pretrained"], "--onnx", True),
    ("run", simcrowd_main, ["run", "corridor", "--duration", "2", "--no-progress"], "--out", False),
    ("generate", simcrowd_main, ["generate", "corridor", "--seeds", "0", "--duration", "4", "--no-progress"], "--out", False),
    ("demo", simcrowd_main, ["demo", "--duration", "4", "--no-progress"], "--out", True),
    ("render", simcrowd_main, ["render", "plaza"], "--out", True),
    ("calibrate", simcrowd_main, ["calibrate", "corridor", "--real", "ucy:zara01", "--steps", "1"], "--json", True),
    ("nav-eval", simcrowd_main, ["nav-eval", "--policy", "mpc", "--scenario", "nav-plaza", "--episodes", "1"], "--json", True),
    ("stress", simcrowd_main, ["stress", "default", "--model", "baseline:giou", "--seeds", "0", "--no-progress", "--no-plots"], "--out", False),
]  # fmt: skip


def _name(flag: str, is_file: bool, argv: list[str]) -> str:
    if not is_file:
        return "out"
    if flag == "--out":
        return "x.gif" if argv[0] == "demo" else "x.png"
    return "x.onnx" if flag == "--onnx" else "x.json"


def _run_bad(main, argv, flag, bad: Path, work: Path, monkeypatch, capsys):
    if argv[0] == "jrdb-eval":
        argv = ["jrdb-eval", *_jrdb_files(work.parent)]
    monkeypatch.chdir(work)
    code = main([*argv, flag, str(bad)])
    captured = capsys.readouterr()
    assert code == 2, captured
    assert captured.out == "", f"printed work before refusing the output path: {captured.out!r}"
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1, captured.err
    assert f"{flag} {bad}" in lines[0] and "error:" in lines[0]
    assert ".tmp" not in lines[0]
    assert list(work.iterdir()) == []
    return lines[0]


@pytest.mark.parametrize("cid, main, argv, flag, is_file", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_an_output_path_under_a_file_is_refused_before_any_work(
    cid, main, argv, flag, is_file, tmp_path, monkeypatch, capsys
):
    blocker = tmp_path / "blocker"
    blocker.write_text("a user's file\n")
    work = tmp_path / "work"
    work.mkdir()
    bad = blocker / "sub" / _name(flag, is_file, argv)
    line = _run_bad(main, argv, flag, bad, work, monkeypatch, capsys)
    assert f"{blocker} is a file, not a folder" in line
    assert blocker.read_text() == "a user's file\n"


@pytest.mark.parametrize("cid, main, argv, flag, is_file", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_an_output_path_on_a_read_only_file_system_is_refused_before_any_work(
    cid, main, argv, flag, is_file, tmp_path, read_only_folder, monkeypatch, capsys
):
    work = tmp_path / "work"
    work.mkdir()
    bad = read_only_folder / _name(flag, is_file, argv)
    line = _run_bad(main, argv, flag, bad, work, monkeypatch, capsys)
    assert f"folder {read_only_folder} is not writable (Read-only file system)" in line
    assert list(read_only_folder.iterdir()) == []


def test_stress_refuses_an_unrelated_non_empty_folder_unless_forced(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("a user's notes\n")
    argv = ["stress", "default", "--model", "baseline:giou", "--out", str(out)]
    assert simcrowd_main(argv + ["--seeds", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"--out {out}: exists, is not empty" in err and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_run_refuses_an_unrelated_non_empty_folder_unless_forced(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("a user's notes\n")
    argv = ["run", "corridor", "--duration", "0.4", "--no-progress", "--out", str(out)]
    assert simcrowd_main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and f"--out {out}: exists, is not empty" in captured.err
    assert "--force" in captured.err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert simcrowd_main([*argv, "--force"]) == 0
    assert (out / "run.json").is_file() and (out / "notes.txt").read_text() == "a user's notes\n"
    assert simcrowd_main(argv) == 0  # a run folder now: a second run replaces it
    leftover = tmp_path / "interrupted"
    leftover.mkdir()
    (leftover / ".states.csv.abc123.tmp").write_text("partial")
    assert simcrowd_main([*argv[:-1], str(leftover)]) == 0
