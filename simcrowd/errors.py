"""Errors a user can act on: bad scenario files, unknown scenario names, bad generation
input, bad run folders, bad command-line arguments.

Every error simcrowd reports to a user is a :class:`SimcrowdError`; the ``simcrowd``
command line prints ``str(error)`` on one line and exits with code 2, library callers
catch the base class. Invalid configuration values (a scenario's ``sensor:`` section, a
noise preset) raise :class:`groupdet.errors.ConfigError`, the project's one configuration
error; the scenario loader turns those into a :class:`ScenarioError` with the file's line.
"""

from __future__ import annotations

__all__ = [
    "SimcrowdError",
    "ScenarioError",
    "ScenarioNotFoundError",
    "GenerateError",
    "RunFolderError",
]


class SimcrowdError(Exception):
    """Base class of the errors simcrowd reports to users (one-line ``str()``)."""


class ScenarioError(SimcrowdError, ValueError):
    """A scenario file is invalid. ``str()`` is one line: ``FILE:LINE: PATH: message``.

    Attributes:
        file: the file name as given; line: 1-based line, or None; path: the dotted key
            path (``sources[0].rate``), may be ""; message: what was wrong and expected.
    """

    def __init__(self, file: str, line: int | None, path: str, message: str):
        self.file, self.line, self.path, self.message = file, line, path, message
        where = f"{file}:{line}" if line is not None else file
        super().__init__(f"{where}: {path}: {message}" if path else f"{where}: {message}")


class ScenarioNotFoundError(SimcrowdError, FileNotFoundError):
    """Neither a scenario file nor the name of a shipped scenario; ``str()`` is one line
    that lists the shipped ones. ``filename`` is the name as given."""

    def __init__(self, message: str, filename: str):
        super().__init__(message)
        self.filename = filename

    def __str__(self) -> str:
        return self.args[0]


class GenerateError(SimcrowdError, ValueError):
    """Bad generation input (a seed range, a scenario, an output folder); one-line message."""


class RunFolderError(SimcrowdError, ValueError):
    """A run folder (``simcrowd run``'s output) is missing a file or holds a malformed one;
    the message names the file and, where known, the line."""
