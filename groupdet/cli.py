"""The ``groupdet`` command line.

Each sub-command lives in its own module ``groupdet.commands.<name>`` with two functions,
``add_arguments(parser)`` and ``run(args) -> int``; modules are imported only when their
command runs, so ``groupdet --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from . import __version__
from .errors import GroupdetError
from .tracks import WindowError

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "eval": ("groupdet.commands.eval", "detect groups on a dataset and score them"),
    "jrdb-eval": ("groupdet.commands.jrdb_eval", "score JRDB-Act toolkit files (gt_group.txt, det_group.txt)"),
    "train": ("groupdet.commands.train", "train the detector"),
    "info": ("groupdet.commands.info", "print a model's configuration and parameter count"),
    "export": ("groupdet.commands.export", "export a model to ONNX"),
}


def build_parser(argv: list[str]) -> tuple[argparse.ArgumentParser, object | None]:
    parser = argparse.ArgumentParser(prog="groupdet", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"groupdet {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = next((a for a in argv if not a.startswith("-")), None)
    module = None
    for name, (modname, help_) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == chosen:
            module = importlib.import_module(modname)
            module.add_arguments(p)
    return parser, module


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser, module = build_parser(argv)
    args = parser.parse_args(argv)
    if module is None:
        parser.print_help()
        return 2
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s")
    try:
        return int(module.run(args) or 0)
    except (GroupdetError, WindowError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"groupdet {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"groupdet {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
