"""Benchmark: the JRDB-Act G1..G5+ metric (groupdet.metrics.jrdb_group_ap).

A JRDB-Act validation-sized split, 411 key frames of 20 people each (random groups of
1-6 people, boxes on a 3760 x 480 panorama), scored with the GT boxes jittered by a few
pixels as detections and a random 70 % of the people grouped correctly. The target is
scoring the whole split in <= 1 s.

    python -m benchmarks.jrdb_metric [--json OUT] [--repeats 7]

Prints the median seconds of ``jrdb_group_ap`` over the repeats, the target and their
ratio (target / ours, > 1 means faster than the target), and the mAP as a sanity figure.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from groupdet.fileio import atomic_write_text
from groupdet.metrics.jrdb import jrdb_group_ap
from groupdet.tracks import KeyFrameBoxes

TARGET_S = 1.0


def random_split(
    frames: int, people: int, rng: np.random.Generator
) -> tuple[list[KeyFrameBoxes], list[KeyFrameBoxes]]:
    gt, det = [], []
    for k in range(frames):
        sizes = []
        while sum(sizes) < people:
            sizes.append(int(rng.integers(1, 7)))
        sizes[-1] -= sum(sizes) - people
        groups = np.repeat(np.arange(len(sizes)), sizes)
        cx = np.sort(rng.uniform(0, 3700, people))
        w = rng.uniform(30, 80, people)
        y2 = rng.uniform(300, 480, people)
        boxes = np.stack([cx, y2 - 2.5 * w, cx + w, y2], axis=1).astype(np.float32)
        pred = groups.copy()
        wrong = rng.random(people) > 0.7
        pred[wrong] = rng.integers(0, len(sizes) + 2, int(wrong.sum()))
        jitter = boxes + rng.normal(0, 2, boxes.shape).astype(np.float32)
        ids = np.arange(people)
        gt.append(KeyFrameBoxes("val", 15 * (k + 1), boxes, groups, np.ones(people), ids))
        det.append(
            KeyFrameBoxes("val", 15 * (k + 1), jitter, pred, rng.uniform(0.3, 1.0, people), ids)
        )
    return gt, det


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="OUT", help="write the rows as a JSON list")
    parser.add_argument("--repeats", type=int, default=7, help="timed runs (median)")
    parser.add_argument("--frames", type=int, default=411)
    parser.add_argument("--people", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    gt, det = random_split(args.frames, args.people, np.random.default_rng(args.seed))
    result = jrdb_group_ap(gt, det)  # warm-up
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        jrdb_group_ap(gt, det)
        times.append(time.perf_counter() - t0)
    s = float(np.median(times))
    row = {
        "frames": args.frames,
        "people": args.people,
        "s_median": s,
        "target_s": TARGET_S,
        "ratio": TARGET_S / s,
        "mAP": result.mAP,
    }
    print(f"{'frames':>7} {'people':>7} {'ours s':>9} {'target s':>9} {'ratio':>7} {'mAP':>7}")
    print(
        f"{args.frames:>7} {args.people:>7} {s:9.3f} {TARGET_S:9.3f} {TARGET_S / s:7.1f} {100 * result.mAP:7.1f}"
    )
    if args.json:
        atomic_write_text(args.json, json.dumps([row], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
