"""What ``mpc``'s cost-to-go, its walker uncertainty and the listed bounds do, on validation seeds.

    python -m benchmarks.nav_cost_to_go [--episodes 40] [--seed 500000] [--scenario NAME ...]
                                        [--setting NAME ...] [--workers 2] [--json OUT]

``mpc`` (holonomic, ground truth) on every shipped navigation scene with five settings, each
adding one change to the one before: the planner and observation of before
(``cost_to_go="depth"``, ``uncertainty=0``, ``graded=False``, ``bounds_in_walls=False``), the
bounds listed, the path cost-to-go, the walker uncertainty with the graded collision cost
for everybody, and that margin only where people do not see the robot (the defaults).
``--setting`` runs the settings named (``before``, ``bounds``, ``path``, ``everywhere``,
``default``).
The seeds (500000 ..) are validation seeds: never training seeds (>= 1,000,000) nor the
evaluation seeds nav-eval uses by default (0 ..). Prints success / collision / timeout /
out of bounds counts per scene and setting; ``--json`` writes the rows.
"""

from __future__ import annotations

import argparse
import json
import sys

from simcrowd.nav.evaluate import evaluate
from simcrowd.nav.mpc import SamplingMPC

from .nav_perception import OUTCOMES, shipped_scenes
from .outputs import json_path_ok


class BeforeMPC(SamplingMPC):
    """``mpc`` as it was: the depth cost-to-go, people's places sure, any contact alike."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, cost_to_go="depth", uncertainty=0.0, graded=False, **kwargs)


class PathMPC(SamplingMPC):
    """``mpc`` with the path cost-to-go only."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, uncertainty=0.0, graded=False, **kwargs)


class EverywhereMPC(SamplingMPC):
    """``mpc`` with the walker margin whether people see the robot or not."""

    def __init__(self, *args, **kwargs):
        kwargs["people_see_robot"] = False
        super().__init__(*args, **kwargs)


#: (key, row name, policy spec, bounds_in_walls)
SETTINGS = (
    ("before", "before (depth, bounds not listed)", "benchmarks.nav_cost_to_go:BeforeMPC", False),
    ("bounds", "+ bounds listed", "benchmarks.nav_cost_to_go:BeforeMPC", True),
    ("path", "+ path cost-to-go", "benchmarks.nav_cost_to_go:PathMPC", True),
    ("everywhere", "+ walker margin, graded", "benchmarks.nav_cost_to_go:EverywhereMPC", True),
    ("default", "margin only unseen (default)", "mpc", True),
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=500000)
    ap.add_argument("--scenario", action="append")
    ap.add_argument("--setting", action="append", choices=[k for k, *_ in SETTINGS])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    if args.episodes < 1 or args.workers < 1 or not 0 <= args.seed < 1_000_000:
        print("--episodes and --workers must be >= 1, --seed in [0, 1000000)", file=sys.stderr)
        return 2
    if not json_path_ok(args.json):
        return 2
    scenes = args.scenario or shipped_scenes()
    rows = []
    print("| scene | setting | success | collision | timeout | out of bounds |")
    print("|---|---|---|---|---|---|")
    for scene in scenes:
        for key, name, spec, listed in SETTINGS:
            if args.setting and key not in args.setting:
                continue
            env = {"scenario": scene, "bounds_in_walls": listed}
            recs = evaluate([spec], env, args.episodes, args.seed, workers=args.workers)[spec]
            counts = {k: sum(bool(r.get(k)) for r in recs) for k in OUTCOMES}
            rows.append({"scenario": scene, "setting": name, "episodes": len(recs), **counts})
            cells = " | ".join(str(counts[k]) for k in OUTCOMES)
            print(f"| {scene} | {name} | {cells} |", flush=True)
    if args.json:
        from groupdet.fileio import atomic_write_text

        atomic_write_text(args.json, json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
