"""E61: the linkage cut of lifted panorama windows (log E61).

python -m benchmarks.results.e61.cut OUT.json
"""

from __future__ import annotations

import json
import sys

from groupdet.clustering import average_linkage
from groupdet.grouper import GroupPrediction
from groupdet.registry import load_grouper
from groupdet.scoring import person_scores
from groupdet.tracks import frame_seconds

CUTS = (0.40, 0.45, 0.50, 0.55)


class LiftedCut:
    """The shipped detector with lifted panorama windows grouped at ``cut``."""

    def __init__(self, det, cut):
        self.det, self.cut, self.name = det, cut, f"lifted@{cut}"

    def predict_many(self, windows):
        windows = list(windows)
        read = self.det.read_as(windows)
        out = []
        for w, r, (a, c) in zip(windows, read, self.det._forward_read(read)):
            if w.units == "pixels" and w.wrap:
                labels = average_linkage(a, self.cut)
                scores = person_scores(self.det.score, a, labels, r.key_scores)
                out.append(GroupPrediction(labels=labels, scores=scores, affinity=a))
            else:
                out.append(self.det.groups_from(a, c, r.key_scores, r.units, r.T, frame_seconds(r)))
        return out


def main():
    from benchmarks.faulted_validation import readings
    from benchmarks.grouping import f1_with_groups
    from groupdet.datasets.spec import load_samples

    det = load_grouper("pretrained")
    data = (
        "sim:shipped,families?view=camera&windows=1000&workers=2",
        "jrdb:runs/simdata/campus_val",
    )
    out = {}
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        cells = readings(ws, 4, 3, 0)
        for cut in CUTS:
            g = LiftedCut(det, cut)
            row = {r: f1_with_groups(g, cells[r]) for r in ("full", "short", "switched")}
            out.setdefault(spec, {})[f"{cut:.2f}"] = row
            print(spec[:20], cut, "  ".join(f"{r} {v:.4f}" for r, v in row.items()), flush=True)
    with open(sys.argv[1], "w") as fh:
        json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
