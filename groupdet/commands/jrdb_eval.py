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
from pathlib import Path

from ..datasets.jrdb.toolkit import read_toolkit_file
from ..fileio import atomic_write_text, check_output_file
from ..metrics.jrdb import jrdb_group_ap


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--gt", required=True, type=Path, help="ground truth, toolkit format (gt_group.txt)"
    )
    parser.add_argument(
        "--det", required=True, type=Path, help="predictions, toolkit format (det_group.txt)"
    )
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        metavar="OUT",
        help="write the scores (fractions) as JSON",
    )
    parser.add_argument(
        "--single-bin",
        action="store_true",
        help="one bin for everyone (toolkit task_2) instead of G1..G5+ (task_3)",
    )


def run(args: argparse.Namespace) -> int:
    if args.json is not None:
        check_output_file(args.json, "--json")
    gt = read_toolkit_file(args.gt, kind="gt")
    det = read_toolkit_file(args.det, kind="det")
    result = jrdb_group_ap(gt, det, single_bin=args.single_bin)
    print(result.format_table())
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(result.as_dict(), indent=2) + "\n")
    return 0
