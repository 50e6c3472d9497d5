"""Worker processes that end with the command that started them.

Ctrl-C reaches a command's worker processes (they share its terminal's process group), but
``kill`` or ``kill -9`` of the command does not: its pool's workers would go on with their
jobs, writing into the folders a rerun of the command then shares with them. A pool built
with ``initializer=exit_with_parent, initargs=(os.getpid(),)`` does not outlive its
command: each worker watches its parent process and the command, and exits when either has
gone. (With the ``forkserver`` start method the parent is the fork server, which may
outlive the command, so the command is watched by its pid.) Files written atomically
(``groupdet.fileio``) are then either complete or absent.
"""

from __future__ import annotations

import os
import threading
import time

__all__ = ["exit_with_parent", "process_alive"]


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
