"""Errors a user can act on: bad input files, bad specs, bad checkpoints.

Command-line tools print ``str(error)`` on one line and exit with a non-zero code; library
callers catch :class:`GroupdetError`.
"""

from __future__ import annotations

__all__ = ["GroupdetError", "DataError", "SpecError"]


class GroupdetError(Exception):
    """Base class of the errors groupdet reports to users."""


class DataError(GroupdetError, ValueError):
    """A data file is malformed. The message names the file and, where known, the line,
    frame, entry and field, and what was expected."""


class SpecError(GroupdetError, ValueError):
    """A data or model spec string (``ucy:zara01``, ``baseline:giou``) is not understood."""
