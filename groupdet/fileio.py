"""Writing files so that nothing partial is ever left under the final name.

Every file the project writes (JSON reports, toolkit files, JRDB-Act labels, checkpoints,
ONNX models, pictures) goes through :func:`atomic_path`: the content is written to a
temporary file in the same folder, which is renamed over the final name only when the
writing succeeded, and deleted otherwise. The result has ordinary file permissions
(``0o666`` less the umask), not the private mode of a temporary file.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .errors import GroupdetError

__all__ = ["atomic_path", "atomic_write_text", "require_folder"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path``; on a clean exit it replaces ``path``.

    The folder of ``path`` must exist. On an exception the temporary file is removed and
    the exception propagates; an existing file at ``path`` is left untouched.
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def require_folder(path: str | os.PathLike, what: str = "") -> Path:
    """The folder ``path`` will be written in (``.`` for a bare file name), checked to exist
    before any work is done.

    Raises:
        GroupdetError: ``"<what> <path>: folder <folder> does not exist"``.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        label = f"{what} {path}" if what else str(path)
        raise GroupdetError(f"{label}: folder {folder} does not exist")
    return folder


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
