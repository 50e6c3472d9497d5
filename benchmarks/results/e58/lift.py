"""E58 prototype: lift panorama windows to the ground plane before the network reads them.

python -m benchmarks.results.e58.lift        # the rule's readings (log E58)
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from groupdet.tracks import TrackWindow, fill_gaps

FOOTPRINT_M = 0.6
PERSON_HEIGHT_M = 1.7
DEFAULT_RATIO = 3.4


def lift(w: TrackWindow, *, step_s=0.4, pad_to=None, bin_range=False) -> TrackWindow:
    """A wrapped pixel window as a metric one (meters, camera frame); others unchanged."""
    if w.units != "pixels" or not w.wrap or w.n == 0:
        return w
    W, H = (float(v) for v in w.image_size)
    f = W / (2 * math.pi)
    b = w.boxes.astype(np.float64)
    p = w.present
    width = b[..., 2] - b[..., 0]
    height = b[..., 3] - b[..., 1]
    cut = p & ((b[..., 1] <= 0.5) | (b[..., 3] >= H - 1.0))
    ok = p & ~cut & (width > 0)
    ratio = float(np.median(height[ok] / width[ok])) if ok.any() else DEFAULT_RATIO
    h = np.where(cut, np.maximum(height, width * ratio), height)
    h = np.where(p & (h > 0), h, np.nan)
    phi = (W / 2 - (b[..., 0] + b[..., 2]) / 2) / f
    T = w.T
    if w.fps is None or T < 2:
        kept = np.arange(T)
        times = np.zeros(T)
    else:
        times = (w.frames - w.frames[-1]) / float(w.fps)
        kept, j = [], 0
        dt = float(np.median(np.diff(times)))
        while True:
            target = -j * step_s
            k = int(np.argmin(np.abs(times - target)))
            if abs(times[k] - target) > dt / 2 + 1e-9 or (kept and k >= kept[-1]):
                break
            kept.append(k)
            j += 1
        kept = np.array(kept[::-1])
    logh = np.log(h)
    if bin_range:
        rows = []
        for k in kept:
            near = np.abs(times - times[k]) <= 0.2 + 1e-9
            v = np.where(p[:, near], logh[:, near], np.nan)
            cnt = np.sum(np.isfinite(v), axis=1)
            s = np.nansum(v, axis=1)
            rows.append(np.where(cnt > 0, s / np.maximum(cnt, 1), np.nan))
        lh = np.stack(rows, axis=1)
    else:
        lh = logh[:, kept]
    rho = f * PERSON_HEIGHT_M / np.exp(lh)
    ph = phi[:, kept]
    x, y = rho * np.cos(ph), rho * np.sin(ph)
    half = FOOTPRINT_M / 2
    boxes = np.stack([x - half, y - half, x + half, y + half], axis=-1)
    present = p[:, kept]
    boxes[~present] = np.nan
    frames = w.frames[kept]
    scores = None if w.scores is None else w.scores[:, kept]
    if pad_to is not None and len(kept) < pad_to:
        extra = pad_to - len(kept)
        stride = int(np.median(np.diff(frames))) if len(frames) > 1 else 1
        lead = frames[0] - stride * np.arange(extra, 0, -1)
        frames = np.concatenate([lead, frames])
        boxes = np.concatenate([np.full((w.n, extra, 4), np.nan), boxes], axis=1)
        present = np.concatenate([np.zeros((w.n, extra), bool), present], axis=1)
        if scores is not None:
            scores = np.concatenate([np.full((w.n, extra), np.nan, np.float32), scores], axis=1)
    return replace(
        w,
        boxes=boxes.astype(np.float32),
        present=present,
        frames=frames,
        scores=scores,
        image_size=None,
        wrap=False,
        units="meters",
        key_frame=int(frames[-1]),
    )


class Lifted:
    """A grouper that lifts wrapped pixel windows before the shipped detector reads them."""

    def __init__(self, spec, **opts):
        from groupdet.registry import load_grouper

        self.det, self.opts = load_grouper(spec), opts
        self.name = f"lift{opts}"
        gaps = self.det.config.fill_gaps
        self.gaps = gaps

    def predict(self, window):
        return self.predict_many([window])[0]

    def predict_many(self, windows):
        out = []
        for w in windows:
            if w.units == "pixels" and w.wrap and self.gaps > 0:
                w = fill_gaps(w, self.gaps)
            out.append(lift(w, **self.opts))
        return self.det.predict_many(out)


VARIANTS = {
    "sub-raw": dict(pad_to=None, bin_range=False),
    "sub-bin": dict(pad_to=None, bin_range=True),
    "sub15-raw": dict(pad_to=15, bin_range=False),
    "sub15-bin": dict(pad_to=15, bin_range=True),
}


def main():
    import json
    import sys

    from benchmarks.faulted_validation import readings
    from benchmarks.grouping import f1_with_groups
    from groupdet.datasets.spec import load_samples
    from groupdet.registry import load_grouper

    data = (
        "sim:shipped,families?view=camera&windows=300&workers=2",
        "jrdb:runs/simdata/campus_val",
    )
    out = {}
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        cells = readings(ws, 4, 3, 0)
        models = [("shipped", load_grouper("pretrained"))] + [
            (k, Lifted("pretrained", **v)) for k, v in VARIANTS.items()
        ]
        for name, g in models:
            row = {r: f1_with_groups(g, cells[r]) for r in ("full", "short", "switched")}
            out.setdefault(spec, {})[name] = row
            print(spec[:20], name, "  ".join(f"{r} {v:.4f}" for r, v in row.items()), flush=True)
    if len(sys.argv) > 1:
        with open(sys.argv[1], "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
