"""The ``simcrowd`` command line.

Each sub-command lives in ``simcrowd.commands.<name>`` with ``add_arguments(parser)`` and
``run(args) -> int``; modules are imported only when their command runs. A command parses
its arguments, calls the library and prints; a :class:`~simcrowd.errors.SimcrowdError`
(or an invalid configuration value, :class:`groupdet.errors.ConfigError`) it raises is
printed on one line and exits with code 2.
"""

from __future__ import annotations

import sys

from groupdet.commandline import PATH_ERRORS, dispatch
from groupdet.errors import ConfigError, GroupdetError

from . import __version__
from .errors import SimcrowdError

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": (
        "simcrowd.commands.run",
        "simulate a scenario and write world states and an ETH/UCY export",
    ),
    "render": (
        "simcrowd.commands.render",
        "draw a scenario or a run top-down (or the camera view) to GIF/PNG",
    ),
    "validate": ("simcrowd.commands.validate", "check a scenario file"),
    "generate": (
        "simcrowd.commands.generate",
        "generate JRDB-Act-format datasets from scenarios and seeds",
    ),
    "demo": ("simcrowd.commands.demo", "simulate, sense, detect groups and score, in one command"),
    "check": (
        "simcrowd.commands.check",
        "run scenario checks (situations with pass criteria) on group detectors",
    ),
    "stress": (
        "simcrowd.commands.stress",
        "degradation curves of group detectors over a stress plan's axes",
    ),
    "calibrate": (
        "simcrowd.commands.calibrate",
        "fit the scenarios' group spacing to the groups of real tracks",
    ),
    "nav-eval": (
        "simcrowd.commands.nav_eval",
        "evaluate navigation policies on simcrowd/GroupNav-v0 episodes",
    ),
    "nav-train": (
        "simcrowd.commands.nav_train",
        "train the learned navigation policy from a recipe (behaviour cloning, then PPO)",
    ),
}


#: One line for ``simcrowd --help``.
DESCRIPTION = "simcrowd: crowds with social groups, what a robot's sensors see of them, and tests of group detectors"

#: Errors of the user's input or environment (not bugs): one line and exit code 2.
USER_ERRORS = (SimcrowdError, ConfigError, GroupdetError, *PATH_ERRORS)


def _error_code(exc: BaseException) -> int | None:
    return 2 if isinstance(exc, USER_ERRORS) else None


def main(argv: list[str] | None = None) -> int:
    return dispatch("simcrowd", DESCRIPTION, __version__, COMMANDS, argv, _error_code)


if __name__ == "__main__":  # pragma: no cover
    # Run the imported module's main, so that ``python -m simcrowd.cli`` catches the same
    # error classes the library raises (not a second copy in ``__main__``).
    from simcrowd.cli import main as _main

    sys.exit(_main())
