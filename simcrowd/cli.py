"""The ``simcrowd`` command line.

Each sub-command lives in ``simcrowd.commands.<name>`` with ``add_arguments(parser)`` and
``run(args) -> int``; modules are imported only when their command runs.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from . import __version__

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("simcrowd.commands.run", "simulate a scenario and write world states and an ETH/UCY export"),
    "render": ("simcrowd.commands.render", "draw a scenario or a run top-down (or the camera view) to GIF/PNG"),
    "validate": ("simcrowd.commands.validate", "check a scenario file"),
    "generate": ("simcrowd.commands.generate", "generate JRDB-Act-format datasets from scenarios and seeds"),
    "demo": ("simcrowd.commands.demo", "simulate, sense, detect groups and score, in one command"),
}


class UserError(Exception):
    """An error a user can act on; printed on one line, exit code ``code``."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="simcrowd", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"simcrowd {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = next((a for a in argv if not a.startswith("-")), None)
    module = None
    for name, (modname, help_) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == chosen:
            module = importlib.import_module(modname)
            module.add_arguments(p)
    args = parser.parse_args(argv)
    if module is None:
        parser.print_help()
        return 2
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s")
    try:
        return int(module.run(args) or 0)
    except UserError as exc:
        print(f"simcrowd {args.command}: error: {exc}", file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        print(f"simcrowd {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    # Run the imported module's main, so that ``python -m simcrowd.cli`` raises and catches
    # the same UserError class the commands import (not a second copy in ``__main__``).
    from simcrowd.cli import main as _main

    sys.exit(_main())
