"""E69's readings (log E69): the shipped recipe's fold models alone and blended with the
tuned proximity rule on their held-out UCY scene, and the shipped checkpoint alone and
blended on three validation streams.

    python -m benchmarks.results.e69.read RUNS OUT.json

Fold models: ``RUNS/e63/R-SCENE/best.pt`` (seed 0) and ``RUNS/e68/R-SCENE-sS/best.pt``
(seeds 1 and 2); the shipped checkpoint is R's full-data run.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.modelspec import pretrained_path
from groupdet.registry import load_grouper

SCENES = ("zara01", "zara02", "students03")
#: proximity's threshold (body widths) tuned on each fold's two training scenes (log E21)
TUNED = {"zara01": 2.0, "zara02": 2.0, "students03": 2.25}
SETS = {
    "camera": "sim:shipped,families?view=camera&windows=2600&workers=2",
    "campus_val": "jrdb:runs/simdata/campus_val",
    "world": "sim:shipped,families?view=world&windows=300&workers=2",
}


def fold_model(runs: Path, scene: str, seed: int) -> Path:
    """The checkpoint of R's fold model holding ``scene`` out, trained with ``seed``."""
    if seed == 0:
        return runs / "e63" / f"R-{scene}" / "best.pt"
    return runs / "e68" / f"R-{scene}-s{seed}" / "best.pt"


def missing_fold_models(runs: Path) -> list[str]:
    """The paths of R's nine fold models (:func:`fold_model`) that ``runs`` lacks."""
    paths = [fold_model(runs, s, k) for s in SCENES for k in (0, 1, 2)]
    return [str(p) for p in paths if not p.is_file()]


def blend(model: str, threshold: float | None) -> str:
    """The model spec of ``model`` blended with proximity (its defaults when ``threshold``
    is None)."""
    p = "baseline:proximity" if threshold is None else f"baseline:proximity?threshold={threshold}"
    return f"blend:{model};{p}"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m benchmarks.results.e69.read RUNS OUT.json", file=sys.stderr)
        return 2
    runs, out_path = Path(argv[0]), argv[1]
    missing = missing_fold_models(runs)
    if missing:
        print(f"e69.read: missing fold models: {', '.join(missing)}", file=sys.stderr)
        return 2
    out: dict = {"ucy": {}, "streams": {}}
    for scene in SCENES:
        ws = [s.window for s in load_samples(f"ucy:{scene}")]
        for seed in (0, 1, 2):
            path = str(fold_model(runs, scene, seed))
            alone = f1_with_groups(load_grouper(path), ws)
            blended = f1_with_groups(load_grouper(blend(path, TUNED[scene])), ws)
            out["ucy"][f"{scene}/{seed}"] = {"R": alone, "R+P": blended}
            print(scene, seed, f"R {alone:.4f}", f"R+P {blended:.4f}", flush=True)
    shipped = str(pretrained_path())
    for key, spec in SETS.items():
        ws = [s.window for s in load_samples(spec)]
        alone = f1_with_groups(load_grouper(shipped), ws)
        blended = f1_with_groups(load_grouper(blend(shipped, None)), ws)
        out["streams"][key] = {"R": alone, "R+P": blended}
        print(key, f"R {alone:.4f}", f"R+P {blended:.4f}", flush=True)
    atomic_write_text(out_path, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
