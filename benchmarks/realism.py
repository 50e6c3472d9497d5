"""Realism report: simulated crowds against published pedestrian facts, one table per check.

    python -m benchmarks.realism [--part all|physics|hard] [--per-family N] [--json OUT]

1. free walkers' speeds vs the configured N(1.34, 0.26) m/s (clipped to [0.5, 2.2]);
2. mean speed vs density in a uniform corridor vs Weidmann's fundamental diagram;
3. walking groups in the plaza scenario: median distance between members (real scenes
   0.78-0.99 m) and the fraction of pairs walking abreast;
4. 3 persons/m^2 pushing through a door: largest body overlap and wall crossings;
5. hard cases of a group detector at the key frames of ETH/UCY-protocol world windows
   (:func:`simcrowd.datasets.realism.hard_pairs`: pairs closer / farther than 1.5 m, moving
   = at least 0.3 m/s over the last 0.8 s, the same way = both moving and under 45 degrees
   apart), on the three UCY scenes, on ``--per-family`` samples of every scenario family
   (:mod:`simcrowd.datasets.families`, a generator of its own) and on the shipped
   scenarios (seed 100, the first 60 s).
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
    HardPairs,
    abreast_fraction,
    corridor_speed,
    hard_pairs,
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


UCY_SCENES = ("ucy:zara01", "ucy:zara02", "ucy:students03")
#: The families' samples come from a generator of their own (no training or check seed).
FAMILY_STREAM = 20261224
SHIPPED_SEED, SHIPPED_SECONDS = 100, 60.0


def _sim_hard(sc, seed=None, duration=None) -> HardPairs:
    from simcrowd.datasets.io import world_samples

    frames = Simulation(sc, seed).frames(duration)
    return hard_pairs(s.window for s in world_samples(frames, sc.fps, sc.name))


def hard_case_rows(per_family: int) -> list[dict]:
    """One row per UCY scene, scenario family and shipped scenario, and pooled rows."""
    from groupdet.datasets.spec import load_samples
    from simcrowd.datasets.families import FAMILY_NAMES, sample_family
    from simcrowd.scenario import available_scenarios, resolve_scenario

    rows: list[tuple[str, str, HardPairs]] = []
    for spec in UCY_SCENES:
        rows.append(("real", spec, hard_pairs(s.window for s in load_samples(spec))))
    for k, name in enumerate(FAMILY_NAMES):
        rng = np.random.default_rng([FAMILY_STREAM, k])
        total = HardPairs(0, 0, 0, 0, 0, 0, 0)
        for _ in range(per_family):
            total = total + _sim_hard(sample_family(name, rng))
        rows.append(("family", name, total))
    for name in available_scenarios():
        sc = load_scenario(resolve_scenario(name))
        rows.append(("shipped", name, _sim_hard(sc, SHIPPED_SEED, SHIPPED_SECONDS)))
    pooled = {}
    for kind, _, h in rows:
        pooled[kind] = pooled.get(kind, HardPairs(0, 0, 0, 0, 0, 0, 0)) + h
    rows += [(kind, "(pooled)", h) for kind, h in pooled.items()]
    out = []
    for kind, name, h in rows:
        out.append(
            {
                "kind": kind,
                "name": name,
                "key_frames": h.key_frames,
                "people_per_key_frame": h.people / max(h.key_frames, 1),
                "out_pairs": h.out_pairs,
                "out_hard": h.out_hard,
                "out_hard_share": h.out_hard_share,
                "out_hard_of_close": h.out_hard_of_close,
                "out_hard_per_person": h.out_hard_per_person,
                "in_pairs": h.in_pairs,
                "in_far": h.in_far,
                "in_far_share": h.in_far_share,
            }
        )
    return out


def print_hard_cases(rows: list[dict]) -> None:
    print(
        "5. hard cases at key frames (world windows)   key   people  | strangers < 1.5 m, same way:"
        "       | members > 1.5 m"
    )
    print(
        "   kind     name                            frames  /frame | of pairs  of close  per person"
        " | of pairs"
    )
    for r in rows:
        print(
            f"   {r['kind']:8s} {r['name']:30s} {r['key_frames']:6d} {r['people_per_key_frame']:7.1f}"
            f"  | {r['out_hard_share']:.4f}    {r['out_hard_of_close']:.3f}     {r['out_hard_per_person']:.3f}"
            f"      | {r['in_far_share']:.3f}"
        )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    ap.add_argument("--part", choices=("all", "physics", "hard"), default="all")
    ap.add_argument(
        "--per-family", type=int, default=10, help="samples of each family (default 10)"
    )
    args = ap.parse_args(argv)
    if args.per_family < 1:
        ap.error(f"--per-family: expected a whole number >= 1, got {args.per_family}")
    if args.json:
        from groupdet.errors import GroupdetError
        from groupdet.fileio import check_output_file

        try:
            check_output_file(args.json, "--json")
        except GroupdetError as exc:
            ap.error(str(exc))
    report = {}
    if args.part in ("all", "physics"):
        physics(report)
    if args.part in ("all", "hard"):
        report["hard_cases"] = rows = hard_case_rows(args.per_family)
        print_hard_cases(rows)
    if args.json:
        atomic_write_text(args.json, json.dumps(report, indent=2) + "\n")
    return 0


def physics(report: dict) -> None:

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


if __name__ == "__main__":
    sys.exit(main())
