"""``simcrowd validate SCENARIO``: check a scenario file (exit code 2 with the first error)."""

from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("scenario", nargs="+", help="scenario YAML file(s)")


def run(args) -> int:
    from .run import load_or_fail

    for path in args.scenario:
        sc = load_or_fail(path)
        print(f"{path}: ok ({sc.name}: {sc.duration:g} s, {len(sc.sources)} sources, "
              f"{len(sc.formations)} standing groups, {len(sc.queues)} queues{', robot' if sc.robot else ''})")
    return 0
