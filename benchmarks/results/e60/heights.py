"""E60: each person's height calibrated from the feet row (log E60).

python -m benchmarks.results.e60.heights OUT.json
"""

from __future__ import annotations

import json
import sys

from groupdet.lift import lift_panorama
from groupdet.registry import load_grouper
from groupdet.tracks import fill_gaps

VARIANTS = {
    "line": dict(height="prior"),
    "calibrated": dict(height="calibrated"),
    "calibrated-mid": dict(height="calibrated-mid"),
}


class Smoothed:
    """The shipped detector reading panoramas lifted with other height options."""

    def __init__(self, **opts):
        self.det, self.opts = load_grouper("pretrained#lift=none"), opts
        self.name = f"lift{opts}"

    def predict_many(self, windows):
        out = []
        for w in windows:
            if w.units == "pixels" and w.wrap:
                w = lift_panorama(fill_gaps(w, self.det.config.fill_gaps), **self.opts)
            out.append(w)
        return self.det.predict_many(out)


def main():
    from benchmarks.faulted_validation import readings
    from benchmarks.grouping import f1_with_groups
    from groupdet.datasets.spec import load_samples

    data = (
        "sim:shipped,families?view=camera&windows=800&workers=2",
        "jrdb:runs/simdata/campus_val",
    )
    out = {}
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        cells = readings(ws, 4, 3, 0)
        for name, opts in VARIANTS.items():
            g = Smoothed(**opts)
            row = {r: f1_with_groups(g, cells[r]) for r in ("full", "short", "switched")}
            out.setdefault(spec, {})[name] = row
            print(spec[:20], name, "  ".join(f"{r} {v:.4f}" for r, v in row.items()), flush=True)
    with open(sys.argv[1], "w") as fh:
        json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
