"""E77's readings (log E77): the shipped checkpoint with each lifted panorama's affinity
averaged with ``baseline:proximity``'s (E71's ``LiftedBlend``, weight 0.5), against the
checkpoint as it is, on sets no selection has read.

    python -m benchmarks.results.e77.read CAMPUS OUT.json

``CAMPUS``: the campus panoramas of seeds 114-117 (``simcrowd generate campus --seeds 114-117
--noise jrdb-like --formats jrdb --out CAMPUS``).
"""

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from benchmarks.results.e71.read import LiftedBlend
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper


def main(argv: list[str]) -> int:
    if len(argv) != 2 or not Path(argv[0]).is_dir():
        print("usage: python -m benchmarks.results.e77.read CAMPUS OUT.json", file=sys.stderr)
        return 2
    sets = {
        "camera3800": "sim:shipped,families?view=camera&windows=3800&workers=2",
        "campus_fresh": f"jrdb:{argv[0]}",
        "campus_val": "jrdb:runs/simdata/campus_val",
    }
    det = load_grouper("pretrained")
    out = {}
    for key, spec in sets.items():
        ws = [s.window for s in load_samples(spec)]
        out[key] = {
            "shipped": f1_with_groups(det, ws),
            "lifted_blend": f1_with_groups(LiftedBlend(det, 0.5), ws),
            "windows": len(ws),
        }
        print(key, {k: round(v, 4) for k, v in out[key].items()}, flush=True)
    atomic_write_text(argv[1], json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
