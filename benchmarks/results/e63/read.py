"""E63's readings (log E63): the held-out UCY scene of each fold model and the camera and
world streams of every model, G's and R's.

    python -m benchmarks.results.e63.read RUNS_DIR OUT.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.modelspec import pretrained_path
from groupdet.registry import load_grouper

SCENES = ("zara01", "zara02", "students03")
CAMERA = "sim:shipped,families?view=camera&windows=1400&workers=2"
WORLD = "sim:shipped,families?view=world&windows=300&workers=2"


def main():
    runs, out_path = Path(sys.argv[1]), Path(sys.argv[2])
    models = {f"{v}-{s}": str(runs / f"{v}-{s}" / "best.pt") for v in "RG" for s in SCENES}
    models["G-full"] = str(runs / "G-full" / "best.pt")
    models["R-full"] = str(pretrained_path())
    out: dict = {name: {} for name in models}
    for scene in SCENES:
        ws = [s.window for s in load_samples(f"ucy:{scene}")]
        for v in "RG":
            name = f"{v}-{scene}"
            out[name]["ucy"] = f1_with_groups(load_grouper(models[name]), ws)
            print(name, "held out", f"{out[name]['ucy']:.4f}", flush=True)
    for key, spec in (("camera", CAMERA), ("world", WORLD)):
        ws = [s.window for s in load_samples(spec)]
        for name, path in models.items():
            out[name][key] = f1_with_groups(load_grouper(path), ws)
            if key == "camera":
                out[name]["camera_pixels"] = f1_with_groups(load_grouper(path + "#lift=none"), ws)
            print(
                name, key, f"{out[name][key]:.4f}", out[name].get("camera_pixels", ""), flush=True
            )
    out_path.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
