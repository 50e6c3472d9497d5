"""Stress-run speed: cells per second and where the time goes (simulation, sensing, windows, detection).

Runs a small plan (the default plan's campus scenario with three sensor axes, one scenario
axis and the window axis, two levels each beyond the clean one, one seed, ``--duration``
seconds per cell) from an empty cache in a temporary folder, in this process (one worker),
with the shipped model and ``baseline:giou`` (``--model`` for others), and reports the cells
per second and the share of the run's time spent in each part. "detect" is
:func:`groupdet.evaluate.evaluate` on a cell (prediction and scoring), per model.

    python -m benchmarks.stress [--duration 60] [--model pretrained --model baseline:giou] [--json OUT]

JSON: ``{"cells", "distinct_worlds", "wall_s", "cells_per_s", "seconds": {part: s},
"share": {part: fraction of wall}, "duration", "models"}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile

from groupdet.fileio import atomic_write_text, require_folder
from simcrowd.robustness.plan import parse_plan
from simcrowd.robustness.run import plan_jobs, run_stress

PLAN = """name: bench
scenario: campus
duration: {duration}
seeds: [0]
noise: clean
axes:
  - {{name: box_jitter, description: Box jitter, unit: fraction, parameter: sensor.noise.detector.center_sigma, levels: [0, 0.1, 0.3]}}
  - {{name: miss_rate, description: Misses, unit: probability, parameter: sensor.noise.detector.miss_base, levels: [0, 0.2, 0.5]}}
  - {{name: id_switches, description: Switches, unit: probability, parameter: sensor.noise.tracker.switch_prob, levels: [0, 0.25, 1.0]}}
  - {{name: crowd_density, description: Density, unit: x, parameter: scenario.density, levels: [1, 2, 4]}}
  - {{name: window_length, description: Window, unit: frames, parameter: windows.length, levels: [16, 8, 2]}}
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--duration",
        type=float,
        default=60.0,
        help="seconds per cell (default 60, as the default plan)",
    )
    ap.add_argument(
        "--model",
        action="append",
        default=None,
        help="model specs (default: pretrained and baseline:giou)",
    )
    ap.add_argument("--json", default=None, metavar="OUT", help="write the figures as JSON")
    args = ap.parse_args(argv)
    if args.json:
        require_folder(args.json, "--json")
    models = args.model or ["pretrained", "baseline:giou"]
    plan = parse_plan(PLAN.format(duration=args.duration), "<benchmark plan>")
    with tempfile.TemporaryDirectory(prefix="stress-bench-") as tmp:
        res = run_stress(plan, models, tmp, workers=1, progress=False)
    cells = len(plan.cells())
    seconds = {k: round(v, 3) for k, v in res.seconds.items()}
    out = {
        "cells": cells,
        "distinct_worlds": len(plan_jobs(plan)),
        "duration": args.duration,
        "models": models,
        "wall_s": round(res.wall, 3),
        "cells_per_s": round(cells / res.wall, 3),
        "seconds": seconds,
        "share": {k: round(v / res.wall, 3) for k, v in res.seconds.items()},
    }
    out["share"]["other"] = round(1 - sum(out["share"].values()), 3)
    text = json.dumps(out, indent=1)
    print(text)
    if args.json:
        atomic_write_text(args.json, text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
