"""E54 prototype: pixel windows' D over the frames both are seen."""

import numpy as np

import groupdet.nn.features as features
from benchmarks.grouping import f1_with_groups
from benchmarks.results.e54.pairs import fragmented
from groupdet.datasets.spec import load_samples
from groupdet.distance import pairwise_giou, recency_weights, track_distance
from groupdet.registry import load_grouper

DATA = ("sim:shipped,families?view=camera&windows=300&workers=2", "jrdb:runs/simdata/campus_val")


def shared_distance(window, recency_halflife=0.0):
    if window.units != "pixels":
        return track_distance(window, recency_halflife)
    T = window.T
    boxes = np.where(window.present[..., None], window.boxes, np.nan).astype(np.float32)
    wrap = window.image_size[0] if window.wrap else None
    c = (1.0 - pairwise_giou(boxes, wrap)) * 0.5  # [T, n, n], NaN where either is absent
    w = recency_weights(T, recency_halflife)
    w = np.ones(T, np.float32) if w is None else np.asarray(w, np.float32)
    both = ~np.isnan(c)
    num = np.einsum("t,tij->ij", w, np.where(both, c, 0.0))
    den = np.einsum("t,tij->ij", w, both.astype(np.float32))
    d = np.where(den > 0, num / np.where(den > 0, den, 1), 1.0).astype(np.float32)
    np.fill_diagonal(d, 0.0)
    return d


ORIGINAL = features.track_distance


def main():
    for spec in DATA:
        ws = [s.window for s in load_samples(spec)]
        fr = [fragmented(w) for w in ws]
        for name, fn in (("shipped", ORIGINAL), ("shared", shared_distance)):
            features.track_distance = fn
            g = load_grouper("pretrained")
            print(
                spec[:12],
                name,
                "full",
                f"{f1_with_groups(g, ws):.4f}",
                "fragmented",
                f"{f1_with_groups(g, fr):.4f}",
                flush=True,
            )
        features.track_distance = ORIGINAL


if __name__ == "__main__":
    main()
