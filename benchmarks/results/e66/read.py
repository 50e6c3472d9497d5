"""E66's readings (log E66): each held-out UCY scene read by its fold model, and the
validation sets read whole and with people hidden, by H's four models and R's.

    python -m benchmarks.results.e66.read H_RUNS R_RUNS OUT.json

``H_RUNS/H-SCENE/best.pt`` and ``H_RUNS/H-full/best.pt`` (E66's runs), ``R_RUNS/R-SCENE/best.pt``
(E35's folds, trained again in E63) and the shipped checkpoint (R's full-data run).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from benchmarks.grouping import f1_with_groups
from groupdet.augment import hide_people
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.modelspec import pretrained_path
from groupdet.registry import load_grouper

SCENES = ("zara01", "zara02", "students03")
SETS = {
    "camera": "sim:shipped,families?view=camera&windows=2200&workers=2",
    "campus_val": "jrdb:runs/simdata/campus_val",
    "world": "sim:shipped,families?view=world&windows=300&workers=2",
}


def hidden(windows: list) -> list:
    """Every window with each person left out with probability 0.3 (at least one kept),
    drawn from the window's index: the same windows for every model."""
    return [
        w if w.n == 0 else hide_people(w, np.random.default_rng([66, i]).random(w.n))
        for i, w in enumerate(windows)
    ]


def read(prefix: str, h_runs: Path, r_runs: Path, sets: dict, out_path: str) -> dict:
    """Every reading of the ``prefix`` models in ``h_runs`` and R's (see the module doc)."""
    models = {f"{prefix}-{s}": str(h_runs / f"{prefix}-{s}" / "best.pt") for s in SCENES}
    models.update({f"R-{s}": str(r_runs / f"R-{s}" / "best.pt") for s in SCENES})
    models[f"{prefix}-full"] = str(h_runs / f"{prefix}-full" / "best.pt")
    models["R-full"] = str(pretrained_path())
    out: dict = {name: {} for name in models}
    for scene in SCENES:
        ws = [s.window for s in load_samples(f"ucy:{scene}")]
        for v in (prefix, "R"):
            name = f"{v}-{scene}"
            out[name]["ucy"] = f1_with_groups(load_grouper(models[name]), ws)
            print(name, "held out", f"{out[name]['ucy']:.4f}", flush=True)
    for key, spec in sets.items():
        ws = [s.window for s in load_samples(spec)]
        hw = hidden(ws)
        for name, path in models.items():
            g = load_grouper(path)
            out[name][key] = f1_with_groups(g, ws)
            out[name][f"{key}_hidden"] = f1_with_groups(g, hw)
            print(
                name, key, f"{out[name][key]:.4f}", f"{out[name][key + '_hidden']:.4f}", flush=True
            )
    atomic_write_text(out_path, json.dumps(out, indent=2) + "\n")
    return out


def main(argv: list[str]) -> int:
    read("H", Path(argv[0]), Path(argv[1]), SETS, argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
