"""Realism report: simulated crowds against published pedestrian facts, one table per check.

    python -m benchmarks.realism [--json OUT]

1. free walkers' speeds vs the configured N(1.34, 0.26) m/s (clipped to [0.5, 2.2]);
2. mean speed vs density in a uniform corridor vs Weidmann's fundamental diagram;
3. walking groups in the plaza scenario: median distance between members (real scenes
   0.78-0.99 m) and the fraction of pairs walking abreast;
4. 3 persons/m^2 pushing through a door: largest body overlap and wall crossings.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from groupdet.fileio import atomic_write_text
from simcrowd.crowd.simulation import Simulation
from simcrowd.datasets.realism import (
    abreast_fraction,
    corridor_speed,
    max_overlap,
    member_distances,
    wall_crossings,
    weidmann_speed,
)
from simcrowd.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]


def free_speeds(seed: int = 0) -> dict:
    sc = parse_scenario("""name: free
duration: 10
world: {bounds: [0, 0, 120, 60]}
sinks: {east: [118, 1, 120, 59]}
group_sizes: {1: 1}
sources: [{name: w, area: [1, 1, 60, 59], initial: 300, route: [east]}]
""")
    sim = Simulation(sc, seed)
    want = np.clip(np.random.default_rng(1).normal(1.34, 0.26, 200_000), 0.5, 2.2)
    f = list(sim.frames(6))[-1]
    v = np.linalg.norm(f.velocity, axis=1)
    return {
        "n": int(f.n),
        "mean": float(v.mean()),
        "std": float(v.std()),
        "ref_mean": float(want.mean()),
        "ref_std": float(want.std()),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    report = {}

    fs = free_speeds()
    report["free_speed"] = fs
    print("1. free walkers' speed (m/s)      simcrowd   configured   ratio")
    print(
        f"   mean                            {fs['mean']:.3f}      {fs['ref_mean']:.3f}       {fs['mean'] / fs['ref_mean']:.2f}"
    )
    print(
        f"   std                             {fs['std']:.3f}      {fs['ref_std']:.3f}       {fs['std'] / fs['ref_std']:.2f}"
    )

    print("2. corridor speed vs density      density  simcrowd  Weidmann  ratio")
    rows = []
    for rho in (0.5, 1.0, 1.5, 2.0, 2.5):
        v, measured = corridor_speed(rho)
        w = weidmann_speed(measured)
        rows.append({"density": measured, "speed": v, "weidmann": w, "ratio": v / w})
        print(
            f"                                   {measured:5.2f}    {v:.3f}     {w:.3f}    {v / w:.2f}"
        )
    report["fundamental_diagram"] = rows

    sc = load_scenario(ROOT / "simcrowd" / "scenarios" / "plaza.yaml")
    frames = list(Simulation(sc, 1).frames(90))
    d = member_distances(frames)
    frac, n = abreast_fraction(frames)
    report["groups"] = {
        "median_member_distance": float(np.median(d)),
        "pairs_abreast": float(frac),
        "pair_samples": int(n),
    }
    print("3. plaza walking groups           simcrowd   real scenes")
    print(f"   median member distance (m)      {np.median(d):.3f}      0.78-0.99")
    print(
        f"   pairs abreast (>= 60 deg)       {frac:.2f}       (Moussaid 2010: most pairs at low density)"
    )

    dense = parse_scenario("""name: dense
duration: 10
world:
  bounds: [0, 0, 8, 6]
  walls: [[[0, 0], [8, 0], [8, 6], [0, 6], [0, 0]], [[4, 0], [4, 2.5]], [[4, 3.5], [4, 6]]]
sinks: {out: [7, 2.6, 7.9, 3.4]}
group_sizes: {1: 1}
""")
    sim = Simulation(dense, 0)
    g = np.stack(np.meshgrid(np.arange(0.3, 3.8, 0.53), np.arange(0.3, 5.8, 0.53)), -1).reshape(
        -1, 2
    )
    for p in g:
        sim.add_unit(p[None], ("out",))
    density = sim.n / 24.0
    fr = list(sim.frames(10))
    ov = max(max_overlap(f) for f in fr)
    cr = wall_crossings(fr, dense)
    report["dense"] = {"density": density, "max_overlap_m": ov, "wall_crossings": int(cr)}
    print(
        f"4. {density:.1f} persons/m^2 through a door: max overlap {ov * 100:.1f} cm (limit 5), wall crossings {cr}"
    )
    if args.json:
        atomic_write_text(args.json, json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
