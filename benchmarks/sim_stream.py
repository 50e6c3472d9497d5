"""Simulated training windows per second: the ``sim:`` source on the fly, against files.

Measures, on the same number of windows:

- the ``sim:`` data source (``simcrowd.datasets.stream``) making one epoch's windows with 1
  and with 2 worker processes (simulate, sense, cut, apply the sensor faults; nothing
  written);
- reading that many windows back from windows files that ``simcrowd generate --formats
  windows`` wrote (``groupdet.datasets.spec.load_samples("windows:DIR")``), after making
  them (the generation is timed too, with 2 workers, as the file route's cost).

The goal: at least 28 simulated windows per second on 2 cores (200,000 windows in 2 hours).
Rates are wall-clock on this machine, and other processes running at the same time slow
them; the 1-worker run (in this process) also reports windows per CPU second, which load
does not change as much.

Usage::

    python -m benchmarks.sim_stream [--windows 400] [--spec-options view=world] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from groupdet.errors import GroupdetError
from groupdet.fileio import atomic_write_text, check_output_file

SCENARIOS = "shipped"
GOAL = 28.0
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
)  # simulated windows per second on 2 cores


def sim_rate(spec: str, workers: int) -> dict:
    """One training draw of ``spec`` with ``workers`` processes: windows, seconds, rate."""
    from groupdet.datasets.spec import parse_data_spec

    src = parse_data_spec(f"{spec}&workers={workers}").source
    c, t = time.process_time(), time.perf_counter()
    samples = src.samples("train", seed=0, epoch=0)
    s, cpu = time.perf_counter() - t, time.process_time() - c
    out = {"windows": len(samples), "seconds": s, "per_s": len(samples) / s}
    if workers == 1:  # made in this process: its CPU time is the work's
        out.update(cpu_seconds=cpu, per_cpu_s=len(samples) / cpu)
    return out


def file_rate(windows: int, work: Path, duration: float) -> dict:
    """Generate world windows files of the shipped scenarios (2 workers) until they hold
    ``windows`` windows, then time reading ``windows`` of them back."""
    from groupdet.datasets.spec import load_samples
    from simcrowd.datasets.generate import generate
    from simcrowd.scenario.catalog import available_scenarios

    names = sorted(available_scenarios())
    out, seeds, made, gen_s = work / "files", 0, 0, 0.0
    while made < windows:
        batch = list(range(seeds, seeds + 2))
        t = time.perf_counter()
        generate(
            names,
            batch,
            out,
            workers=2,
            formats=("windows",),
            duration=duration,
            progress=False,
            randomize=1.0,
        )
        gen_s += time.perf_counter() - t
        seeds += 2
        made = len(load_samples(f"windows:{out / 'windows' / 'world'}"))
    t = time.perf_counter()
    samples = load_samples(f"windows:{out / 'windows' / 'world'}")[:windows]
    read_s = time.perf_counter() - t
    return {
        "windows": len(samples),
        "read_seconds": read_s,
        "read_per_s": len(samples) / read_s,
        "generated_windows": made,
        "generate_seconds": gen_s,
        "generate_per_s": made / gen_s,
        "sequences": seeds * len(names),
        "duration_s": duration,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--windows", type=int, default=400, help="windows per run (default 400)")
    ap.add_argument(
        "--spec-options",
        default="view=world",
        help="options of the sim: spec, KEY=VALUE joined by & (default view=world)",
    )
    ap.add_argument(
        "--file-duration",
        type=float,
        default=60.0,
        help="seconds per generated sequence for the file route (default 60)",
    )
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)
    try:
        if args.windows < 1:
            raise GroupdetError(f"--windows: expected a positive int, got {args.windows}")
        if not args.file_duration > 0:
            raise GroupdetError(f"--file-duration: expected seconds > 0, got {args.file_duration}")
        if args.json:
            check_output_file(args.json, "--json")
        spec = f"sim:{SCENARIOS}?windows={args.windows}&{args.spec_options}"
        from groupdet.datasets.spec import parse_data_spec

        parse_data_spec(spec)  # a bad option is refused before any work
    except GroupdetError as exc:
        print(f"benchmarks.sim_stream: error: {exc}", file=sys.stderr)
        return 2
    for var in THREAD_VARIABLES:  # one thread per worker process (they inherit it)
        os.environ.setdefault(var, "1")
    work = Path(tempfile.mkdtemp(prefix="sim-stream-bench-"))
    try:
        sim_rate(spec.replace(f"windows={args.windows}", "windows=8"), 2)  # start-up, imports
        one, two = sim_rate(spec, 1), sim_rate(spec, 2)
        files = file_rate(args.windows, work, args.file_duration)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    rows = [
        ("sim: on the fly, 1 worker", one["windows"], one["seconds"], one["per_s"]),
        ("sim: on the fly, 2 workers", two["windows"], two["seconds"], two["per_s"]),
        ("windows files, read", files["windows"], files["read_seconds"], files["read_per_s"]),
        (
            "windows files, generate (2 workers)",
            files["generated_windows"],
            files["generate_seconds"],
            files["generate_per_s"],
        ),
    ]
    print(f"spec: {spec}")
    print(f"| {'route':<38} | {'windows':>7} | {'s':>7} | {'windows/s':>9} | {'/ read':>7} |")
    print(f"|{'-' * 40}|{'-' * 9}|{'-' * 9}|{'-' * 11}|{'-' * 9}|")
    for name, n, s, rate in rows:
        ratio = rate / files["read_per_s"]
        print(f"| {name:<38} | {n:7d} | {s:7.2f} | {rate:9.1f} | {ratio:7.3f} |")
    print(
        f"1 worker: {one['per_cpu_s']:.1f} windows per CPU second ({one['cpu_seconds']:.2f} CPU s), "
        f"{2 * one['per_cpu_s']:.1f} windows/s on 2 idle cores at that rate"
    )
    print(
        f"goal: >= {GOAL:g} simulated windows/s on 2 cores: {two['per_s']:.1f} wall-clock with 2 "
        f"workers ({'met' if two['per_s'] >= GOAL else 'not met'} on this machine now); "
        f"2-worker speed-up {two['per_s'] / one['per_s']:.2f}x; "
        f"{math.floor(two['per_s'] * 7200):,} windows in 2 hours at this rate"
    )
    if args.json:
        result = {"spec": spec, "one_worker": one, "two_workers": two, "files": files}
        result["goal_per_s"] = GOAL
        atomic_write_text(args.json, json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
