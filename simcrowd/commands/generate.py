"""``simcrowd generate``: JRDB-Act-format datasets from scenarios and seeds (see :mod:`simcrowd.datasets.generate`)."""

from __future__ import annotations

import argparse
import sys

from ..sensors.config import PRESETS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenarios",
        nargs="+",
        metavar="SCENARIO",
        help="scenario YAML files or shipped scenario names (campus, ...)",
    )
    parser.add_argument("--seeds", default="0", help="seeds, e.g. 0-99 or 0,3,10-12 (default 0)")
    parser.add_argument(
        "--out",
        required=True,
        help="output folder (JRDB-Act layout, columns or MOT files, manifest.json)",
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    parser.add_argument(
        "--noise",
        choices=sorted(PRESETS),
        default=None,
        help="detector/tracker noise preset (default: the scenario's sensor.noise, else clean)",
    )
    parser.add_argument(
        "--formats",
        default="jrdb-keyframes,columns",
        help="comma-separated: jrdb-keyframes (JRDB JSON of the key frames), jrdb (of every frame: 8x the bytes), "
        "columns (every frame, compact, read by groupdet), mot, windows (default jrdb-keyframes,columns)",
    )
    parser.add_argument(
        "--windows",
        choices=("world", "camera", "both"),
        default=None,
        help="with --formats windows (refused without it): world (ETH/UCY-protocol windows in meters, OUT/windows/world/), "
        "camera (JRDB-protocol windows on the noisy tracks, OUT/windows/camera/) or both (default world)",
    )
    parser.add_argument(
        "--randomize",
        nargs="?",
        type=float,
        const=1.0,
        default=None,
        metavar="STRENGTH",
        help="domain randomisation of every sequence's scenario, strength in [0, 1] (1 without a value; "
        "docs/training-data.md)",
    )
    parser.add_argument(
        "--group-spacing-scale",
        type=float,
        default=1.0,
        metavar="X",
        help="multiply every scenario's group_spacing by X (simcrowd calibrate fits it; default 1)",
    )
    parser.add_argument(
        "--duration", type=float, default=None, help="seconds to simulate (default: the scenario's)"
    )
    parser.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local processes (default) or a Ray cluster (pip install -e .[ray])",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from groupdet.fileio import check_output_folder
    from groupdet.workers import Interrupted

    from ..datasets.generate import generate, parse_seeds
    from ..errors import GenerateError

    if args.duration is not None and not args.duration > 0:
        raise GenerateError(f"--duration: expected seconds > 0, got {args.duration}")
    check_output_folder(args.out, "--out")
    try:
        result = generate(
            args.scenarios,
            parse_seeds(args.seeds),
            args.out,
            workers=args.workers,
            noise=args.noise,
            formats=tuple(f.strip() for f in args.formats.split(",") if f.strip()),
            duration=args.duration,
            backend=args.backend,
            progress=not args.no_progress,
            windows=args.windows,
            randomize=args.randomize,
            group_spacing_scale=args.group_spacing_scale,
        )
    except Interrupted as stop:
        print(
            f"simcrowd generate: stopped after {stop.finished} of the {stop.total} sequences to "
            f"make, kept in {args.out}; run the same command again to make the rest",
            file=sys.stderr,
        )
        raise
    print(
        f"{len(result['made'])} sequences written, {len(result['skipped'])} already there; manifest {result['manifest']}"
    )
    return 0
