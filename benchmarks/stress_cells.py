"""Where a model's stress curves lie below a baseline's: every (metric, axis, level) cell.

Reads the ``results.csv`` that ``simcrowd stress ... --out DIR`` writes (or a copy holding
some of its metrics) and, for one model, lists each cell of the chosen metrics in which the
best other model scores higher (mean over the seeds of the cell), with both values in
percent, then one count per metric. A tie within ``--tie`` points at the plan's harshest
level counts as level, as the robustness goals allow.

Usage::

    python -m benchmarks.stress_cells DIR/results.csv [--model pretrained]
        [--metric mAP --metric F1_T2/3] [--tie 1.0]
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path


def behind(
    rows: Sequence[dict[str, str]], model: str, metrics: Sequence[str], tie: float
) -> dict[str, tuple[int, list[tuple[str, int, float, str, float]]]]:
    """Per metric: ``(cells, [(axis, level, model %, best other, its %), ...])``, the cells
    where another model is ahead of ``model`` (at the harshest level of an axis, ahead by
    more than ``tie`` points)."""
    values: dict[tuple[str, str, int], dict[str, list[float]]] = defaultdict(
        lambda: defaultdict(list)
    )
    for r in rows:
        if r["metric"] in metrics:
            values[(r["metric"], r["axis"], int(r["level"]))][r["model"]].append(float(r["value"]))
    harshest = defaultdict(int)
    for _, axis, level in values:
        harshest[axis] = max(harshest[axis], level)
    out = {}
    for metric in metrics:
        cells = sorted(k for k in values if k[0] == metric)
        found = []
        for key in cells:
            mean = {m: 100 * sum(v) / len(v) for m, v in values[key].items()}
            if model not in mean:
                raise ValueError(f"model {model!r} has no score in cell {key}")
            others = [(v, m) for m, v in mean.items() if m != model]
            if not others:
                continue
            best, who = max(others)
            margin = tie if key[2] == harshest[key[1]] else 0.0
            if best > mean[model] + margin:
                found.append((key[1], key[2], mean[model], who, best))
        out[metric] = (len(cells), found)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.stress_cells", description=__doc__)
    parser.add_argument("results", type=Path, help="a stress run's results.csv")
    parser.add_argument("--model", default="pretrained", help="the model to hold against the rest")
    parser.add_argument(
        "--metric", action="append", default=None, help="metric column (repeatable)"
    )
    parser.add_argument("--tie", type=float, default=1.0, help="points; at the harshest level")
    args = parser.parse_args(argv)
    metrics = args.metric or ["mAP", "F1_T2/3"]
    if not args.results.is_file():
        parser.error(f"results: no such file {args.results}")
    if not args.tie >= 0:
        parser.error(f"--tie: expected points >= 0, got {args.tie}")
    with args.results.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"model", "axis", "level", "metric", "value"} <= set(rows[0]):
        parser.error(f"results: {args.results} is not a stress results.csv")
    try:
        found = behind(rows, args.model, metrics, args.tie)
    except ValueError as exc:
        parser.error(str(exc))
    for metric, (cells, cells_behind) in found.items():
        print(
            f"{metric}: {args.model} behind the best other model in {len(cells_behind)} of {cells} cells"
        )
        for axis, level, ours, who, best in cells_behind:
            print(f"  {axis:<16} level {level}  {ours:5.1f} < {best:5.1f} {who}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
