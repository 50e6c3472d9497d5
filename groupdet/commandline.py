"""The sub-command dispatcher shared by the ``groupdet`` and ``simcrowd`` command lines.

Each sub-command lives in its own module with two functions, ``add_arguments(parser)`` and
``run(args) -> int``. Modules are imported only when their command runs, so ``--help``
stays fast. A user error is printed as one line ``PROG COMMAND: error: MESSAGE`` (no
traceback) and turned into the exit code the caller's ``error_code`` gives.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Callable, Mapping, Sequence

__all__ = ["dispatch", "PATH_ERRORS"]

#: Errors about the user's files and folders (a missing input, an output path in the way):
#: input errors like any other, reported on one line by both command lines.
PATH_ERRORS = (
    FileNotFoundError,
    FileExistsError,
    IsADirectoryError,
    NotADirectoryError,
    PermissionError,
)


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help that shows an option's default when it has one worth saying (not None, not a
    switch's False, not already in the help text)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            default is None
            or default is False
            or default is argparse.SUPPRESS
            or "%(default)" in text
            or "default" in text
            or action.option_strings == []
            and action.nargs in ("+", "*")
        ):
            return text
        return f"{text} (default: %(default)s)" if text else "(default: %(default)s)"


def dispatch(
    prog: str,
    description: str,
    version: str,
    commands: Mapping[str, tuple[str, str]],
    argv: Sequence[str] | None,
    error_code: Callable[[BaseException], int | None],
) -> int:
    """Parse ``argv``, run the chosen sub-command and return its exit code.

    Args:
        prog: program name, e.g. ``"groupdet"``.
        description: one line for ``--help``.
        version: printed by ``--version``.
        commands: sub-command name -> (module path, one-line help).
        argv: arguments without the program name (default ``sys.argv[1:]``).
        error_code: maps an exception raised by a command to its exit code, or returns
            None for exceptions that are bugs (re-raised with their traceback).
    """
    try:  # a Ctrl-C while the command's modules load, before it runs
        argv = sys.argv[1:] if argv is None else list(argv)
        parser = argparse.ArgumentParser(prog=prog, description=description)
        parser.add_argument("--version", action="version", version=f"{prog} {version}")
        parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
        sub = parser.add_subparsers(dest="command", metavar="COMMAND")
        chosen = next((a for a in argv if not a.startswith("-")), None)
        module = None
        for name, (modname, help_) in commands.items():
            p = sub.add_parser(
                name, help=help_, description=help_, formatter_class=_DefaultsFormatter
            )
            if name == chosen:
                module = importlib.import_module(modname)
                module.add_arguments(p)
        args = parser.parse_args(argv)
        if module is None:
            parser.print_help()
            return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s")
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print(f"{prog} {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``groupdet eval ... | head``): not an error of ours.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:
        code = error_code(exc)
        if code is None:
            raise
        print(f"{prog} {args.command}: error: {exc}", file=sys.stderr)
        return code
