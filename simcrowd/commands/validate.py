"""``simcrowd validate SCENARIO``: check a scenario file, its ``sensor:`` section included
(exit code 2 with the first error: ``FILE:LINE: KEY.PATH: message``)."""

from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("scenario", nargs="+", help="scenario YAML file(s) or shipped scenario name(s)")


def run(args) -> int:
    from ..scenario import open_scenario

    for path in args.scenario:
        sc = open_scenario(path)
        camera = type(sc.sensor.camera).__name__.removesuffix("Camera").lower()
        print(f"{path}: ok ({sc.name}: {sc.duration:g} s, {len(sc.sources)} sources, "
              f"{len(sc.formations)} standing groups, {len(sc.queues)} queues{', robot' if sc.robot else ''}; "
              f"sensor: {camera} camera, {sc.sensor.noise.name} noise)")
    return 0
