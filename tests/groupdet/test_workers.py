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
