"""Benchmark: the OSPA(2)-GIoU track distance (groupdet.distance.track_distance).

Compares the project's kernel with the straightforward broadcast implementation (all
n x n x T pairs, GIoU recomputed for each of the three panorama shifts) in the same run,
on random JRDB-like panorama windows (3760 x 480 pixels, 80 % presence).

    python -m benchmarks.track_distance [--json OUT] [--repeats 30]

Prints one row per (n, wrap): median milliseconds of ours and the reference, and their
ratio (reference / ours, > 1 means ours is faster), and checks the two agree.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from groupdet.distance import pairwise_giou, track_distance
from groupdet.fileio import atomic_write_text
from groupdet.tracks import TrackWindow


def reference_track_distance(window: TrackWindow) -> np.ndarray:
    """The straightforward broadcast version: float32[n, n]."""
    n = window.n
    if n == 0:
        return np.zeros((0, 0), np.float32)
    wrap_width = window.image_size[0] if window.wrap else None
    g = pairwise_giou(window.boxes, wrap_width)  # [T, n, n], three GIoUs when wrapping
    pt = window.present.T
    both = pt[:, :, None] & pt[:, None, :]
    either = pt[:, :, None] | pt[:, None, :]
    cost = np.where(both, (1.0 - g) * 0.5, np.float32(1.0))
    cost = np.where(either, cost, np.float32(0.0))
    d = cost.sum(axis=0) / either.sum(axis=0)
    d = np.clip(d, 0.0, 1.0).astype(np.float32)
    d = (d + d.T) * np.float32(0.5)
    np.fill_diagonal(d, 0.0)
    return d


def random_window(n: int, T: int, wrap: bool, rng: np.random.Generator) -> TrackWindow:
    W, H = 3760.0, 480.0
    cx = rng.uniform(0, W, (n, 1)) + rng.normal(0, 5, (n, T)).cumsum(axis=1)
    cx = np.mod(cx, W)
    w = rng.uniform(30, 120, (n, 1)) * np.ones((1, T))
    h = w * rng.uniform(2, 3, (n, 1))
    y2 = rng.uniform(300, H, (n, 1)) * np.ones((1, T))
    boxes = np.stack([cx - w / 2, y2 - h, cx + w / 2, y2], axis=-1).astype(np.float32)
    present = rng.random((n, T)) < 0.8
    present[:, -1] = True
    return TrackWindow(
        boxes, present, np.arange(n), np.arange(0, 2 * T, 2), image_size=(W, H), wrap=wrap
    )


def median_ms(fn, arg, repeats: int) -> float:
    fn(arg)  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(arg)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="OUT", help="write the rows as a JSON list")
    parser.add_argument("--repeats", type=int, default=30, help="timed calls per figure (median)")
    parser.add_argument("--T", type=int, default=16, help="frames per window")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    rows = []
    print(f"{'n':>5} {'T':>3} {'wrap':>5} {'ours ms':>9} {'ref ms':>9} {'ratio':>7}  max|diff|")
    for n in (5, 20, 50, 200):
        for wrap in (False, True):
            w = random_window(n, args.T, wrap, rng)
            diff = float(np.abs(track_distance(w) - reference_track_distance(w)).max())
            ours = median_ms(track_distance, w, args.repeats)
            ref = median_ms(reference_track_distance, w, max(5, args.repeats // 3))
            row = {
                "n": n,
                "T": args.T,
                "wrap": wrap,
                "ms_median": ours,
                "ref_ms_median": ref,
                "ratio": ref / ours,
            }
            rows.append(row)
            print(
                f"{n:>5} {args.T:>3} {str(wrap):>5} {ours:9.3f} {ref:9.3f} {ref / ours:7.1f}  {diff:.1e}"
            )
    if args.json:
        atomic_write_text(args.json, json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
