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
from collections.abc import Callable, Iterator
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
    the exception propagates; an existing file at ``path`` is left untouched. A temporary
    file that cannot be made raises the :class:`OSError` with ``path`` as its file name
    (not the temporary one's).
    """
    path = Path(path)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _label(path: Path, what: str) -> str:
    return f"{what} {path}" if what else str(path)


def _existing_above(path: Path) -> Path:
    """The nearest existing path at or above ``path`` (``.`` for a relative path none of
    whose parts exist)."""
    up = path
    while not up.exists() and up != up.parent:
        if not str(up.parent) or up.parent == Path("."):
            return Path(".")
        up = up.parent
    return up


def _check_writable(folder: Path, label: str) -> None:
    """Make and remove an empty file in ``folder``: the one test of writability that a
    read-only mount, permissions, ACLs and quotas all answer (``os.access`` does not know
    about read-only file systems and root ignores permissions)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".write-check.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise GroupdetError(
            f"{label}: folder {folder} is not writable ({exc.strerror or exc})"
        ) from None
    os.close(fd)
    os.unlink(name)


def require_folder(path: str | os.PathLike, what: str = "") -> Path:
    """The folder ``path`` will be written in (``.`` for a bare file name), checked to exist
    before any work is done.

    Raises:
        GroupdetError: ``"<what> <path>: folder <folder> does not exist"``, or, where a
            file stands at or above the folder, ``"<what> <path>: <file> is a file, not a
            folder"``.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        label = _label(path, what)
        up = _existing_above(folder)
        if up.exists() and not up.is_dir():
            raise GroupdetError(f"{label}: {up} is a file, not a folder")
        raise GroupdetError(f"{label}: folder {folder} does not exist")
    return folder


def check_output_file(path: str | os.PathLike, what: str = "") -> Path:
    """Check, before any work, that a file can be written at ``path`` (``what``, the flag
    that named it, starts every message): it is not a folder, its folder exists (no file
    stands at or above it) and a file can be made in that folder (one is made and removed:
    a read-only file system fails here, not after the work).

    Raises:
        GroupdetError: ``"<what> <path>: ..."`` saying what is in the way.
    """
    path = Path(path)
    label = _label(path, what)
    if path.is_dir():
        raise GroupdetError(f"{label}: is a folder, expected a file name")
    folder = require_folder(path, what)
    _check_writable(folder, label)
    return path


def check_output_folder(
    path: str | os.PathLike,
    what: str = "",
    *,
    ours: Callable[[Path], bool] | None = None,
    force: bool = False,
    force_flag: str = "--force",
) -> Path:
    """Check, before any work, that ``path`` is a folder or can be made one (``what``, the
    flag that named it, starts every message): it is not a file, no file stands above it,
    and a file can be made in it or, when it does not exist yet, in the nearest existing
    folder above it (one is made and removed).

    Args:
        ours: where given, an existing non-empty folder must be one the command wrote
            (``ours(path)`` true), unless ``force``; None: any folder is written into.
        force: write into a non-empty folder that ``ours`` does not recognise.
        force_flag: the flag that sets ``force``, named in the message.

    Raises:
        GroupdetError: ``"<what> <path>: ..."`` saying what is in the way.
    """
    path = Path(path)
    label = _label(path, what)
    if path.exists() and not path.is_dir():
        raise GroupdetError(f"{label}: exists and is not a folder")
    up = _existing_above(path)
    if up.exists() and not up.is_dir():
        raise GroupdetError(f"{label}: {up} is a file, not a folder")
    if ours is not None and not force and path.is_dir() and any(path.iterdir()) and not ours(path):
        raise GroupdetError(
            f"{label}: exists, is not empty and holds no earlier output of this command; "
            f"choose another folder, or give {force_flag} to write into it"
        )
    _check_writable(up, label)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
