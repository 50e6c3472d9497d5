"""``groupdet jrdb-eval``: score JRDB-Act toolkit files with the G1..G5+ metric.

Example::

    groupdet jrdb-eval --gt gt_group.txt --det det_group.txt --json scores.json

prints AP per GT group-size bin and the mAP in percent (as papers report them) with the
number of GT people per bin, and with ``--json`` writes the fractions
``{"G1": .., ..., "G5+": .., "mAP": ..}`` (null for a bin without GT).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from ..datasets.toolkit import atomic_write_text, read_toolkit_file
from ..metrics.jrdb import JRDBResult, jrdb_group_ap


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--gt", required=True, type=Path, help="ground truth, toolkit format (gt_group.txt)")
    parser.add_argument("--det", required=True, type=Path, help="predictions, toolkit format (det_group.txt)")
    parser.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the scores (fractions) as JSON")
    parser.add_argument(
        "--single-bin", action="store_true", help="one bin for everyone (toolkit task_2) instead of G1..G5+ (task_3)"
    )


def format_table(result: JRDBResult) -> str:
    """The result as a text table: AP in percent per bin and mAP, GT people per bin."""
    names = list(result.ap)
    width = 7

    def pct(v: float) -> str:
        return "-" if math.isnan(v) else f"{100.0 * v:.1f}"

    head = " " * 10 + "".join(f"{n:>{width}}" for n in names + ["mAP"])
    ap = f"{'AP (%)':<10}" + "".join(f"{pct(result.ap[n]):>{width}}" for n in names) + f"{pct(result.mAP):>{width}}"
    gt = f"{'GT people':<10}" + "".join(f"{result.positives[n]:>{width}}" for n in names)
    pred = f"{'predicted':<10}" + "".join(f"{result.predictions[n]:>{width}}" for n in names)
    return "\n".join([head, ap, gt, pred, f"key frames: {result.frames}, dropped (matched, wrong group): {result.dropped}"])


def run(args: argparse.Namespace) -> int:
    gt = read_toolkit_file(args.gt, kind="gt")
    det = read_toolkit_file(args.det, kind="det")
    result = jrdb_group_ap(gt, det, single_bin=args.single_bin)
    print(format_table(result))
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(result.as_dict(), indent=2) + "\n")
    return 0
