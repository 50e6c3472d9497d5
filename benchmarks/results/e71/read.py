"""E71's readings (log E71): the shipped checkpoint with each lifted panorama's affinity
averaged with ``baseline:proximity``'s on the lifted window, against the checkpoint as it is.

    python -m benchmarks.results.e71.read OUT.json
"""

import json
import sys

from benchmarks.grouping import f1_with_groups
from groupdet.blend import top_view_affinity
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper
from groupdet.tracks import frame_seconds


class LiftedBlend:
    name = "lifted-blend"

    def __init__(self, det, weight=0.5):
        self.det = det
        self.weight = weight

    def predict_many(self, windows):
        given = list(windows)
        read = self.det.read_as(given)
        out = []
        for w0, w, (a, c) in zip(given, read, self.det._forward_read(read)):
            if w0.wrap and w.units == "meters":
                a = top_view_affinity(w, a, self.weight)
            out.append(self.det.groups_from(a, c, w.key_scores, w.units, w.T, frame_seconds(w)))
        return out

    def predict(self, w):
        return self.predict_many([w])[0]


def main():
    det = load_grouper("pretrained")
    res = {}
    for key, spec in [
        ("camera2800", "sim:shipped,families?view=camera&windows=2800&workers=2"),
        ("campus_val", "jrdb:runs/simdata/campus_val"),
    ]:
        ws = [s.window for s in load_samples(spec)]
        kinds = {(w.units, bool(w.wrap)) for w in ws}
        a = f1_with_groups(det, ws)
        b = f1_with_groups(LiftedBlend(det), ws)
        res[key] = {"shipped": a, "lifted_blend": b, "kinds": sorted(map(str, kinds))}
        print(key, kinds, f"shipped {a:.4f} lifted-blend {b:.4f}", flush=True)
    atomic_write_text(sys.argv[1], json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
