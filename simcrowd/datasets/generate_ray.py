"""The Ray backend of :func:`simcrowd.datasets.generate.generate` (``--backend ray``).

Each job runs as a Ray task that makes its sequence in a temporary folder of the worker's
node and returns the files as bytes (:func:`_ray_sequence`); the driver writes them under
the output folder (:func:`_write_files`), so the nodes need no shared file system.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

from .. import __version__
from ..errors import GenerateError
from .dataset import sequence_files
from .job import Job, run_job

__all__ = ["init_ray", "_run_ray", "_ray_sequence", "_write_files", "_remove_folders_of_dead_tasks"]


#: The prefix of a Ray task's temporary folder, ``<prefix><pid of the worker>-<random>``.
_TASK_FOLDER = "simcrowd-generate-"


def _remove_folders_of_dead_tasks(tmp: Path) -> None:
    """Remove the task folders under ``tmp`` whose worker process has gone (a task stopped
    by Ctrl-C or a failure is killed and leaves its folder behind). POSIX only (elsewhere
    ``os.kill`` would end the process it asks about)."""
    import shutil

    if os.name != "posix":
        return
    for folder in tmp.glob(f"{_TASK_FOLDER}*-*"):
        pid = folder.name[len(_TASK_FOLDER) :].split("-", 1)[0]
        if not pid.isdigit() or not folder.is_dir():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(folder, ignore_errors=True)
        except OSError:
            pass  # a live process of another user


def _ray_sequence(job: Job, version: str) -> tuple[str, list[tuple[str, bytes]]]:
    """One Ray task: make ``job``'s sequence in a temporary folder of the worker's node
    (after removing those of dead tasks) and return its name and its files as ``(path
    relative to the output folder, bytes)``, in the order the driver writes them (any file
    :func:`~simcrowd.datasets.dataset.sequence_files` does not list first, then those it lists, the
    labels file last).

    Raises:
        GenerateError: the worker's simcrowd is not ``version``, the driver's (the files
            would not be those of the driver's version).
    """
    import tempfile

    if __version__ != version:
        raise GenerateError(
            f"a Ray worker has simcrowd {__version__}, the driver {version}: install the same version on every node"
        )
    _remove_folders_of_dead_tasks(Path(tempfile.gettempdir()))
    with tempfile.TemporaryDirectory(prefix=f"{_TASK_FOLDER}{os.getpid()}-") as tmp:
        run_job(replace(job, out=tmp))
        listed = [
            p.relative_to(tmp) for p in sequence_files(tmp, job.sequence, job.formats, job.windows)
        ]
        found = sorted(p.relative_to(tmp) for p in Path(tmp).rglob("*") if p.is_file())
        order = [p for p in found if p not in listed] + listed
        return job.sequence, [(p.as_posix(), (Path(tmp) / p).read_bytes()) for p in order]


def _write_files(out: str | Path, files: Sequence[tuple[str, bytes]]) -> None:
    """Write a sequence's files (:func:`_ray_sequence`'s list) under ``out``, one by one,
    each atomically, in the list's order."""
    from groupdet.fileio import atomic_path

    for rel, data in files:
        path = Path(out) / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)


def init_ray(workers: int) -> bool:
    """Connect to the running Ray of this process, else to the cluster ``RAY_ADDRESS``
    names, else start a local one of ``workers`` CPUs (no dashboard, no log lines).

    Returns:
        True when this call started Ray (the caller shuts down what it started).
    """
    import logging

    import ray

    if ray.is_initialized():
        return False
    local = os.environ.get("RAY_ADDRESS") is None
    ray.init(
        num_cpus=workers if local else None,
        include_dashboard=False,
        log_to_driver=False,
        logging_level=logging.WARNING,
    )
    return True


def _run_ray(jobs: Sequence[Job], workers: int, on_done: Callable[[str], None]) -> None:
    """The jobs as Ray tasks, at most ``workers`` at once; the driver writes the files.

    Connects to the running Ray of this process, else to the cluster ``RAY_ADDRESS``
    names, else starts a local one of ``workers`` CPUs (no dashboard, no log lines) and
    shuts down what it started on the way out. A task returns its sequence's files as
    bytes (:func:`_ray_sequence`), so the nodes need no shared file system: only the
    driver's machine sees ``out``. A failed task, or Ctrl-C, stops the tasks in flight and
    re-raises at once; the sequences written so far are complete (every file is written
    atomically, the labels file last) and a rerun makes the rest.

    Raises:
        the exception a task raised (its worker's traceback chained), as
        :func:`_run_local` does.
    """
    import ray
    from ray.exceptions import RayTaskError

    started = init_ray(workers)
    try:
        task = ray.remote(num_cpus=1)(_ray_sequence)
        queue = list(reversed(jobs))
        out = {}
        running: list = []
        try:
            while queue or running:
                while queue and len(running) < workers:
                    job = queue.pop()
                    ref = task.remote(job, __version__)
                    out[ref] = job.out
                    running.append(ref)
                done, running = ray.wait(running, num_returns=1)
                for ref in done:
                    try:
                        name, files = ray.get(ref)
                    except RayTaskError as exc:
                        cause = getattr(exc, "cause", None)
                        if isinstance(cause, BaseException):
                            raise cause from exc
                        raise
                    _write_files(out.pop(ref), files)
                    on_done(name)
        except BaseException:
            # Ctrl-C or a failed task: nothing more starts and nothing of the tasks in flight
            # is written. They are stopped: by ray.shutdown below where this call began the
            # Ray session (ending the job stops its tasks), else cancelled, those not yet
            # finished only (ray.cancel racing a task's completion can abort the driver).
            if not started and running:
                _, unfinished = ray.wait(running, num_returns=len(running), timeout=0)
                for ref in unfinished:
                    ray.cancel(ref)
            raise
    finally:
        if started:
            ray.shutdown()
