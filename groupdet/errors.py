"""Errors a user can act on: bad input files, bad specs, bad configuration, bad checkpoints.

Every error groupdet reports to a user is a :class:`GroupdetError`; command-line tools print
``str(error)`` on one line and exit with a non-zero code, library callers catch the base
class. :func:`did_you_mean` is the one "did you mean" hint of the project (simcrowd's
scenario errors use it too).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["GroupdetError", "DataError", "SpecError", "ConfigError", "did_you_mean"]


class GroupdetError(Exception):
    """Base class of the errors groupdet reports to users."""


class DataError(GroupdetError, ValueError):
    """A data file is malformed. The message names the file and, where known, the line,
    frame, entry and field, and what was expected."""


class SpecError(GroupdetError, ValueError):
    """A data or model spec string (``ucy:zara01``, ``baseline:giou``) is not understood."""


class ConfigError(GroupdetError, ValueError):
    """A configuration value is invalid.

    Attributes:
        key: the dotted key path of the offending entry, e.g. ``"DetectorConfig.dim"`` or
            ``"sensor.noise.detector.miss_base"`` (what a scenario file calls it); may be "".
        message: what was wrong and what was expected.
        unknown_key: True when ``key`` names a key that is not allowed (so a file loader
            points at the key, not at its value).

    ``str()`` is ``"<key>: <message>"``.
    """

    def __init__(self, key: str, message: str | None = None, unknown_key: bool = False):
        if message is None:  # ConfigError("whole message")
            key, message = "", key
        self.key, self.message, self.unknown_key = key, message, unknown_key
        super().__init__(f"{key}: {message}" if key else message)

    def within(self, where: str) -> ConfigError:
        """The same error with ``where`` prefixed to its key path."""
        key = f"{where}.{self.key}" if where and self.key else (where or self.key)
        return ConfigError(key, self.message, self.unknown_key)


def did_you_mean(word: object, choices: Iterable[str], listing: str = "expected one of") -> str:
    """A hint for a misspelt ``word``: ``"did you mean 'x'?"`` for a close match, else
    ``"<listing> 'a', 'b', ..."`` (or ``"none is defined"`` when there are no choices)."""
    choices = sorted(str(c) for c in choices)
    close = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.6)
    if close:
        return f"did you mean '{close[0]}'?"
    if not choices:
        return "none is defined"
    return f"{listing} " + ", ".join(f"'{c}'" for c in choices)
