"""The full sim-to-real results table (``docs/results.md``), rendered from a ``python -m benchmarks.sim_to_real --json``
output (nothing typed by hand).

    python -m benchmarks.results.render_table JSON            # print the table
    python -m benchmarks.results.render_table JSON --write docs/results.md

``--write`` replaces the text between the lines ``<!-- sim_to_real table: begin -->`` and
``<!-- sim_to_real table: end -->`` of the file (atomically; both markers must be there).
The table: group match F1 at T = 2/3 on the windows with a labelled group, leave-one-scene-out,
one line per row of the JSON (mean ± std over its seeds), and its ``+ground`` line (the same
checkpoints read with the ground-plane symmetry) where the JSON has one, and per baseline, then the
published reference, then the JSON's three "Done when" checks as PASS / FAIL / SKIP lines.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from groupdet.fileio import atomic_write_text
from groupdet.loso import learned_rows, markdown_table

BEGIN, END = "<!-- sim_to_real table: begin -->", "<!-- sim_to_real table: end -->"


def short_command(command: str) -> str:
    """The command with its ``--sim`` / ``--sim-dr`` / ``--val`` arguments counted instead of listed (the
    JSON's ``protocol`` lists them) and the output paths of this machine (``--json``,
    ``--runs``) written as ``OUT`` and ``DIR``."""
    words = shlex.split(command)
    out, counts, i = [], {"--sim": 0, "--sim-dr": 0, "--val": 0}, 0
    placeholders = {"--json": "OUT", "--runs": "DIR"}
    while i < len(words):
        if words[i] in counts and i + 1 < len(words):
            counts[words[i]] += 1
            i += 2
            continue
        if words[i] in placeholders and i + 1 < len(words):
            out += [words[i], placeholders[words[i]]]
            i += 2
            continue
        out.append(words[i])
        i += 1
    tail = [f"{n} x {opt} SPEC" for opt, n in counts.items() if n]
    return " ".join(shlex.quote(w) for w in out) + ("" if not tail else " " + " ".join(tail))


def render(report: Mapping[str, Any]) -> str:
    """The markdown block (table, provenance line and checks) of one sim_to_real report."""
    rows = learned_rows([r["name"] for r in report["rows"]], report["summary"])
    rows += [f"baseline:{b['baseline']}" for b in report["baselines"]]
    seeds = report["protocol"]["seeds"]
    select = report["protocol"]["chosen_where"].get("selection", "sim-val")
    head = (
        f"Group match F1 at T = 2/3 on the windows with a labelled group, leave-one-scene-out, "
        f"mean ± std over {len(seeds)} training seed(s) ({', '.join(map(str, seeds))}); "
        f"epochs and grouping rule chosen by `--select {select}`; baselines tuned on the two "
        f"training scenes. From `{short_command(report['command'])}`"
        + (" (--quick: plumbing only, the numbers mean nothing)" if report.get("quick") else "")
        + "."
    )
    lines = [head, "", markdown_table(report["summary"], "with_groups", rows), ""]
    for c in report["checks"]:
        word = {True: "PASS", False: "FAIL", None: "SKIP"}[c["passed"]]
        family = f"[{c['family']}] " if c.get("family") else ""
        lines.append(f"- **{word}** {family}{c['name']}: {c['detail']}")
    return "\n".join(lines)


def replace_block(text: str, block: str, where: str, begin: str = BEGIN, end: str = END) -> str:
    """``text`` with the lines between the markers ``begin`` and ``end`` replaced by ``block``.

    Raises:
        ValueError: the markers are not there once each, in that order (``where`` named).
    """
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        raise ValueError(f"{where}: expected one line {begin!r} followed by one line {end!r}")
    a = text.index(begin) + len(begin)
    b = text.index(end)
    return text[:a] + "\n" + block + "\n" + text[b:]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", help="a benchmarks/sim_to_real.py --json output")
    ap.add_argument(
        "--write", metavar="FILE", help="replace the marked block of FILE (e.g. docs/results.md)"
    )
    args = ap.parse_args(argv)

    try:
        report = json.loads(Path(args.json).read_text())
        block = render(report)
    except (OSError, ValueError, KeyError) as exc:
        print(f"render_table.py: error: {args.json}: {exc}", file=sys.stderr)
        return 2
    if not args.write:
        print(block)
        return 0
    try:
        text = replace_block(Path(args.write).read_text(), block, args.write)
    except (OSError, ValueError) as exc:
        print(f"render_table.py: error: --write {exc}", file=sys.stderr)
        return 2
    atomic_write_text(Path(args.write), text)
    print(f"wrote the table into {args.write}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
