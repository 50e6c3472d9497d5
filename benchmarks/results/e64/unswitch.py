"""E64: E56's identity-switch repair applied to panoramas lifted to the ground plane (log E64).

python -m benchmarks.results.e64.unswitch OUT.json
"""

from __future__ import annotations

import json
import sys

from benchmarks.results.e56.unswitch import unswitch
from groupdet.lift import lift_panorama
from groupdet.registry import load_grouper
from groupdet.tracks import fill_gaps

MARGINS = (0.5, 1.0)


class LiftedUnswitched:
    """The shipped detector reading lifted panoramas with their switches undone (m: None
    for the shipped lift alone)."""

    def __init__(self, m):
        self.det, self.m = load_grouper("pretrained#lift=none"), m
        self.name = f"unswitch@{m}"

    def predict_many(self, windows):
        out = []
        for w in windows:
            if w.units == "pixels" and w.wrap:
                w = lift_panorama(fill_gaps(w, self.det.config.fill_gaps))
                if self.m is not None:
                    w = unswitch(w, self.m)
            out.append(w)
        return self.det.predict_many(out)


def main():
    from benchmarks.faulted_validation import readings
    from benchmarks.grouping import f1_with_groups
    from groupdet.datasets.spec import load_samples

    data = (
        "sim:shipped,families?view=camera&windows=1600&workers=2",
        "jrdb:runs/simdata/campus_val",
    )
    out = {}
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        cells = readings(ws, 4, 3, 0)
        for m in (None, *MARGINS):
            g = LiftedUnswitched(m)
            row = {r: f1_with_groups(g, cells[r]) for r in ("full", "switched")}
            out.setdefault(spec, {})["shipped" if m is None else f"m={m}"] = row
            print(spec[:20], m, "  ".join(f"{r} {v:.4f}" for r, v in row.items()), flush=True)
    with open(sys.argv[1], "w") as fh:
        json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
