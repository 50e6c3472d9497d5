"""Diagnostic: pixel windows subsampled (every k-th frame, key frame kept) at several cuts."""

from dataclasses import replace

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.registry import load_grouper

DATA = ("sim:shipped,families?view=camera&windows=300&workers=2", "jrdb:runs/simdata/campus_val")


def every(w, k):
    cut = slice(w.T - 1, None, -k)
    return replace(
        w,
        boxes=w.boxes[:, cut][:, ::-1].copy(),
        present=w.present[:, cut][:, ::-1].copy(),
        frames=w.frames[cut][::-1].copy(),
        scores=None if w.scores is None else w.scores[:, cut][:, ::-1].copy(),
    )


def main():
    for spec in DATA:
        ws = [s.window for s in load_samples(spec)]
        for k in (2, 4):
            sub = [every(w, k) for w in ws]
            assert sub[0].T == 16 // k and (sub[0].frames[-1] == ws[0].frames[-1])
            for c in (0.45, 0.5, 0.55, 0.6, 0.65):
                g = load_grouper("pretrained")
                g.config = replace(g.config, pixel_linkage_cut=c, pixel_cut_per_halving=0.0)
                print(
                    f"{spec[:10]} every {k} (T {sub[0].T}) cut {c:.2f} F1 {f1_with_groups(g, sub):.3f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
