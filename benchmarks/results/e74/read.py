"""E74's readings (log E74): the shipped recipe's nine fold models on their held-out UCY
scene, and the shipped checkpoint on three validation streams, each read with the eight
images of the ground symmetry, the one canonical image and the canonical pair.

    python -m benchmarks.results.e74.read RUNS OUT.json

Fold models as in E69 (``RUNS/e63/R-SCENE/best.pt``, ``RUNS/e68/R-SCENE-sS/best.pt``), read
as the shipped checkpoint reads top views (``#top_view_blend=0.5``, proximity at its
defaults).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from benchmarks.results.e69.read import SCENES, fold_model, missing_fold_models
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper

SYMMETRIES = ("ground", "canonical", "canonical2")
SETS = {
    "camera3200": "sim:shipped,families?view=camera&windows=3200&workers=2",
    "campus_val": "jrdb:runs/simdata/campus_val",
    "world1100": "sim:shipped,families?view=world&windows=1100&workers=2",
}


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m benchmarks.results.e74.read RUNS OUT.json", file=sys.stderr)
        return 2
    runs, out_path = Path(argv[0]), argv[1]
    missing = missing_fold_models(runs)
    if missing:
        print(f"e74.read: missing fold models: {', '.join(missing)}", file=sys.stderr)
        return 2
    out: dict = {"ucy": {}, "streams": {}}
    for scene in SCENES:
        ws = [s.window for s in load_samples(f"ucy:{scene}")]
        for seed in (0, 1, 2):
            path = str(fold_model(runs, scene, seed))
            row = {
                sym: f1_with_groups(load_grouper(f"{path}#top_view_blend=0.5#symmetry={sym}"), ws)
                for sym in SYMMETRIES
            }
            out["ucy"][f"{scene}/{seed}"] = row
            print(scene, seed, {k: round(v, 4) for k, v in row.items()}, flush=True)
    for key, spec in SETS.items():
        ws = [s.window for s in load_samples(spec)]
        row = {
            sym: f1_with_groups(load_grouper(f"pretrained#symmetry={sym}"), ws)
            for sym in SYMMETRIES
        }
        out["streams"][key] = row
        print(key, {k: round(v, 4) for k, v in row.items()}, flush=True)
    atomic_write_text(out_path, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
