"""E56 prototype: undo identity switches in a window before the network reads it (read with
the panoramas in pixels, as the shipped model read them then: `pretrained#lift=none`)."""

from dataclasses import replace

import numpy as np


def unswitch(w, m):
    n, T = w.n, w.T
    if n < 2 or T < 2:
        return w
    boxes = w.boxes.copy()
    present = w.present.copy()
    scores = None if w.scores is None else w.scores.copy()
    W = w.image_size[0] if (w.wrap and w.image_size) else None
    swapped = False
    for t in range(T - 1, 0, -1):
        idx = np.flatnonzero(present[:, t] & present[:, t - 1])
        if idx.size < 2:
            continue
        bt, bp = boxes[idx, t].astype(np.float64), boxes[idx, t - 1].astype(np.float64)
        ct = np.stack([(bt[:, 0] + bt[:, 2]) / 2, (bt[:, 1] + bt[:, 3]) / 2], 1)
        cp = np.stack([(bp[:, 0] + bp[:, 2]) / 2, (bp[:, 1] + bp[:, 3]) / 2], 1)
        h = (
            (bt[:, 3] - bt[:, 1])
            if w.units == "pixels"
            else np.sqrt((bt[:, 2] - bt[:, 0]) * (bt[:, 3] - bt[:, 1]))
        )
        dx = cp[:, None, 0] - ct[None, :, 0]
        if W:
            dx = np.abs(dx)
            dx = np.minimum(dx, W - dx)
        dy = cp[:, None, 1] - ct[None, :, 1]
        D = np.hypot(dx, dy)  # D[a, b]: a's box at t-1 to b's box at t
        straight = np.diag(D)
        gain = straight[:, None] + straight[None, :] - D - D.T  # for pair (a, b)
        scale = 0.5 * (h[:, None] + h[None, :])
        ok = gain > m * scale
        np.fill_diagonal(ok, False)
        if not ok.any():
            continue
        a_idx, b_idx = np.nonzero(np.triu(ok, 1))
        order = np.argsort(-(gain / scale)[a_idx, b_idx], kind="stable")
        used = set()
        for k in order:
            a, b = int(a_idx[k]), int(b_idx[k])
            if a in used or b in used:
                continue
            used.update((a, b))
            i, j = idx[a], idx[b]
            for arr in (boxes, present) + (() if scores is None else (scores,)):
                tmp = arr[i, :t].copy()
                arr[i, :t] = arr[j, :t]
                arr[j, :t] = tmp
            swapped = True
    if not swapped:
        return w
    return replace(w, boxes=boxes, present=present, scores=scores)


class Unswitched:
    def __init__(self, spec, m):
        from groupdet.registry import load_grouper

        self.det, self.m = load_grouper(spec), m

    def predict_many(self, windows):
        return self.det.predict_many([unswitch(w, self.m) for w in windows])


def main():
    from benchmarks.faulted_validation import readings
    from benchmarks.grouping import f1_with_groups
    from groupdet.datasets.spec import load_samples
    from groupdet.registry import load_grouper

    data = (
        "sim:shipped,families?view=world&windows=300&workers=2",
        "sim:shipped,families?view=camera&windows=300&workers=2",
        "jrdb:runs/simdata/campus_val",
    )
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        cells = readings(ws, 4, 3, 0)
        for name, g in [("shipped", load_grouper("pretrained#lift=none"))] + [
            (f"m={m}", Unswitched("pretrained#lift=none", m)) for m in (0.25, 0.5, 1.0)
        ]:
            print(
                spec[:16],
                name,
                "full",
                f"{f1_with_groups(g, cells['full']):.4f}",
                "switched",
                f"{f1_with_groups(g, cells['switched']):.4f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
