"""E78's readings (log E78): attention over each person's 32 nearest (by the track distance)
against every person attending to everyone, an inference setting read on sets no selection
has read.

    python -m benchmarks.results.e78.read RUNS CAMPUS OUT.json [K,K,...]

(a) per UCY fold, the ensemble of R's three fold models (E69's ``fold_model``) on the
held-out scene, read as the shipped checkpoint reads top views
(``#top_view_blend=0.5#symmetry=canonical2``), dense against ``#attention_neighbours=K``;
(b) the shipped checkpoint, dense against K, on a camera stream of 4000 windows, a world
stream of 1700 windows and the campus panoramas in ``CAMPUS`` (seeds 118-121). K: 32 and
48 unless given (the rule's K and its fallback). With-group F1@2/3 of each, and the
windows' people counts (only windows of more than K + 1 people can change).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from benchmarks.grouping import f1_with_groups
from benchmarks.results.e69.read import SCENES, fold_model, missing_fold_models
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper

STREAMS = {
    "camera4000": "sim:shipped,families?view=camera&windows=4000&workers=2",
    "world1700": "sim:shipped,families?view=world&windows=1700&workers=2",
}


def _row(dense_spec: str, windows, ks: list[int]) -> dict:
    n = np.array([w.n for w in windows])
    row = {
        "windows": len(windows),
        "people_median": float(np.median(n)),
        "dense": f1_with_groups(load_grouper(dense_spec), windows),
    }
    for k in ks:
        row[f"crowded_k{k}"] = int((n > k + 1).sum())
        row[f"k{k}"] = f1_with_groups(
            load_grouper(f"{dense_spec}#attention_neighbours={k}"), windows
        )
    return row


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4):
        print(
            "usage: python -m benchmarks.results.e78.read RUNS CAMPUS OUT.json [K,K,...]",
            file=sys.stderr,
        )
        return 2
    runs, campus, out_path = Path(argv[0]), argv[1], argv[2]
    ks = [int(k) for k in argv[3].split(",")] if len(argv) == 4 else [32, 48]
    missing = missing_fold_models(runs)
    if missing or not Path(campus).is_dir():
        print(f"e78.read: missing: {', '.join(missing) or campus}", file=sys.stderr)
        return 2
    out: dict = {"k": ks, "ucy": {}, "streams": {}}
    for scene in SCENES:
        windows = [s.window for s in load_samples(f"ucy:{scene}")]
        members = ",".join(str(fold_model(runs, scene, seed)) for seed in (0, 1, 2))
        spec = f"ensemble:{members}#top_view_blend=0.5#symmetry=canonical2"
        out["ucy"][scene] = row = _row(spec, windows, ks)
        print(scene, row, flush=True)
    for key, spec in {**STREAMS, "campus118": f"jrdb:{campus}"}.items():
        windows = [s.window for s in load_samples(spec)]
        out["streams"][key] = row = _row("pretrained", windows, ks)
        print(key, row, flush=True)
    atomic_write_text(out_path, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
