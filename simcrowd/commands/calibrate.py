"""``simcrowd calibrate SCENARIO... --real SPEC [--real SPEC ...] --seeds S``: fit the group spacing.

Measures the median distance between members of a group on the real windows (a
``groupdet`` data spec with group labels and metric windows, as the simulated side is in
meters: ``ucy:zara02``, ``biwi:DIR``, ``windows:DIR`` of world windows) and
finds the factor on every scenario's ``group_spacing`` that gives the simulated windows of
the scenarios at those seeds the same median (:mod:`simcrowd.datasets.calibrate`). Prints each step
and the fitted scale, to pass to ``simcrowd run`` / ``simcrowd generate``
``--group-spacing-scale``; ``--json OUT`` also writes the fit. Every argument and the
output path are checked before anything is loaded or simulated; a bad one exits with 2.
"""

from __future__ import annotations

import argparse
import json

from ..errors import SimcrowdError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenarios",
        nargs="+",
        metavar="SCENARIO",
        help="scenario YAML files or shipped scenario names",
    )
    parser.add_argument(
        "--real",
        action="append",
        required=True,
        metavar="SPEC",
        help="real data with group labels, in meters (groupdet data spec, repeatable; pooled)",
    )
    parser.add_argument(
        "--seeds",
        default="0",
        help="world seeds simulated at each step, e.g. 100 or 100-101 (default 0)",
    )
    parser.add_argument(
        "--steps", type=int, default=4, help="at most this many simulated steps (default 4)"
    )
    parser.add_argument(
        "--tolerance",
        type=float,
        default=0.01,
        help="stop within this many meters of the target (default 0.01)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="seconds simulated per run (default: the scenario's)",
    )
    parser.add_argument("--json", default=None, metavar="OUT", help="also write the fit here")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from groupdet.datasets.spec import load_samples, parse_data_spec
    from groupdet.fileio import atomic_write_text, check_output_file

    from ..datasets.calibrate import fit_group_spacing, member_distances
    from ..datasets.generate import parse_seeds
    from ..scenario import open_scenario

    if args.steps < 1:
        raise SimcrowdError(f"--steps: expected at least 1, got {args.steps}")
    if not args.tolerance > 0:
        raise SimcrowdError(f"--tolerance: expected meters > 0, got {args.tolerance}")
    if args.duration is not None and not args.duration > 0:
        raise SimcrowdError(f"--duration: expected seconds > 0, got {args.duration}")
    seeds = parse_seeds(args.seeds)
    for spec in args.real:
        parse_data_spec(spec)
    out = check_output_file(args.json, "--json") if args.json else None
    scenarios = [open_scenario(s) for s in args.scenarios]

    parts = []
    for spec in args.real:
        windows = [s.window for s in load_samples(spec)]
        units = sorted({w.units for w in windows} - {"meters"})
        if units:
            raise SimcrowdError(
                f"--real {spec}: windows in {', '.join(units)}; the simulated spacing is measured "
                "in meters, so give metric data (ucy:SCENE, biwi:DIR in world mode, world windows)"
            )
        d = member_distances(windows)
        print(
            f"real {spec}: {d.size} group pairs, median {np.median(d) if d.size else float('nan'):.3f} m"
        )
        parts.append(d)
    real = np.concatenate(parts)
    if real.size == 0:
        raise SimcrowdError(
            f"--real {' '.join(args.real)}: no pair of people with the same group label"
        )
    target = float(np.median(real))
    print(f"target: median member distance {target:.3f} m over {real.size} pairs")

    def step(scale: float, median: float, pairs: int) -> None:
        print(f"  scale {scale:.4f}: simulated median {median:.3f} m ({pairs} pairs)", flush=True)

    fit = fit_group_spacing(
        target,
        scenarios,
        seeds,
        steps=args.steps,
        tolerance=args.tolerance,
        duration=args.duration,
        on_step=step,
    )
    print(
        f"group spacing scale {fit.scale:.4f} (simulated median {fit.median:.3f} m, target {target:.3f} m)"
    )
    if out is not None:
        doc = {
            "real": list(args.real),
            "real_pairs": int(real.size),
            "scenarios": [s.name for s in scenarios],
            "seeds": seeds,
            "duration": args.duration,
            **fit.to_dict(),
        }
        atomic_write_text(out, json.dumps(doc, indent=2) + "\n")
    return 0
