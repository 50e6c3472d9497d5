"""The ``groupdet`` command line.

Each sub-command lives in its own module ``groupdet.commands.<name>`` with two functions,
``add_arguments(parser)`` and ``run(args) -> int``; modules are imported only when their
command runs (the dispatcher is :mod:`groupdet.commandline`, shared with ``simcrowd``).
"""

from __future__ import annotations

import sys

from . import __version__
from .commandline import dispatch
from .errors import GroupdetError

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "eval": ("groupdet.commands.eval", "detect groups on a dataset and score them"),
    "jrdb-eval": ("groupdet.commands.jrdb_eval", "score JRDB-Act toolkit files (gt_group.txt, det_group.txt)"),
    "train": ("groupdet.commands.train", "train the detector"),
    "info": ("groupdet.commands.info", "print a model's configuration and parameter count"),
    "export": ("groupdet.commands.export", "export a model to ONNX"),
}


def _error_code(exc: BaseException) -> int | None:
    user_errors = (GroupdetError, FileNotFoundError, IsADirectoryError, PermissionError)
    return 1 if isinstance(exc, user_errors) else None


def main(argv: list[str] | None = None) -> int:
    return dispatch("groupdet", __doc__.splitlines()[0], __version__, COMMANDS, argv, _error_code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
