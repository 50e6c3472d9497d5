"""``simcrowd stress PLAN --model M [--model M2 ...] --out DIR``: degradation curves of group detectors.

``PLAN`` is a stress plan file or a shipped plan's name (``default`` is
``simcrowd/scenarios/stress/default.yaml``, ``jrdb-like`` its axes on the jrdb-like noise; format: :mod:`simcrowd.robustness.plan`). Every (axis, level,
seed) cell is simulated and sensed in process and cached under ``DIR/cells`` (a second run
resumes; a second model reuses the simulation), every model is scored on the same windows
(:mod:`simcrowd.robustness.run`), and ``DIR`` gets ``results.csv`` / ``results.json`` (long
format), ``summary.json`` / ``summary.md`` (:mod:`simcrowd.robustness.summary`, the first
``--model`` the reference) and ``plots/<metric>.png`` (:mod:`simcrowd.robustness.plot`).
Every argument, the plan and the output folder are checked before any work (exit 2): ``DIR``
must be new, empty or an earlier run of the same plan (resumed), unless ``--force``. Ctrl-C
stops at once, keeping the finished cells.
"""

from __future__ import annotations

import argparse
import json
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "plan", help="stress plan YAML file, or a shipped plan's name (default, jrdb-like)"
    )
    parser.add_argument(
        "--model",
        action="append",
        required=True,
        metavar="M",
        help="a model spec (pretrained, baseline:giou, a checkpoint, ...); repeat for more; the first is the reference",
    )
    parser.add_argument(
        "--seeds", default=None, help="seeds in place of the plan's, e.g. 0-2 or 0,5"
    )
    parser.add_argument(
        "--duration", type=float, default=None, help="seconds per cell in place of the plan's"
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    parser.add_argument(
        "--out", required=True, help="output folder (the cache, results, summary and plots)"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into a non-empty --out folder that holds no earlier stress output",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the PNGs")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from groupdet.errors import GroupdetError
    from groupdet.fileio import atomic_write_text, check_output_folder, require_folder
    from groupdet.registry import load_grouper
    from groupdet.workers import Interrupted

    from ..datasets.generate import parse_seeds
    from ..errors import GenerateError
    from ..robustness.plan import MIN_DURATION, StressError, open_plan
    from ..robustness.run import METRIC_LABELS, check_stress_folder, run_stress, write_results
    from ..robustness.summary import markdown_tables, summarize

    # Everything is checked before any work.
    if args.workers < 1:
        raise StressError(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.duration is not None and not args.duration >= MIN_DURATION:
        raise StressError(
            f"--duration: expected at least {MIN_DURATION:g} seconds (one key frame needs 2 s of tracks), got {args.duration:g}"
        )
    seeds = None
    if args.seeds is not None:
        try:
            seeds = parse_seeds(args.seeds)
        except GenerateError as exc:
            raise StressError(str(exc)) from None
    dupes = sorted({m for m in args.model if args.model.count(m) > 1})
    if dupes:
        raise StressError(f"--model {dupes[0]} given twice")
    try:  # writable, not under a file; the folder above must exist (a typo is not made a tree)
        require_folder(check_output_folder(args.out, "--out"), "--out")
    except GroupdetError as exc:
        raise StressError(str(exc)) from None
    plan = open_plan(args.plan).with_overrides(seeds, args.duration)
    out = Path(args.out) if args.force else check_stress_folder(args.out, plan, "--out")
    groupers = {}
    for spec in args.model:
        try:
            groupers[spec] = load_grouper(spec)
        except (GroupdetError, FileNotFoundError) as exc:
            raise StressError(f"--model {spec}: {exc}") from None

    cells = len(plan.cells())
    print(
        f"simcrowd stress: plan {plan.name} ({plan.path}): {len(plan.axes)} axes, {cells} cells "
        f"({plan.scenario.name}, {plan.duration:g} s, seeds {','.join(map(str, plan.seeds))}), "
        f"{len(args.model)} model{'s' if len(args.model) != 1 else ''}, {args.workers} worker{'s' if args.workers != 1 else ''}",
        file=sys.stderr,
    )
    try:
        result = run_stress(
            plan,
            args.model,
            out,
            workers=args.workers,
            progress=not args.no_progress,
            groupers=groupers,
        )
    except Interrupted as stop:
        print(
            f"simcrowd stress: stopped with {stop.finished} of {stop.total} cells finished, kept "
            f"in {out}/cells; run the same command again to resume",
            file=sys.stderr,
        )
        raise
    csv_path, _ = write_results(out, plan, args.model, result.rows)
    summary = summarize(result.rows, args.model, [a.name for a in plan.axes], list(METRIC_LABELS))
    summary["plan"] = plan.to_dict()
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    table = markdown_tables(summary, labels=METRIC_LABELS)
    atomic_write_text(out / "summary.md", table + "\n")
    if not args.no_plots:
        from ..robustness.plot import plot_all

        plot_all(result.rows, plan.to_dict(), args.model, METRIC_LABELS, out / "plots")
    print(table)
    print(
        f"\n{result.made} cells made, {result.reused} reused, {result.wall:.1f} s; results {csv_path}",
        file=sys.stderr,
    )
    return 0
