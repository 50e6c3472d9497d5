"""What perception costs the hand-made navigation policies, part by part.

    python -m benchmarks.nav_perception [--episodes N] [--seed S] [--scenario NAME ...]
                                        [--policy P ...] [--cell C ...] [--grouper SPEC]
                                        [--workers W] [--json OUT]

On every shipped navigation scene (``simcrowd/scenarios/nav/``, or the ``--scenario`` s
given) and for every policy (``group-sf`` and ``mpc`` by default), the same ``N`` episodes
(seeds ``S .. S+N-1``, holonomic robot) run with ground-truth observations, with perceived
ones (the scene's sensor model, the detector's noise preset, the tracker and ``--grouper``),
and with perceived ones where one part is the truth (``NavConfig.perceived_truth``:
``missed`` people added, ``false`` people dropped, true ``position`` s, true ``velocity``
s, true ``grouping``). The table gives the success rate of each cell and, per part, how
many points of success perceiving it costs (the part's truth cell minus the perceived
cell: positive where the part's error hurts). Rows of ``--json``:
``{"scenario", "policy", "cell", "episodes", "success", "collision", "timeout",
"out_of_bounds"}``.

``--cell`` runs only the cells named (``ground_truth``, ``perceived``, ``"true missed"``,
...). On code without ``perceived_truth`` (before the tracker) only the ground-truth and the
perceived cells run.
"""

from __future__ import annotations

import argparse
import json
import sys

from simcrowd.nav.config import NAV_GROUPER, NAV_KEYS
from simcrowd.nav.env import NAV_SCENARIOS_DIR
from simcrowd.nav.evaluate import evaluate

from .outputs import json_path_ok

PARTS = ("missed", "false", "position", "velocity", "grouping")
OUTCOMES = ("success", "collision", "timeout", "out_of_bounds")


def shipped_scenes() -> list[str]:
    return sorted(p.stem for p in NAV_SCENARIOS_DIR.glob("*.yaml"))


def cells(grouper: str) -> list[tuple[str, dict]]:
    out = [("ground_truth", {"observation": "ground_truth"})]
    out.append(("perceived", {"observation": "perceived", "grouper": grouper}))
    if "perceived_truth" in NAV_KEYS:
        for part in PARTS:
            kw = {"observation": "perceived", "grouper": grouper, "perceived_truth": (part,)}
            out.append((f"true {part}", kw))
    return out


def rates(records: list[dict]) -> dict:
    n = len(records)
    return {k: sum(bool(r.get(k, False)) for r in records) / n for k in OUTCOMES}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--scenario", action="append", default=None)
    ap.add_argument("--policy", action="append", default=None)
    ap.add_argument("--cell", action="append", default=None)
    ap.add_argument("--grouper", default=NAV_GROUPER)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.episodes < 1:
        print(f"error: --episodes: expected a number >= 1, got {args.episodes}", file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"error: --workers: expected a number >= 1, got {args.workers}", file=sys.stderr)
        return 2
    scenes = args.scenario or shipped_scenes()
    for s in scenes:
        if s not in shipped_scenes():
            known = ", ".join(shipped_scenes())
            print(f"error: --scenario {s}: not a shipped nav scene ({known})", file=sys.stderr)
            return 2
    policies = args.policy or ["group-sf", "mpc"]
    from simcrowd.nav.policies import POLICIES

    for p in policies:
        if p not in POLICIES:
            print(f"error: --policy {p}: expected one of {', '.join(POLICIES)}", file=sys.stderr)
            return 2
    if not json_path_ok(args.json):
        return 2
    known = [name for name, _ in cells(args.grouper)]
    for c in args.cell or []:
        if c not in known:
            print(f"error: --cell {c}: expected one of {', '.join(known)}", file=sys.stderr)
            return 2
    chosen = [(n, kw) for n, kw in cells(args.grouper) if not args.cell or n in args.cell]
    rows = []
    names = [name for name, _ in chosen]
    print(f"{args.episodes} episodes per cell, seeds {args.seed}..{args.seed + args.episodes - 1}")
    w = max(len(s) for s in scenes)
    head = f"{'scene':<{w}} {'policy':<9}" + "".join(f" {n:>14}" for n in names)
    print(head, flush=True)
    for scene in scenes:
        for pol in policies:
            got = {}
            for name, kw in chosen:
                res = evaluate([pol], {"scenario": scene, **kw}, args.episodes, args.seed,
                               workers=args.workers)[pol]  # fmt: skip
                got[name] = rates(res)
                rows.append({"scenario": scene, "policy": pol, "cell": name,
                             "episodes": len(res), **got[name]})  # fmt: skip
            line = f"{scene:<{w}} {pol:<9}"
            for name in names:
                line += f" {got[name]['success']:>14.2f}"
            print(line, flush=True)
            if "perceived" not in got:
                continue
            base = got["perceived"]["success"]
            cost = "  ".join(
                f"{n[5:]} {100 * (got[n]['success'] - base):+.0f}"
                for n in names
                if n.startswith("true ")
            )
            line = f"{'':<{w + 10}}"
            if "ground_truth" in got:
                gt = 100 * (got["ground_truth"]["success"] - base)
                line += f" perception costs {gt:+.0f} points;"
            if cost:
                line += f" per part: {cost}"
            print(line, flush=True)
    if args.json:
        from groupdet.fileio import atomic_write_text

        atomic_write_text(args.json, json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
