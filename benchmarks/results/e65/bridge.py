"""E65's readings (log E65): the shipped network's affinities grouped by average linkage, as
shipped, and by average linkage followed by bridging merges, ``bridge(h, l)``.

    python -m benchmarks.results.e65.bridge sweep OUT.json
    python -m benchmarks.results.e65.bridge confirm H L RUNS_DIR OUT.json

``sweep``: every (h, l) of the grid on the sweep's sets; ``confirm``: the chosen pair on the
confirmation camera stream and on each UCY scene read by the fold model trained without it
(``RUNS_DIR/R-SCENE/best.pt``, E35's folds). Nothing is trained; each set's affinities are
computed once and grouped by every rule.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from groupdet.clustering import average_linkage, canonical_labels
from groupdet.datasets.spec import load_samples
from groupdet.metrics import GroupingScores
from groupdet.registry import load_grouper
from groupdet.tracks import frame_seconds

SWEEP = (
    "sim:shipped,families?view=camera&windows=1800&workers=2",
    "jrdb:runs/simdata/campus_val",
    "sim:shipped,families?view=world&windows=300&workers=2",
)
CONFIRM = "sim:shipped,families?view=camera&windows=2000&workers=2"
SCENES = ("zara01", "zara02", "students03")
GRID = [(hi, lo) for hi in (0.6, 0.65, 0.7) for lo in (0.35, 0.4, 0.45)]


def bridge(affinity: np.ndarray, cut: float, hi: float | None, lo: float | None) -> np.ndarray:
    """``int64[n]`` labels: average linkage at ``cut``, then while two clusters have a cross
    pair of affinity >= ``hi`` and a mean cross affinity >= ``lo``, the two with the highest
    mean are merged (``hi`` None: average linkage alone; the log's h and l)."""
    labels = average_linkage(affinity, cut)
    if hi is None or len(labels) < 2:
        return labels
    a = np.asarray(affinity, np.float64)
    a = np.clip((a + a.T) / 2, 0.0, 1.0)
    clusters = [list(np.flatnonzero(labels == g)) for g in range(labels.max() + 1)]
    while len(clusters) > 1:
        best, pair = -1.0, None
        for i in range(len(clusters)):
            for j in range(i + 1, len(clusters)):
                cross = a[np.ix_(clusters[i], clusters[j])]
                mean = float(cross.mean())
                if cross.max() >= hi and mean >= lo and mean > best:
                    best, pair = mean, (i, j)
        if pair is None:
            break
        i, j = pair
        clusters[i] = clusters[i] + clusters[j]
        del clusters[j]
    out = np.empty(len(labels), np.int64)
    for g, members in enumerate(clusters):
        out[members] = g
    return canonical_labels(out)


def _affinities(det, windows):
    """Each window as the detector reads it, its affinity and its cut."""
    read = det.read_as(windows)
    raw = det._forward_read(read)
    return [(w, a, det.cut_for(w.units, w.T, frame_seconds(w))) for w, (a, _) in zip(read, raw)]


def _f1(items, groups, hi, lo) -> float:
    scores = GroupingScores()
    for (_, a, cut), g in zip(items, groups):
        scores.add(bridge(a, cut, hi, lo), g)
    return float(scores.summary(labelled_groups_only=True)["group_match"]["2/3"]["f1"])


def _read(det, spec: str, rules) -> dict:
    ws = [s.window for s in load_samples(spec)]
    items = _affinities(det, ws)
    groups = [w.groups for w in ws]
    row = {name: _f1(items, groups, *rule) for name, rule in rules.items()}
    print(spec[:40], "  ".join(f"{k} {v:.4f}" for k, v in row.items()), flush=True)
    return row


def main(argv: list[str]) -> int:
    ref = {"average": (None, None)}
    if argv[0] == "sweep":
        rules = {**ref, **{f"bridge({hi}, {lo})": (hi, lo) for hi, lo in GRID}}
        det = load_grouper("pretrained")
        out = {spec: _read(det, spec, rules) for spec in SWEEP}
        path = argv[1]
    else:
        hi, lo = float(argv[1]), float(argv[2])
        rules = {**ref, f"bridge({hi}, {lo})": (hi, lo)}
        runs, path = Path(argv[3]), argv[4]
        out = {CONFIRM: _read(load_grouper("pretrained"), CONFIRM, rules)}
        for scene in SCENES:
            det = load_grouper(str(runs / f"R-{scene}" / "best.pt"))
            out[f"ucy:{scene}"] = _read(det, f"ucy:{scene}", rules)
    Path(path).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
