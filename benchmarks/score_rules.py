"""Score rules on simulated validation windows: JRDB-Act mAP per rule, and how well each
grouping confidence says that a predicted group is right.

    python -m benchmarks.score_rules [--model SPEC] [--seeds 700,701] [--duration 30] [--json OUT]

The windows are simulated here, never those of a check suite or a stress plan: the campus
and plaza scenarios, each seed (default 700 and 701, outside the stress plans' 0-2 and the
checks' 0-10), ``--duration`` seconds, under the clean, jrdb-like and harsh presets.

1. **mAP per rule**: the model with each rule of ``groupdet.scoring.SCORE_RULES`` (model
   spec ``#score=RULE``; baselines keep their product) on the tracker's boxes of every set,
   one row per set, the mean and the number of sets on which the rule beats ``product``.
2. **Is the group right?** On the ground-truth boxes of the clean sets, every predicted
   group: right when its members are exactly one ground-truth group (or one person alone).
   For ``group_confidence`` and the mean ``person_confidence`` of its members: the share of
   right groups per fifth of the confidence range, the expected calibration error (ECE,
   five bins) and the AUC of right against wrong groups.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from groupdet.evaluate import evaluate
from groupdet.fileio import atomic_write_text, check_output_file
from groupdet.registry import load_grouper
from groupdet.scoring import SCORE_RULES, group_confidence, person_confidence
from simcrowd.datasets.record import simulate_and_sense
from simcrowd.scenario import open_scenario
from simcrowd.sensors import recording_samples

SCENES = ("campus", "plaza")
PRESETS = ("clean", "jrdb-like", "harsh")


def _runs(seeds: list[int], duration: float):
    for scene in SCENES:
        for noise in PRESETS:
            for seed in seeds:
                run = simulate_and_sense(open_scenario(scene), seed, duration, noise=noise)
                yield f"{scene}/{noise}/{seed}", noise, run.recording


def group_reliability(grouper, windows) -> dict:
    """Per predicted group: its ``group_confidence``, the mean ``person_confidence`` of its
    members and whether it is exactly a ground-truth group; summarised per confidence."""
    conf, mean_person, right = [], [], []
    for w, p in zip(windows, grouper.predict_many(windows)):
        truth = np.asarray(w.groups)
        q = group_confidence(p.affinity, p.labels)
        pc = person_confidence(p.affinity, p.labels)
        for k in np.unique(p.labels):
            m = p.labels == k
            ids = truth[m]
            ok = (
                bool(m.sum() == 1)
                if ids[0] < 0
                else bool((ids == ids[0]).all() and (truth == ids[0]).sum() == m.sum())
            )
            conf.append(float(q[m][0]))
            mean_person.append(float(pc[m].mean()))
            right.append(ok)
    right_a = np.asarray(right, bool)
    out = {"groups": len(right)}
    for name, c in (("group_confidence", conf), ("mean_person_confidence", mean_person)):
        c = np.asarray(c)
        bins = np.clip((c * 5).astype(int), 0, 4)
        rows = [
            {
                "bin": [b / 5, (b + 1) / 5],
                "groups": int((bins == b).sum()),
                "confidence": float(c[bins == b].mean()),
                "right": float(right_a[bins == b].mean()),
            }
            for b in range(5)
            if (bins == b).any()
        ]
        ece = sum(abs(r["right"] - r["confidence"]) * r["groups"] for r in rows) / max(len(c), 1)
        pos, neg = c[right_a], c[~right_a]
        auc = (
            float(
                (np.sum(pos[:, None] > neg[None, :]) + 0.5 * np.sum(pos[:, None] == neg[None, :]))
                / (len(pos) * len(neg))
            )
            if len(pos) and len(neg)
            else None
        )
        out[name] = {"bins": rows, "ece": float(ece), "auc_right_vs_wrong": auc}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="pretrained", help="a learned model spec (no #score=)")
    ap.add_argument("--seeds", default="700,701", help="comma-separated world seeds")
    ap.add_argument("--duration", type=float, default=30.0, help="seconds per set (> 0)")
    ap.add_argument("--json", default=None, metavar="OUT")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
        if any(s < 0 for s in seeds):
            raise ValueError
    except ValueError:
        ap.error(f"--seeds: expected comma-separated integers >= 0, got {args.seeds!r}")
    if not args.duration > 0:
        ap.error(f"--duration: expected a number > 0, got {args.duration:g}")
    if "#score=" in args.model:
        ap.error("--model: give the model without #score=; every rule is run")
    out = check_output_file(args.json, "--json") if args.json else None
    specs = [args.model if r == "product" else f"{args.model}#score={r}" for r in SCORE_RULES]
    groupers = {s: load_grouper(s) for s in specs}

    maps: dict[str, list[float]] = {s: [] for s in specs}
    names, clean_windows = [], []
    for name, noise, rec in _runs(seeds, args.duration):
        names.append(name)
        samples = recording_samples(rec, "detections")
        for s, g in groupers.items():
            r = evaluate(samples, g, progress=False, box_source="detections")
            maps[s].append(100 * r.jrdb["mAP"])
        if noise == "clean":
            clean_windows += [s.window for s in recording_samples(rec, "gt")]
    print("1. JRDB-Act mAP (%) on the tracker's boxes, per score rule")
    print("| set | " + " | ".join(f"`{s}`" for s in specs) + " |")
    print("|---|" + "---:|" * len(specs))
    for i, name in enumerate(names):
        print(f"| {name} | " + " | ".join(f"{maps[s][i]:.1f}" for s in specs) + " |")
    print("| mean | " + " | ".join(f"{np.mean(maps[s]):.2f}" for s in specs) + " |")
    base = np.asarray(maps[specs[0]])
    above = {s: int((np.asarray(maps[s]) > base + 1e-9).sum()) for s in specs}
    print(
        "| sets above product | " + " | ".join(f"{above[s]} / {len(names)}" for s in specs) + " |"
    )
    rel = group_reliability(groupers[specs[0]], clean_windows)
    print(f"2. is the predicted group right? {rel['groups']} groups, ground-truth boxes, clean")
    for name in ("group_confidence", "mean_person_confidence"):
        r = rel[name]
        bins = "  ".join(
            f"[{b['bin'][0]:.1f}, {b['bin'][1]:.1f}): {b['groups']} at {b['confidence']:.2f}, "
            f"{b['right']:.2f} right"
            for b in r["bins"]
        )
        auc = "-" if r["auc_right_vs_wrong"] is None else f"{r['auc_right_vs_wrong']:.3f}"
        print(f"   {name}: ECE {r['ece']:.3f}, AUC {auc}; {bins}")
    if out is not None:
        report = {"sets": names, "map": maps, "above_product": above, "reliability": rel}
        atomic_write_text(out, json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
