"""E62: short panorama windows lifted with every frame (log E62).

python -m benchmarks.results.e62.short OUT.json
"""

from __future__ import annotations

import json
import sys

from groupdet.augment import truncate
from groupdet.lift import lift_panorama
from groupdet.registry import load_grouper
from groupdet.tracks import fill_gaps

VARIANTS = {"shipped": dict(), "dense-short": dict(min_kept=3)}


class Lifted:
    """The shipped detector reading panoramas lifted with ``opts``."""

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
        "sim:shipped,families?view=camera&windows=1200&workers=2",
        "jrdb:runs/simdata/campus_val",
    )
    out = {}
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        cells = readings(ws, 4, 3, 0)
        cells["short2"] = [truncate(w, 2) for w in ws]
        for name, opts in VARIANTS.items():
            g = Lifted(**opts)
            row = {r: f1_with_groups(g, cells[r]) for r in ("full", "short", "short2", "switched")}
            out.setdefault(spec, {})[name] = row
            print(spec[:20], name, "  ".join(f"{r} {v:.4f}" for r, v in row.items()), flush=True)
    with open(sys.argv[1], "w") as fh:
        json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
