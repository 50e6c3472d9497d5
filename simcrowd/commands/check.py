"""``simcrowd check SUITE [--model M ...] [--check NAME ...]``: run scenario checks.

``SUITE`` is a check-suite file or a shipped suite's name (``default``:
``simcrowd/scenarios/checks/default.yaml``; the format is :mod:`simcrowd.robustness.checks`). Every check (or
only those ``--check`` names) is simulated once and run for every ``--model`` (default
``pretrained``; any model spec of :mod:`groupdet.registry`, ``MODULE:CLASS`` included).
Prints a table (check, model, measured value, criterion, PASS/FAIL, what was measured) and
exits with 1 if any criterion fails, 0 if all hold. The suite, the check names and the
model specs are all checked before anything is simulated; a bad one exits with 2.
"""

from __future__ import annotations

import argparse
import math

from ..errors import SimcrowdError

DEFAULT_MODEL = "pretrained"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "suite", help="check suite YAML file or shipped suite name (default, extended)"
    )
    parser.add_argument(
        "--model",
        action="append",
        default=None,
        metavar="MODEL",
        help=f"model spec, repeatable (default {DEFAULT_MODEL}): pretrained, a checkpoint, "
        "baseline:NAME[?KEY=VALUE&...] or MODULE:CLASS[?KEY=VALUE&...]",
    )
    parser.add_argument(
        "--check",
        action="append",
        default=None,
        metavar="NAME",
        help="run only this check (repeatable)",
    )


def _value(v: float, kind: str) -> str:
    if math.isnan(v):
        return "-"
    if kind == "relabel":
        return "never" if math.isinf(v) else f"{v:.2f} s"
    return f"{v:.3f}"


def run(args: argparse.Namespace) -> int:
    from groupdet.errors import GroupdetError
    from groupdet.registry import load_grouper

    from ..robustness.checks import load_suite, run_suite

    suite = load_suite(args.suite)
    checks = suite.select(args.check) if args.check else list(suite.checks)
    specs = args.model or [DEFAULT_MODEL]
    if len(set(specs)) != len(specs):
        raise SimcrowdError(
            f"--model: {next(s for s in specs if specs.count(s) > 1)!r} given twice"
        )
    models = {}
    for spec in specs:
        try:
            models[spec] = load_grouper(spec)
        except (GroupdetError, FileNotFoundError, ImportError) as exc:
            raise SimcrowdError(f"--model {spec}: {exc}") from None

    kinds = {c.name: c.criterion.kind for c in checks}
    rows = [
        (
            r.check,
            r.model,
            _value(r.value, kinds[r.check]),
            r.criterion,
            "PASS" if r.passed else "FAIL",
            r.message,
        )
        for r in run_suite(checks, models)
    ]
    head = ("check", "model", "value", "criterion", "result", "measured")
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head[:-1])]
    print("  ".join(h.ljust(w) for h, w in zip(head, widths)) + "  " + head[-1])
    for row in rows:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  " + row[-1])
    failed = sum(row[4] == "FAIL" for row in rows)
    print(
        f"\n{len(rows) - failed} of {len(rows)} passed ({len(checks)} checks x {len(models)} models, suite {suite.path})"
    )
    return 1 if failed else 0
