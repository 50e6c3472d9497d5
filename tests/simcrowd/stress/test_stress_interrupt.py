"""``simcrowd stress`` stopped by a real signal: Ctrl-C (SIGINT to the whole process group, as
a terminal sends it) with two workers stops within seconds, keeps the finished cells and a
rerun resumes them; a ``kill -9`` leaves temporary files that the rerun removes; an
unrelated non-empty ``--out`` is refused."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from interruptible import SIGINT_DEFAULT

from simcrowd.cli import main

# Two seeds; per seed one world for the clean cells and the sensor axes (many cells: a long
# job), two more for the density levels.
PLAN = """name: interrupt
scenario: campus
duration: 12
seeds: [0, 1]
axes:
  - {name: jitter, description: Box jitter, unit: fraction, parameter: sensor.noise.detector.center_sigma, levels: [0.04, 0.1, 0.2, 0.3, 0.4]}
  - {name: misses, description: Missed boxes, unit: fraction, parameter: sensor.noise.detector.miss_base, levels: [0.05, 0.1, 0.2, 0.35, 0.5]}
  - {name: density, description: More people, unit: factor, parameter: scenario.density, levels: [1, 2, 3]}
"""
CELLS = 26  # 13 levels x 2 seeds


@pytest.fixture
def plan(tmp_path: Path) -> Path:
    p = tmp_path / "interrupt.yaml"
    p.write_text(PLAN)
    return p


def _stress(plan: Path, out: Path, workers: int = 2) -> subprocess.Popen:
    code = "import sys; from simcrowd.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["stress", str(plan), "--model", "baseline:giou", "--out", str(out), "--no-progress"]
    return subprocess.Popen(
        [sys.executable, "-c", code, *argv, "--workers", str(workers), "--no-plots"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **SIGINT_DEFAULT,
    )


def _cells(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.glob("cells/*/*/*.*"))}


def _wait_for_a_cell(out: Path, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while not list(out.glob("cells/*/*/*.json")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "no cell finished"
        time.sleep(0.05)


def _session(sid: int) -> list[str]:
    """The running (not zombie) processes of session ``sid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            found.append(stat.parent.name)
    return found


def _gone(proc: subprocess.Popen, within: float = 10.0) -> list[str]:
    deadline = time.monotonic() + within
    while _session(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = _session(proc.pid)
    if left:
        os.killpg(proc.pid, signal.SIGKILL)
    return left


@pytest.mark.parametrize("to", ["group", "command"])
def test_ctrl_c_with_two_workers_stops_at_once_keeps_cells_and_resumes(plan, tmp_path, to):
    out = tmp_path / "out"
    proc = _stress(plan, out)
    _wait_for_a_cell(out, proc)
    time.sleep(0.3)  # the workers are in the middle of their next cells
    t0 = time.monotonic()
    if to == "group":
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
    else:
        proc.send_signal(signal.SIGINT)  # kill -INT of the command alone
    _, err = proc.communicate(timeout=30)
    took = time.monotonic() - t0
    assert proc.returncode == 130, err
    assert took < 5.0, f"stopped {took:.1f} s after Ctrl-C"
    assert not _gone(proc, 5.0), "workers still running after the command returned"
    kept = _cells(out)
    assert kept and not list(out.rglob("*.tmp"))
    m = re.search(r"stopped with (\d+) of (\d+) cells finished", err)
    assert m and int(m.group(2)) == CELLS and int(m.group(1)) == len(kept) // 2, err
    assert "run the same command again to resume" in err
    assert "Traceback" not in err, err
    time.sleep(0.5)
    assert _cells(out) == kept  # nothing went on writing
    # The rerun keeps what was made and makes the rest.
    proc = _stress(plan, out)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    m = re.search(r"(\d+) cells made, (\d+) reused", err)
    assert m and int(m.group(2)) == len(kept) // 2 and int(m.group(1)) == CELLS - len(kept) // 2
    after = _cells(out)
    assert all(after[k] == v for k, v in kept.items())


def test_sigterm_stops_the_same_way(plan, tmp_path):
    out = tmp_path / "out"
    proc = _stress(plan, out)
    _wait_for_a_cell(out, proc)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)  # to the command only
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and time.monotonic() - t0 < 5.0, err
    assert "cells finished" in err
    assert not _gone(proc, 5.0)
    assert not list(out.rglob("*.tmp"))


def test_a_rerun_after_kill_9_removes_the_temporary_files_left(plan, tmp_path):
    out = tmp_path / "out"
    proc = _stress(plan, out, workers=1)
    _wait_for_a_cell(out, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _gone(proc)
    # What a kill -9 in the middle of writing a cell or a picture leaves (atomic_path names).
    leftovers = [
        out / "plots" / ".mAP.png.k2j3h4g5.tmp",
        out / "cells" / "density" / "1" / ".0.npz.abcd1234.tmp",
        out / ".results.csv.x9y8z7w6.tmp",
    ]
    for p in leftovers:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"half a file")
    mine = out / "plots" / "notes.tmp"  # not of the command's naming: kept
    mine.write_text("mine")
    proc = _stress(plan, out, workers=1)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert not [p for p in leftovers if p.exists()]
    assert mine.read_text() == "mine"


def test_out_must_be_new_empty_or_an_earlier_run_of_the_plan(plan, tmp_path, capsys):
    argv = ["stress", str(plan), "--model", "baseline:giou", "--no-progress", "--out"]
    other = tmp_path / "other"
    other.mkdir()
    (other / "thesis.tex").write_text("mine")
    assert main([*argv, str(other)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1 and f"--out {other}: exists, is not empty and holds no stress run" in err[0]
    )
    assert sorted(p.name for p in other.iterdir()) == ["thesis.tex"]
    run = tmp_path / "run"
    run.mkdir()
    (run / "stress.json").write_text(json.dumps({"generator": "simcrowd stress", "plan": "x"}))
    assert main([*argv, str(run)]) == 2
    assert "holds a stress run of plan 'x', not 'interrupt'" in capsys.readouterr().err
    assert sorted(p.name for p in run.iterdir()) == ["stress.json"]
