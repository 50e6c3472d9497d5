"""Dataset generation throughput: simulate, sense and write a JRDB-Act sequence.

Part 1: one 10-minute, 15 fps scene with about 60 people (a walkway with two opposing flows
and a robot driving up and down), simulated, sensed (JRDB panorama, ``jrdb-like`` noise)
and written in the JRDB-Act layout, on one core; the target is <= 30 s (a dataset of a
few hundred such sequences then takes hours, not days, on a workstation).

Part 2: ``simcrowd generate`` with 1 and with 2 worker processes on the same jobs (2
sequences); the target is >= 1.6x the throughput with 2 workers.

Usage::

    python -m benchmarks.generate [--json OUT] [--duration 600] [--scaling-duration 120]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from groupdet.fileio import atomic_write_text  # noqa: E402

SCENARIO = """\
name: bench-walkway
description: A 40 m x 10 m walkway with two opposing flows (about 60 people) and a robot driving up and down.
duration: 600
seed: 0
fps: 15
world:
  bounds: [0, 0, 40, 10]
  walls:
    - [[0, 0], [40, 0]]
    - [[0, 10], [40, 10]]
sinks:
  east: [38.5, 0.3, 40, 9.7]
  west: [0, 0.3, 1.5, 9.7]
sources:
  - name: from_west
    area: [0.3, 0.5, 3, 9.5]
    rate: 0.5
    initial: 22
    route: [east]
  - name: from_east
    area: [37, 0.5, 39.7, 9.5]
    rate: 0.5
    initial: 22
    route: [west]
robot:
  path: [[5, 5], [35, 5]]
  speed: 0.8
  loop: true
sensor:
  noise: jrdb-like
"""


def one_sequence(path: Path, out: Path, duration: float) -> dict:
    from simcrowd.crowd.simulation import simulate
    from simcrowd.datasets.dataset import write_sequence
    from simcrowd.datasets.record import sense_frames
    from simcrowd.scenario import load_scenario

    t0 = time.perf_counter()
    scenario = load_scenario(path)
    states = list(simulate(scenario, seed=0, duration=duration))
    t1 = time.perf_counter()
    rec = sense_frames(states, scenario, seed=0)  # the sequence bench-walkway_0000
    t2 = time.perf_counter()
    write_sequence(rec, out, formats=("jrdb",))
    t3 = time.perf_counter()
    return {
        "frames": len(states),
        "mean_people": float(np.mean([s.n for s in states])),
        "gt_boxes": len(rec.gt),
        "detections": len(rec.detections),
        "simulate_s": t1 - t0,
        "sense_s": t2 - t1,
        "write_s": t3 - t2,
        "total_s": t3 - t0,
    }


def scaling(path: Path, work: Path, duration: float, jobs: int = 2) -> dict:
    from simcrowd.datasets.generate import generate

    out = {}
    for workers in (1, 2):
        target = work / f"w{workers}"
        t0 = time.perf_counter()
        generate(
            [path],
            list(range(jobs)),
            target,
            workers=workers,
            formats=("jrdb",),
            duration=duration,
            progress=False,
        )
        out[workers] = time.perf_counter() - t0
    same = all(
        (work / "w1" / p.relative_to(work / "w2")).read_bytes() == p.read_bytes()
        for p in (work / "w2").rglob("*.json")
    )
    return {
        "jobs": jobs,
        "duration_s": duration,
        "one_worker_s": out[1],
        "two_workers_s": out[2],
        "speedup": out[1] / out[2],
        "identical": same,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the figures to this JSON file")
    ap.add_argument(
        "--duration", type=float, default=600.0, help="seconds simulated in part 1 (default 600)"
    )
    ap.add_argument(
        "--scaling-duration",
        type=float,
        default=120.0,
        help="seconds per sequence in part 2 (default 120)",
    )
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="simcrowd-bench-"))
    try:
        path = work / "bench-walkway.yaml"
        path.write_text(SCENARIO)
        seq = one_sequence(path, work / "one", args.duration)
        sc = scaling(path, work / "scale", args.scaling_duration)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    target_s = 30.0 * args.duration / 600.0
    print(
        f"Part 1: {seq['frames']} frames, {seq['mean_people']:.1f} people on average, "
        f"{seq['gt_boxes']} GT boxes, {seq['detections']} detections"
    )
    print(
        f"  simulate {seq['simulate_s']:.2f} s, sense {seq['sense_s']:.2f} s, write {seq['write_s']:.2f} s"
    )
    print(
        f"Part 2: {sc['jobs']} sequences of {sc['duration_s']:.0f} s: 1 worker {sc['one_worker_s']:.2f} s, "
        f"2 workers {sc['two_workers_s']:.2f} s, identical output: {sc['identical']}"
    )
    print()
    print(f"| {'figure':<44} | {'ours':>8} | {'target':>8} | {'ratio':>6} |")
    print(f"|{'-' * 46}|{'-' * 10}|{'-' * 10}|{'-' * 8}|")
    print(
        f"| {f'sequence ({args.duration:.0f} s, 15 fps), simulate+sense+write, s':<44} | {seq['total_s']:8.2f} | {target_s:8.2f} | {seq['total_s'] / target_s:6.2f} |"
    )
    print(
        f"| {'sense + write only, s':<44} | {seq['sense_s'] + seq['write_s']:8.2f} | {'':>8} | {'':>6} |"
    )
    print(
        f"| {'2-worker speed-up (x)':<44} | {sc['speedup']:8.2f} | {1.6:8.2f} | {sc['speedup'] / 1.6:6.2f} |"
    )
    print("(time ratio < 1 and speed-up ratio >= 1 meet the targets)")
    if args.json:
        atomic_write_text(
            args.json,
            json.dumps({"sequence": seq, "target_s": target_s, "scaling": sc}, indent=1) + "\n",
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
