"""Diagnostic: pixel windows read at two time scales, a pair joined only where both join."""

from types import SimpleNamespace

import numpy as np

from benchmarks.grouping import f1_with_groups
from groupdet.augment import truncate
from groupdet.clustering import average_linkage
from groupdet.datasets.spec import load_samples
from groupdet.registry import load_grouper
from groupdet.tracks import frame_seconds as frame_step

DATA = ("sim:shipped,families?view=camera&windows=300&workers=2", "jrdb:runs/simdata/campus_val")


class TwoScale:
    def __init__(self, recent, mode):
        self.det = load_grouper("pretrained")
        self.recent, self.mode = recent, mode

    def predict_many(self, windows):
        det = self.det
        full = det.forward_windows(windows)
        rec_w = [truncate(w, self.recent) for w in windows]
        rec = det.forward_windows(rec_w)
        out = []
        for w, r, (a, _), (b, _) in zip(windows, rec_w, full, rec):
            cf = det.cut_for(w.units, w.T, frame_step(w))
            cr = det.cut_for(r.units, r.T, frame_step(r))
            if self.mode == "min":
                m = np.minimum(a - cf, b - cr)
            else:
                m = 0.5 * ((a - cf) + (b - cr))
            aff = np.clip(cf + m, 0, 1).astype(np.float32)
            np.fill_diagonal(aff, 1.0)
            out.append(SimpleNamespace(labels=average_linkage(aff, cf)))
        return out


def main():
    for spec in DATA:
        ws = [s.window for s in load_samples(spec)]
        print(
            spec[:12],
            "shipped",
            f"{f1_with_groups(load_grouper('pretrained'), ws):.3f}",
            flush=True,
        )
        for recent in (4, 6, 8, 10):
            for mode in ("min", "mean"):
                print(
                    spec[:12],
                    recent,
                    mode,
                    f"{f1_with_groups(TwoScale(recent, mode), ws):.3f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
