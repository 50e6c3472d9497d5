"""``simcrowd validate SCENARIO...``: check scenario files, their ``sensor:`` sections included.

Every file is checked and reported, one line each: ``FILE: ok (...)`` or the file's first
error ``FILE:LINE: KEY.PATH: message`` (then, for several files, how many are invalid); the exit
code is 2 if any file is invalid.
"""

from __future__ import annotations

import sys


def add_arguments(parser) -> None:
    parser.add_argument(
        "scenario", nargs="+", help="scenario YAML file(s) or shipped scenario name(s)"
    )


def _count(n: int, what: str) -> str:
    return f"{n} {what}" if n == 1 else f"{n} {what}s"


def run(args) -> int:
    from ..errors import SimcrowdError
    from ..scenario import open_scenario

    bad = 0
    for path in args.scenario:
        try:
            sc = open_scenario(path)
        except SimcrowdError as exc:
            print(f"simcrowd validate: error: {exc}", file=sys.stderr)
            bad += 1
            continue
        camera = type(sc.sensor.camera).__name__.removesuffix("Camera").lower()
        print(
            f"{path}: ok ({sc.name}: {sc.duration:g} s, {_count(len(sc.sources), 'source')}, "
            f"{_count(len(sc.formations), 'standing group')}, {_count(len(sc.queues), 'queue')}"
            f"{', robot' if sc.robot else ''}; sensor: {camera} camera, {sc.sensor.noise.name} noise)"
        )
    if bad:
        if len(args.scenario) > 1:
            print(
                f"simcrowd validate: {bad} of {len(args.scenario)} files invalid", file=sys.stderr
            )
        return 2
    return 0
