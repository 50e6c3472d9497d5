"""Simulator speed: milliseconds per simulation step, simcrowd vs PySocialForce, same scene, same run.

Scene: a square hall at 0.5 persons/m^2 with 6 wall segments (4 outer walls, 2 inner
partitions), pedestrians in groups of 3, half walking east, half west. For each size the
script times ``Simulation.step`` (events + steering + pymunk) and, where feasible,
PySocialForce 1.1.2 (``pip install pysocialforce==1.1.2``, the ``bench`` extra) started from
the same positions, goals, groups and walls. Medians over repeated steps.

    python -m benchmarks.sim_step [--sizes 100 400 1000 10000] [--json OUT]

JSON: a list of rows ``{"n", "ms_per_step", "peer_ms_per_step", "ratio"}`` (peer fields null
where the peer was not run; ratio = peer / ours).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
import warnings

import numpy as np

from groupdet.fileio import atomic_write_text
from simcrowd.crowd.simulation import Simulation
from simcrowd.scenario import parse_scenario

PEER_MAX_N = 1000  # all-pairs PySocialForce beyond this takes minutes per step


def hall_scenario(n: int) -> str:
    """Scenario YAML text of the benchmark hall for about ``n`` pedestrians."""
    side = math.sqrt(n / 0.5)
    L = round(side + 4, 2)
    m = L / 2
    units = n // 3
    return f"""
name: bench_hall_{n}
duration: 1000
world:
  bounds: [0, 0, {L}, {L}]
  walls:
    - [[0, 0], [{L}, 0], [{L}, {L}], [0, {L}], [0, 0]]
    - [[{m}, {0.2 * L}], [{m}, {0.35 * L}]]
    - [[{m}, {0.65 * L}], [{m}, {0.8 * L}]]
sinks:
  east: [{L - 1}, 0.1, {L - 0.1}, {L - 0.1}]
  west: [0.1, 0.1, 1, {L - 0.1}]
group_sizes: {{3: 1}}
sources:
  - {{name: w, area: [1.5, 1.5, {m - 0.5}, {L - 1.5}], initial: {units - units // 2}, route: [east]}}
  - {{name: e, area: [{m + 0.5}, 1.5, {L - 1.5}, {L - 1.5}], initial: {units // 2}, route: [west]}}
"""


def time_ours(sim: Simulation, steps: int, warmup: int = 5) -> float:
    for _ in range(warmup):
        sim.step()
    times = []
    for _ in range(steps):
        t = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3


def time_peer(sim: Simulation, steps: int) -> float | None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import logging

            logging.disable(logging.CRITICAL)  # pysocialforce installs a logger on import
            # ... and creates ./file.log on import: import it from a scratch directory.
            cwd = os.getcwd()
            with tempfile.TemporaryDirectory() as scratch:
                os.chdir(scratch)
                try:
                    import pysocialforce as psf
                finally:
                    os.chdir(cwd)
    except ImportError:
        return None
    state = np.concatenate([sim.people.position, sim.people.velocity, sim.people.target], axis=1)
    groups = {}
    for row, g in enumerate(sim.groups):
        groups.setdefault(int(g), []).append(row)
    obstacles = [(a[0], b[0], a[1], b[1]) for a, b in sim.scenario.wall_segments()]
    peer = psf.Simulator(state, groups=list(groups.values()), obstacles=obstacles)
    peer.step()  # numba compilation
    times = []
    for _ in range(steps):
        t = time.perf_counter()
        peer.step()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 400, 1000, 10000])
    ap.add_argument(
        "--steps", type=int, default=60, help="timed steps per size (fewer for large sizes)"
    )
    ap.add_argument("--json", default=None, help="write the rows as JSON here")
    args = ap.parse_args(argv)
    rows = []
    peer_missing = False
    print(f"{'n':>6} {'simcrowd ms/step':>17} {'PySocialForce ms/step':>22} {'ratio':>7}")
    for n in args.sizes:
        sim = Simulation(parse_scenario(hall_scenario(n), f"<hall {n}>"), seed=0)
        steps = max(5, args.steps if n <= 1000 else args.steps // 4)
        peer = None
        if n <= PEER_MAX_N:
            peer = time_peer(sim, max(3, min(steps, 2000 // max(n // 10, 1))))
            peer_missing = peer_missing or peer is None
        ours = time_ours(sim, steps)
        ratio = peer / ours if peer is not None else None
        rows.append(
            {
                "n": sim.n,
                "ms_per_step": round(ours, 3),
                "peer_ms_per_step": None if peer is None else round(peer, 3),
                "ratio": None if ratio is None else round(ratio, 1),
            }
        )
        print(
            f"{sim.n:>6} {ours:>17.3f} {('-' if peer is None else f'{peer:.2f}'):>22} "
            f"{('-' if ratio is None else f'{ratio:.1f}x'):>7}",
            flush=True,
        )
    if peer_missing:
        print(
            "PySocialForce is not installed (pip install pysocialforce==1.1.2): peer figures missing",
            file=sys.stderr,
        )
    if args.json:
        atomic_write_text(args.json, json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
