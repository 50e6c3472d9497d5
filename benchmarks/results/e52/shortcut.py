"""E52 prototype: pixel windows of T frames grouped at min(.95, .45 + s log2(16 / T))."""

import json
import math
import sys
from dataclasses import replace

from benchmarks.grouping import f1_with_groups
from groupdet.augment import truncate
from groupdet.datasets.spec import load_samples
from groupdet.registry import load_grouper

DATA = ("sim:shipped,families?view=camera&windows=300&workers=2", "jrdb:runs/simdata/campus_val")
SLOPES = (0.0, 0.05, 0.075, 0.1, 0.125, 0.15)
FRAMES = (2, 4, 8, 12, None)


def cut(T, s):
    return min(0.95, 0.45 + s * math.log2(16 / T)) if T < 16 else 0.45


def main():
    out = {}
    for spec in DATA:
        windows = [s.window for s in load_samples(spec)]
        assert all(w.units == "pixels" and w.T == 16 for w in windows), spec
        for f in FRAMES:
            ws = windows if f is None else [truncate(w, f) for w in windows]
            T = 16 if f is None else f
            for s in SLOPES:
                g = load_grouper("pretrained")
                g.config = replace(g.config, pixel_linkage_cut=cut(T, s))
                v = f1_with_groups(g, ws)
                out.setdefault(spec, {}).setdefault(str(s), {})[str(T)] = v
                print(f"{spec[:12]} T {T:2d} s {s:.3f} cut {cut(T, s):.3f} F1 {v:.3f}", flush=True)
    json.dump(out, open(sys.argv[1], "w"), indent=2)


if __name__ == "__main__":
    main()
