"""Worker processes that end with the command that started them.

Ctrl-C reaches a command's worker processes (they share its terminal's process group), but
``kill`` or ``kill -9`` of the command does not: its pool's workers would go on with their
jobs, writing into the folders a rerun of the command then shares with them. A pool built
with ``initializer=exit_with_parent, initargs=(os.getpid(),)`` does not outlive its
command: each worker watches its parent process and the command, and exits when either has
gone. (With the ``forkserver`` start method the parent is the fork server, which may
outlive the command, so the command is watched by its pid.) Files written atomically
(``groupdet.fileio``) are then either complete or absent.

:func:`run_pool` is the one way a command runs jobs in such a pool. It turns Ctrl-C
(``KeyboardInterrupt``) and ``SIGTERM`` into a clean stop: the queued jobs are cancelled,
the running workers terminated (their unfinished work is lost, nothing else), the
temporary files they leave removed, and :class:`Interrupted` (a ``KeyboardInterrupt``)
says how many jobs had finished, so the command can say what it kept and how to resume.
:func:`remove_temporaries` removes the temporary files of :func:`groupdet.fileio.atomic_path`
that a killed process (a worker, or the command after ``kill -9``) left behind.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

__all__ = [
    "exit_with_parent",
    "process_alive",
    "Interrupted",
    "sigterm_as_interrupt",
    "run_pool",
    "remove_temporaries",
]

J = TypeVar("J")
R = TypeVar("R")


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` is running: it exists and, where ``/proc`` tells, is not a
    zombie (a process that has exited and not yet been waited for by its parent)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False
    except OSError:
        pass
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def exit_with_parent(command: int | None = None, every_s: float = 0.5) -> None:
    """Pool initializer: exit this process within ``every_s`` seconds of its parent's death
    or of the death of process ``command`` (the pid of the command that made the pool).

    Starts a daemon thread that polls both and ends the process with ``os._exit(1)``: no
    clean-up runs, as after a kill, so an unfinished job leaves only its temporary files.
    """
    parent = os.getppid()
    threading.Thread(
        target=_watch, args=(parent, command, every_s), daemon=True, name="exit-with-parent"
    ).start()


def _watch(parent: int, command: int | None, every_s: float) -> None:
    while os.getppid() == parent and (command is None or process_alive(command)):
        time.sleep(every_s)
    os._exit(1)


class Interrupted(KeyboardInterrupt):
    """A pool stopped by Ctrl-C or ``SIGTERM``: ``finished`` of ``total`` jobs had finished
    (their results were handed on), the others were cancelled or terminated."""

    def __init__(self, finished: int, total: int):
        super().__init__(f"{finished} of {total} jobs finished")
        self.finished = finished
        self.total = total


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, ``SIGTERM`` raises ``KeyboardInterrupt`` in the main thread, as
    Ctrl-C does (outside the main thread, or where no handler can be set, nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except (ValueError, OSError):
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _worker_start(command: int) -> None:
    """Pool initializer: Ctrl-C is the command's to handle (it stops the pool), so a worker
    ignores ``SIGINT`` (the terminal sends it to the whole process group), and it exits
    with its command (:func:`exit_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(command)


def _stop(pool: Any, wait_s: float = 2.0) -> None:
    """Cancel the pool's queued jobs, terminate its worker processes and wait up to
    ``wait_s`` seconds for them to end (then kill them)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    # The pool's own thread cancels what has not started (a future cancelled here as well
    # would make that thread fail on it).
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    deadline = time.monotonic() + wait_s
    for proc in procs:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)
    # The pool's thread then sees its workers gone, fails what was running and releases
    # the pool's queues (else the resource tracker warns of leaked semaphores at exit).
    thread = getattr(pool, "_executor_manager_thread", None)
    if thread is not None:
        thread.join(max(0.5, deadline - time.monotonic()))


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """Within the block, ``SIGINT`` waits (it is delivered when the block ends): processes
    started in it (the fork server, the workers) inherit the blocked signal, so Ctrl-C, which
    the terminal sends to the whole process group, reaches only the command."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def run_pool(
    fn: Callable[[J], R],
    jobs: Sequence[J],
    on_result: Callable[[J, R], None],
    workers: int = 1,
    preload: Sequence[str] = (),
    cleanup: Callable[[], None] | None = None,
) -> None:
    """Run ``fn(job)`` for every job, ``on_result(job, result)`` in this process as each
    finishes (in completion order), in ``workers`` processes (1: in this process, in order).

    The pool's processes fork from a server that has imported the modules ``preload``
    names (``forkserver``, else ``spawn``), ignore Ctrl-C and exit with the command
    (:func:`exit_with_parent`); they start with ``SIGINT`` blocked, so Ctrl-C in a terminal
    reaches the command alone. Ctrl-C or ``SIGTERM`` (:func:`sigterm_as_interrupt`), or a
    job's exception, stops the pool at once: queued jobs are cancelled, running workers
    terminated, then ``cleanup()`` runs (remove the temporary files they left:
    :func:`remove_temporaries`).

    Raises:
        Interrupted: on Ctrl-C or ``SIGTERM`` (``finished`` counts the results handed on).
        the exception of a failed job (``fn``'s or ``on_result``'s), after the stop.
    """
    jobs = list(jobs)
    finished = 0
    with sigterm_as_interrupt():
        if workers <= 1:
            try:
                for job in jobs:
                    on_result(job, fn(job))
                    finished += 1
            except BaseException as exc:
                if cleanup is not None:
                    cleanup()
                if isinstance(exc, KeyboardInterrupt):
                    raise Interrupted(finished, len(jobs)) from None
                raise
            return
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        ctx = mp.get_context(method)
        if method == "forkserver" and preload:
            ctx.set_forkserver_preload(list(preload))
        pool = None
        try:
            with _sigint_blocked():  # the pool starts its processes as jobs are submitted
                pool = ProcessPoolExecutor(
                    max_workers=workers,
                    mp_context=ctx,
                    initializer=_worker_start,
                    initargs=(os.getpid(),),
                )
                futures = {pool.submit(fn, job): job for job in jobs}
            for fut in as_completed(futures):
                on_result(futures[fut], fut.result())
                finished += 1
        except BaseException as exc:
            if pool is not None:
                _stop(pool)
            if cleanup is not None:
                cleanup()
            if isinstance(exc, KeyboardInterrupt):
                raise Interrupted(finished, len(jobs)) from None
            raise
        pool.shutdown(wait=True)


def remove_temporaries(
    folder: str | os.PathLike, names: Iterable[str] | None = None, recursive: bool = False
) -> list[Path]:
    """Remove the temporary files :func:`groupdet.fileio.atomic_path` names
    ``.<name>.<random>.tmp`` in ``folder`` (and its subfolders with ``recursive``), of the
    final names ``names`` only (None: of any name); returns the paths removed.

    Call it before writing into a folder again: such a file is what a killed writer left
    (a live one in this folder would be the same command running twice).
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    pattern = "**/.*.tmp" if recursive else ".*.tmp"
    wanted = None if names is None else set(names)
    removed = []
    for tmp in folder.glob(pattern):
        stem = tmp.name[1:-4]  # "<name>.<random>"
        name, dot, rand = stem.rpartition(".")
        if not dot or not rand or (wanted is not None and name not in wanted):
            continue
        if tmp.is_file() and not tmp.is_symlink():
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed
