"""Diagnostic: young tracks. Readings: full, and 'fragmented' (each track cut after its last
missed frame, as a tracker that starts a new id after every gap reports it). Models: the
shipped one, and the shipped one with a per-pair cut from the frames both are seen."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from benchmarks.grouping import f1_with_groups
from groupdet.clustering import average_linkage
from groupdet.datasets.spec import load_samples
from groupdet.registry import load_grouper
from groupdet.tracks import fill_gaps
from groupdet.tracks import frame_seconds as frame_step

DATA = ("sim:shipped,families?view=camera&windows=300&workers=2", "jrdb:runs/simdata/campus_val")


def fragmented(w):
    present = w.present.copy()
    for i in range(w.n):
        missing = np.flatnonzero(~present[i])
        if missing.size:
            present[i, : missing[-1] + 1] = False
    return replace(w, present=present)


class PairCut:
    def __init__(self):
        self.det = load_grouper("pretrained")

    def predict_many(self, windows):
        det = self.det
        out = []
        for w, (a, _) in zip(windows, det.forward_windows(windows)):
            f = fill_gaps(w, det.config.fill_gaps) if det.config.fill_gaps > 0 else w
            both = (f.present[:, None, :] & f.present[None, :, :]).sum(-1)
            step = frame_step(w)
            cf = det.cut_for(w.units, w.T, step)
            cuts = np.vectorize(
                lambda k: det.cut_for(w.units, int(max(k, 1)), step), otypes=[float]
            )(both)
            aff = np.clip(a - cuts + cf, 0, 1).astype(np.float32)
            np.fill_diagonal(aff, 1.0)
            out.append(SimpleNamespace(labels=average_linkage(aff, cf)))
        return out


def main():
    for spec in DATA:
        ws = [s.window for s in load_samples(spec)]
        fr = [fragmented(w) for w in ws]
        young = np.mean(np.concatenate([w.present.sum(1) < w.T for w in fr]))
        print(spec[:12], f"share of people with a late start, fragmented: {young:.2f}", flush=True)
        for name, g in (("shipped", load_grouper("pretrained")), ("paircut", PairCut())):
            print(
                spec[:12],
                name,
                "full",
                f"{f1_with_groups(g, ws):.3f}",
                "fragmented",
                f"{f1_with_groups(g, fr):.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
