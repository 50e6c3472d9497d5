"""Interrupted generation: Ctrl-C stops at once and keeps the finished sequences; after a
kill -9 at any moment, a rerun gives the bytes of an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from interruptible import SIGINT_DEFAULT

ARGS = ["campus", "--seeds", "0-3", "--duration", "6", "--formats", "jrdb", "--no-progress"]


def _generate(out: Path, workers: int) -> subprocess.Popen:
    code = "import sys; from simcrowd.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.Popen(
        [
            sys.executable,
            "-c",
            code,
            "generate",
            *ARGS,
            "--workers",
            str(workers),
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        **SIGINT_DEFAULT,
    )


def _session(sid: int) -> list[str]:
    """The running (not zombie) processes of session ``sid``, as ``"pid command"``."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        fields = text.rsplit(")", 1)[1].split()
        if int(fields[3]) == sid and fields[0] != "Z":
            out.append(f"{stat.parent.name} {text.split('(', 1)[1].split(')', 1)[0]}")
    return out


def _labels(out: Path) -> list[str]:
    d = out / "labels" / "labels_2d_stitched"
    return sorted(p.name for p in d.glob("*.json")) if d.is_dir() else []


def _tree(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


def _wait_for_first(out: Path, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not _labels(out):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "no sequence finished"
        time.sleep(0.05)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen") / "whole"
    proc = _generate(out, 2)
    assert proc.wait() == 0, proc.communicate()
    return _tree(out)


def test_ctrl_c_stops_and_keeps_the_finished_sequences(tmp_path, reference):
    out = tmp_path / "interrupted"
    proc = _generate(out, 2)
    _wait_for_first(out, proc)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130
    kept = _labels(out)
    assert 1 <= len(kept) < 4, kept  # what had finished, not the rest
    time.sleep(1.0)
    assert _labels(out) == kept  # no worker goes on writing after the command has returned
    for name in kept:
        rel = f"labels/labels_2d_stitched/{name}"
        assert (out / rel).read_bytes() == reference[rel]  # finished files are complete
    assert _generate(out, 1).wait() == 0  # the rerun finishes the rest
    assert _tree(out) == reference


def test_kill_9_then_rerun_gives_the_bytes_of_an_uninterrupted_run(tmp_path, reference):
    out = tmp_path / "killed"
    proc = _generate(out, 2)
    _wait_for_first(out, proc)
    time.sleep(0.3)  # somewhere in the middle of the next sequences
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # The workers and their fork server exit on their own (idle ones when the command's
    # pipes close, busy ones within 0.5 s by groupdet.workers' watch): none goes on
    # writing beside the rerun.
    deadline = time.monotonic() + 20
    while _session(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = _session(proc.pid)
    if left:
        os.killpg(proc.pid, signal.SIGKILL)
    assert not left, f"processes of the killed command still running: {left}"
    assert _generate(out, 2).wait() == 0
    assert _tree(out) == reference


def test_sigterm_stops_like_ctrl_c_and_leaves_no_temporary_file(tmp_path, reference):
    out = tmp_path / "terminated"
    proc = _generate(out, 2)
    _wait_for_first(out, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert b"run the same command again" in err
    assert not list(out.rglob("*.tmp"))
    for name in _labels(out):
        rel = f"labels/labels_2d_stitched/{name}"
        assert (out / rel).read_bytes() == reference[rel]
