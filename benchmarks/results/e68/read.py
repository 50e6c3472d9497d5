"""E68's readings (log E68): each held-out UCY scene read by HM's and R's fold model of
seeds 1 and 2, and the rule's two parts.

    python -m benchmarks.results.e68.read RUNS OUT.json

``RUNS/{HM,R}-SCENE-sSEED/best.pt`` (E68's twelve runs).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper

SCENES = ("zara01", "zara02", "students03")
SEEDS = (1, 2)


def main(argv: list[str]) -> int:
    runs, out_path = Path(argv[0]), argv[1]
    out: dict = {}
    for scene in SCENES:
        ws = [s.window for s in load_samples(f"ucy:{scene}")]
        for seed in SEEDS:
            for v in ("HM", "R"):
                name = f"{v}-{scene}-s{seed}"
                out[name] = f1_with_groups(load_grouper(str(runs / name / "best.pt")), ws)
                print(name, f"{out[name]:.4f}", flush=True)
    mean = {
        v: sum(out[f"{v}-{s}-s{seed}"] for s in SCENES for seed in SEEDS) / 6 for v in ("HM", "R")
    }
    worse = [
        f"{s}-s{seed}"
        for s in SCENES
        for seed in SEEDS
        if out[f"HM-{s}-s{seed}"] <= out[f"R-{s}-s{seed}"] - 0.05
    ]
    out["mean"] = mean
    out["cells_050_below"] = worse
    out["qualifies"] = bool(mean["HM"] >= mean["R"] and len(worse) <= 1)
    print("mean", {k: round(v, 4) for k, v in mean.items()}, "cells .05 below", worse)
    print("qualifies", out["qualifies"])
    atomic_write_text(out_path, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
