"""Tune the baselines' parameters on the bundled UCY scenes (world mode).

For every baseline, its grid of parameters (``groupdet.baselines.TUNING_GRIDS``) is scored
on ``ucy:zara01``, ``ucy:zara02`` and ``ucy:students03`` (ground-truth boxes, all windows)
by group-match F1 at T = 2/3; the defaults of :mod:`groupdet.baselines` are the grid point
with the best mean F1 over the three scenes. The script also reports the
leave-one-scene-out figure (for each scene, the grid point best on the other two, scored
on it), an estimate free of tuning on the test scene. ``python -m benchmarks.sim_to_real`` tunes
the same grids leave-one-scene-out on the windows with a labelled group (the headline).

    python -m benchmarks.tune_baselines [--baselines giou,proximity,...] [--json OUT]

Prints, per baseline, the best grid point, its per-scene F1 and the leave-one-scene-out
F1s; ``--json`` writes every grid point's scores.
"""

from __future__ import annotations

import argparse
import itertools
import json

import numpy as np
from tqdm.auto import tqdm

from groupdet.baselines import BASELINES, TUNING_GRIDS
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.loso import SCENES
from groupdet.metrics import GroupingScores


def f1_at_two_thirds(grouper, samples) -> float:
    scores = GroupingScores()
    for s in samples:
        scores.add(grouper.predict(s.window).labels, s.window.groups)
    return float(scores.summary()["group_match"]["2/3"]["f1"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baselines", default=",".join(TUNING_GRIDS), help="comma-separated names")
    parser.add_argument("--json", metavar="OUT")
    args = parser.parse_args(argv)
    data = {scene: load_samples(f"ucy:{scene}") for scene in SCENES}
    out = []
    for name in args.baselines.split(","):
        grid = TUNING_GRIDS[name]
        keys = list(grid)
        points = [dict(zip(keys, vals)) for vals in itertools.product(*grid.values())]
        rows = []
        for params in tqdm(points, desc=name, unit="point"):
            g = BASELINES[name](**params)
            f = {scene: f1_at_two_thirds(g, data[scene]) for scene in SCENES}
            rows.append(
                {
                    "baseline": name,
                    "params": params,
                    "f1_2/3": f,
                    "mean": float(np.mean(list(f.values()))),
                }
            )
        best = max(rows, key=lambda r: r["mean"])
        loso = {}
        for scene in SCENES:
            others = [s for s in SCENES if s != scene]
            pick = max(rows, key=lambda r: np.mean([r["f1_2/3"][s] for s in others]))
            loso[scene] = {"params": pick["params"], "f1": pick["f1_2/3"][scene]}
        print(f"{name}: best {best['params']}")
        print(
            "   "
            + "  ".join(f"{s} {best['f1_2/3'][s]:.3f}" for s in SCENES)
            + f"  mean {best['mean']:.3f}"
        )
        print(
            "   leave-one-scene-out: "
            + "  ".join(f"{s} {loso[s]['f1']:.3f} {loso[s]['params']}" for s in SCENES)
        )
        out.append({"baseline": name, "best": best, "leave_one_scene_out": loso, "grid": rows})
    if args.json:
        atomic_write_text(args.json, json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
