"""groupdet.workers: a pool's workers end with the command that started them, after a
kill -9 that never reaches them, with both start methods the project's pools use."""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import time

import pytest
from interruptible import SIGINT_DEFAULT

from groupdet.workers import process_alive as _alive

SCRIPT = """
import concurrent.futures as cf, multiprocessing, os, sys, time
from groupdet.workers import exit_with_parent
init = exit_with_parent if sys.argv[2] == "watch" else None
pool = cf.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context(sys.argv[1]), initializer=init,
                              initargs=(os.getpid(),) if init else ())
print(pool.submit(os.getpid).result(), flush=True)
pool.submit(time.sleep, 120)
time.sleep(120)
"""


def _worker_after_kill(method: str, watch: bool, wait_s: float) -> bool:
    """Start a pool in a script, kill -9 the script, and say whether its worker is alive
    ``wait_s`` seconds later (or as soon as it is gone)."""
    script = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, method, "watch" if watch else "plain"],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        worker = int(script.stdout.readline())
        assert _alive(worker)
        script.send_signal(signal.SIGKILL)
        script.wait()
        deadline = time.monotonic() + wait_s
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.1)
        return _alive(worker)
    finally:
        try:
            os.killpg(script.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
@pytest.mark.parametrize(
    "method", [m for m in ("spawn", "forkserver") if m in multiprocessing.get_all_start_methods()]
)
def test_a_worker_exits_when_its_command_is_killed(method):
    assert not _worker_after_kill(method, watch=True, wait_s=20), (
        "the worker outlived the killed command"
    )


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
def test_without_the_watch_the_worker_would_outlive_its_command():
    # What the watch is for: a plain pool's worker goes on with its job.
    assert _worker_after_kill("spawn", watch=False, wait_s=3)


def test_process_alive():
    assert _alive(os.getpid())
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.monotonic() + 20
    while _alive(child.pid) and time.monotonic() < deadline:  # exited, not yet waited for: a zombie
        time.sleep(0.05)
    assert not _alive(child.pid)
    child.wait()
    assert not _alive(child.pid)


# ----------------------------------------------------------------------------- run_pool
def _square(x: int) -> int:
    if x < 0:
        raise ValueError(f"negative: {x}")
    return x * x


@pytest.mark.parametrize("workers", [1, 2])
def test_run_pool_hands_every_result_on_and_reraises_a_failed_job(workers):
    from groupdet.workers import run_pool

    got = {}
    run_pool(_square, [1, 2, 3, 4], got.__setitem__, workers)
    assert got == {1: 1, 2: 4, 3: 9, 4: 16}
    cleaned = []
    with pytest.raises(ValueError, match="negative: -1"):
        run_pool(_square, [1, -1, 2], lambda j, r: None, workers, cleanup=lambda: cleaned.append(1))
    assert cleaned == [1]


POOL_SCRIPT = """
import sys, time
from pathlib import Path
from groupdet.workers import Interrupted, run_pool

def job(i):
    time.sleep(0.2 if i == 0 else 60)
    return i

if __name__ == "__main__":
    try:
        run_pool(job, range(6), lambda j, r: print("done", j, flush=True), 2,
                 cleanup=lambda: print("cleanup", flush=True))
    except Interrupted as stop:
        print(f"stopped {stop.finished} of {stop.total}", flush=True)
        sys.exit(130)
"""


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
@pytest.mark.parametrize("sig, group", [(signal.SIGINT, True), (signal.SIGTERM, False)])
def test_run_pool_stops_at_once_on_ctrl_c_or_sigterm(tmp_path, sig, group):
    """Ctrl-C (to the process group, as a terminal sends it) or SIGTERM (to the command):
    the 60 s jobs are not waited for, cleanup runs, the count of finished jobs is told."""
    script = tmp_path / "pool.py"
    script.write_text(POOL_SCRIPT)
    proc = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **SIGINT_DEFAULT,
    )
    try:
        assert proc.stdout.readline().strip() == "done 0"
        time.sleep(0.3)
        t0 = time.monotonic()
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        out, _ = proc.communicate(timeout=20)
        assert time.monotonic() - t0 < 5.0
        assert proc.returncode == 130
        assert out.split("\n")[:2] == ["cleanup", "stopped 1 of 6"]
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_remove_temporaries_removes_only_the_names_asked_for(tmp_path):
    from groupdet.fileio import atomic_path
    from groupdet.workers import remove_temporaries

    (tmp_path / "sub").mkdir()
    writers = [atomic_path(tmp_path / "states.csv"), atomic_path(tmp_path / "sub" / "a.png")]
    left = [w.__enter__() for w in writers]  # what a killed writer leaves: never renamed
    keep = [tmp_path / ".notes.txt.abcd1234.tmp", tmp_path / "x.tmp", tmp_path / "states.csv"]
    for p in keep:
        p.write_text("mine")
    assert remove_temporaries(tmp_path, ["states.csv", "robot.csv"]) == [left[0]]
    assert left[1].exists()
    assert remove_temporaries(tmp_path / "sub", recursive=True) == [left[1]]
    assert all(p.read_text() == "mine" for p in keep)
