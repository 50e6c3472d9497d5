"""The ``groupdet`` command line.

Each sub-command lives in its own module ``groupdet.commands.<name>`` with two functions,
``add_arguments(parser)`` and ``run(args) -> int``; modules are imported only when their
command runs (the dispatcher is :mod:`groupdet.commandline`, shared with ``simcrowd``).
"""

from __future__ import annotations

import sys

from . import __version__
from .commandline import PATH_ERRORS, dispatch
from .errors import GroupdetError

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "eval": ("groupdet.commands.eval", "detect groups on a dataset and score them"),
    "jrdb-eval": (
        "groupdet.commands.jrdb_eval",
        "score JRDB-Act toolkit files (gt_group.txt, det_group.txt)",
    ),
    "train": ("groupdet.commands.train", "train the detector as a recipe says"),
    "tune": (
        "groupdet.commands.tune",
        "copy a checkpoint with other inference settings (k rule, symmetry, linkage cut)",
    ),
    "info": ("groupdet.commands.info", "print a model's recipe, parameter count and provenance"),
    "export": ("groupdet.commands.export", "export a model to ONNX"),
}


#: One line for ``groupdet --help``.
DESCRIPTION = "groupdet: trajectory-based social group detection (train, tune, evaluate, export)"

#: Errors of the user's input or environment (not bugs): one line and exit code 2, as for
#: argparse's own usage errors and as ``simcrowd`` does.
USER_ERRORS = (GroupdetError, *PATH_ERRORS)


def _error_code(exc: BaseException) -> int | None:
    return 2 if isinstance(exc, USER_ERRORS) else None


def main(argv: list[str] | None = None) -> int:
    return dispatch("groupdet", DESCRIPTION, __version__, COMMANDS, argv, _error_code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
