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
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import GroupdetError

__all__ = [
    "atomic_path",
    "atomic_write_text",
    "require_folder",
    "check_output_file",
    "check_output_folder",
]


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
        if folder.exists():
            raise GroupdetError(f"{label}: {folder} is a file, not a folder")
        raise GroupdetError(f"{label}: folder {folder} does not exist")
    return folder


def check_output_file(path: str | os.PathLike, what: str = "") -> Path:
    """Check, before any work, that a file can be written at ``path``: it is not a folder and
    its folder exists.

    Raises:
        GroupdetError: ``"<what> <path>: ..."`` saying what is in the way.
    """
    path = Path(path)
    label = f"{what} {path}" if what else str(path)
    if path.is_dir():
        raise GroupdetError(f"{label}: is a folder, expected a file name")
    require_folder(path, what)
    return path


def check_output_folder(path: str | os.PathLike, what: str = "") -> Path:
    """Check, before any work, that ``path`` is a folder or can be made one: it is not a file,
    and the nearest existing folder above it is a folder (not a file) that can be written.

    Raises:
        GroupdetError: ``"<what> <path>: ..."`` saying what is in the way.
    """
    path = Path(path)
    label = f"{what} {path}" if what else str(path)
    if path.exists() and not path.is_dir():
        raise GroupdetError(f"{label}: exists and is not a folder")
    up = path
    while not up.exists() and up != up.parent:
        up = up.parent
    if up.exists() and not up.is_dir():
        raise GroupdetError(f"{label}: {up} is a file, not a folder")
    if up.exists() and not os.access(up, os.W_OK):
        raise GroupdetError(f"{label}: folder {up} is not writable")
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
