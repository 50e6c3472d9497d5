"""What the benchmarks share about their output files."""

from __future__ import annotations

import sys


def json_path_ok(path: str | None) -> bool:
    """True when ``--json`` was not given or names a file that can be written (its folder
    exists and is writable: :func:`groupdet.fileio.check_output_file`); otherwise the reason
    goes to standard error as ``error: ...`` and the answer is False, so that a benchmark
    exits 2 before any work."""
    if not path:
        return True
    from groupdet.errors import GroupdetError
    from groupdet.fileio import check_output_file

    try:
        check_output_file(path, "--json")
    except GroupdetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return False
    return True
