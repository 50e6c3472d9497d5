"""E51 prototype: the shipped model on pixel-only validation sets, D at half-life h, cut c."""

import json
import sys
import time
from dataclasses import replace

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.registry import load_grouper

DATA = ("sim:shipped,families?view=camera&windows=300&workers=2", "jrdb:runs/simdata/campus_val")
HALFLIVES = (1.0, 1.5, 2.0, 3.0, 4.5, 6.0)
CUTS = (0.40, 0.45, 0.50)


def main():
    out = {}
    for spec in DATA:
        t0 = time.time()
        windows = [s.window for s in load_samples(spec)]
        assert all(w.units == "pixels" for w in windows), spec
        print(f"{spec}: {len(windows)} windows, {time.time() - t0:.0f} s", flush=True)
        for h in HALFLIVES:
            for c in CUTS:
                g = load_grouper("pretrained")
                g.config = replace(g.config, recency_halflife=h, pixel_linkage_cut=c)
                f = f1_with_groups(g, windows)
                out.setdefault(spec, {})[f"{h}/{c}"] = f
                print(f"  h {h:4}  cut {c:.2f}  F1@2/3 {f:.3f}", flush=True)
    json.dump(out, open(sys.argv[1], "w"), indent=2)


if __name__ == "__main__":
    main()
