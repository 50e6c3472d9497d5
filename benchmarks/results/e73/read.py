"""E73's readings (log E73): the shipped checkpoint with each lifted panorama's affinity
averaged with ``baseline:proximity``'s on the lifted window at weights 0.25 and 0.5,
against the checkpoint as it is.

    python -m benchmarks.results.e73.read OUT.json
"""

import json
import sys

from benchmarks.grouping import f1_with_groups
from benchmarks.results.e71.read import LiftedBlend
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper

SETS = {
    "camera3000": "sim:shipped,families?view=camera&windows=3000&workers=2",
    "campus_val": "jrdb:runs/simdata/campus_val",
}
WEIGHTS = (0.25, 0.5)


def main() -> int:
    if len(sys.argv) != 2:
        print("usage: python -m benchmarks.results.e73.read OUT.json", file=sys.stderr)
        return 2
    det = load_grouper("pretrained")
    res = {}
    for key, spec in SETS.items():
        ws = [s.window for s in load_samples(spec)]
        res[key] = {"shipped": f1_with_groups(det, ws)}
        for w in WEIGHTS:
            res[key][f"lifted_blend_{w:g}"] = f1_with_groups(LiftedBlend(det, w), ws)
        print(key, {k: round(v, 4) for k, v in res[key].items()}, flush=True)
    atomic_write_text(sys.argv[1], json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
