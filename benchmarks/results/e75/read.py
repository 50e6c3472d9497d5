"""E75's readings (log E75): three seeds of the shipped recipe averaged (``ensemble:``), read
with the canonical pair (and, reported only, the eight images), against single networks.

    python -m benchmarks.results.e75.read RUNS FULL1 FULL2 OUT.json

(a) per UCY fold, the ensemble of R's three fold models (E69's ``fold_model``) on the
held-out scene, read as the shipped checkpoint reads top views (``#top_view_blend=0.5``);
(b)-(d) the shipped checkpoint with the full-data runs of seeds 1 and 2 (``FULL1``,
``FULL2``: their ``best.pt``) on three validation streams, against the shipped checkpoint.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from benchmarks.results.e69.read import SCENES, fold_model, missing_fold_models
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.modelspec import pretrained_path
from groupdet.registry import load_grouper

SETS = {
    "camera3400": "sim:shipped,families?view=camera&windows=3400&workers=2",
    "campus_val": "jrdb:runs/simdata/campus_val",
    "world1300": "sim:shipped,families?view=world&windows=1300&workers=2",
}
READINGS = ("canonical2", "ground")


def main(argv: list[str]) -> int:
    if len(argv) != 4:
        print(
            "usage: python -m benchmarks.results.e75.read RUNS FULL1 FULL2 OUT.json",
            file=sys.stderr,
        )
        return 2
    runs, out_path = Path(argv[0]), argv[3]
    full = [str(pretrained_path())] + [str(Path(a) / "best.pt") for a in argv[1:3]]
    missing = missing_fold_models(runs) + [p for p in full if not Path(p).is_file()]
    if missing:
        print(f"e75.read: missing checkpoints: {', '.join(missing)}", file=sys.stderr)
        return 2
    out: dict = {"ucy": {}, "streams": {}}
    for scene in SCENES:
        ws = [s.window for s in load_samples(f"ucy:{scene}")]
        members = ",".join(str(fold_model(runs, scene, k)) for k in (0, 1, 2))
        row = {
            sym: f1_with_groups(
                load_grouper(f"ensemble:{members}#top_view_blend=0.5#symmetry={sym}"), ws
            )
            for sym in READINGS
        }
        out["ucy"][scene] = row
        print(scene, {k: round(v, 4) for k, v in row.items()}, flush=True)
    for key, spec in SETS.items():
        ws = [s.window for s in load_samples(spec)]
        row = {"shipped": f1_with_groups(load_grouper("pretrained"), ws)}
        for sym in READINGS:
            row[f"ensemble_{sym}"] = f1_with_groups(
                load_grouper(f"ensemble:{','.join(full)}#symmetry={sym}"), ws
            )
        out["streams"][key] = row
        print(key, {k: round(v, 4) for k, v in row.items()}, flush=True)
    atomic_write_text(out_path, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
