"""Which label-free spacing statistic follows the distance between group members?
(groupdet.spacing; log E29)

    python -m benchmarks.spacing_statistics SIM_DIR [SIM_DIR ...] [--speeds 0.1,0.2,...] [--json OUT]

For every simulated sequence given (an ETH/UCY-format folder written by ``simcrowd run``,
world mode), the median member distance (``simcrowd.datasets.calibrate.member_distances``: same-group
pairs, labels known in simulation) and each label-free statistic of ``groupdet.spacing``:
the nearest-neighbour median and the co-moving nearest-neighbour median at each speed
difference of ``--speeds`` (m/s). A statistic that a scene's density does not sway keeps one
ratio to the member distance across sequences of different density and spacing: the table
gives, per statistic, the spread (std) of ``log(statistic / member distance)`` over the
sequences, the smaller the better. Only simulated data is read: the choice of
``groupdet.spacing.CO_MOVING_SPEED`` is made here, never on a real scene.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from groupdet.datasets.spec import load_samples
from groupdet.errors import GroupdetError
from groupdet.fileio import atomic_write_text, check_output_file
from groupdet.spacing import co_moving_distances, nearest_distances
from simcrowd.datasets.calibrate import member_distances


def _speeds(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if not values or any(not (v > 0 and np.isfinite(v)) for v in values):
        raise argparse.ArgumentTypeError(
            f"expected positive speeds in m/s separated by commas, got {text!r}"
        )
    return values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "sims",
        nargs="+",
        metavar="SIM_DIR",
        help="simulated sequences (simcrowd run --out folders)",
    )
    parser.add_argument(
        "--speeds",
        type=_speeds,
        default=[0.1, 0.2, 0.3, 0.5, 0.8],
        help="co-moving speed differences, m/s",
    )
    parser.add_argument(
        "--json", metavar="OUT", help="write the per-sequence figures and the spreads as JSON"
    )
    args = parser.parse_args(argv)
    for d in args.sims:
        if not (Path(d) / "obsmat.txt").is_file():
            parser.error(f"{d}: no obsmat.txt (expected a simcrowd run folder)")
    if args.json:
        try:
            check_output_file(Path(args.json), "--json")
        except GroupdetError as exc:
            parser.error(str(exc))
    names = ["nearest"] + [f"co-moving@{v:g}" for v in args.speeds]
    rows = []
    for d in args.sims:
        windows = [s.window for s in load_samples(f"biwi:{d}", key_every=3)]
        member = float(np.median(member_distances(windows)))
        stats = {"nearest": float(np.median(nearest_distances(windows)))}
        for v in args.speeds:
            c = co_moving_distances(windows, v)
            stats[f"co-moving@{v:g}"] = float(np.median(c)) if c.size else float("nan")
        rows.append({"sequence": str(d), "member_m": member, **stats})
        print(
            f"{d}: member {member:.3f} m, " + ", ".join(f"{k} {stats[k]:.3f}" for k in names),
            file=sys.stderr,
        )
    spread = {k: float(np.std([np.log(r[k] / r["member_m"]) for r in rows], ddof=1)) for k in names}
    print("\n| statistic | std of log(statistic / member distance) | median ratio |\n|---|---|---|")
    for k in names:
        ratio = float(np.median([r[k] / r["member_m"] for r in rows]))
        print(f"| {k} | {spread[k]:.3f} | {ratio:.3f} |")
    best = min(names, key=lambda k: spread[k])
    print(f"\nsmallest spread: {best} ({len(rows)} sequences)")
    if args.json:
        atomic_write_text(
            Path(args.json),
            json.dumps({"sequences": rows, "spread": spread, "best": best}, indent=1) + "\n",
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
