"""``simcrowd run SCENARIO --seed S [--duration SEC] --out DIR``: simulate and write a run folder.

``SCENARIO`` is a YAML file or the name of a shipped scenario (``campus`` finds
``simcrowd/scenarios/campus.yaml``).

Writes ``states.csv`` (+ ``robot.csv``), the ETH/UCY export (``obsmat.txt``, ``groups.txt``,
``export_ids.csv``), ``scenario.yaml`` (with ``--group-spacing-scale X`` its
``group_spacing`` is the scaled one) and ``run.json`` (:func:`simcrowd.datasets.io.write_run`). The
scenario is validated before anything is written; every file appears only when complete.
A second run into the same ``--out`` replaces its files; a non-empty ``--out`` that holds no
run folder's file is refused before any work unless ``--force``.
"""

from __future__ import annotations

from ..errors import SimcrowdError


def add_arguments(parser) -> None:
    parser.add_argument(
        "scenario", help="scenario YAML file, or the name of a shipped one (campus, plaza, ...)"
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="random seed (default: the scenario's)"
    )
    parser.add_argument(
        "--duration", type=float, default=None, help="seconds to simulate (default: the scenario's)"
    )
    parser.add_argument("--out", required=True, help="output folder (created if missing)")
    parser.add_argument(
        "--group-spacing-scale",
        type=float,
        default=1.0,
        metavar="X",
        help="multiply the scenario's group_spacing by X (simcrowd calibrate fits it; default 1)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into a non-empty --out folder that holds no earlier run",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


#: The files of a run folder (:func:`simcrowd.datasets.io.write_run`).
RUN_FILES = (
    "run.json",
    "states.csv",
    "robot.csv",
    "scenario.yaml",
    "obsmat.txt",
    "groups.txt",
    "export_ids.csv",
)


def _run_folder(folder) -> bool:
    """Whether ``folder`` holds an earlier run (a file of one, or only the hidden temporary
    files an interrupted run leaves): a second run replaces it."""
    names = [p.name for p in folder.iterdir()]
    return any(n in RUN_FILES for n in names) or all(n.startswith(".") for n in names)


def run(args) -> int:
    from groupdet.fileio import check_output_folder

    from ..datasets.calibrate import scale_group_spacing
    from ..datasets.io import write_run
    from ..scenario import open_scenario
    from ..scenario.limits import output_budget

    scenario = scale_group_spacing(open_scenario(args.scenario), args.group_spacing_scale)
    if args.seed is not None and args.seed < 0:
        raise SimcrowdError(f"--seed: expected a non-negative integer, got {args.seed}")
    if args.duration is not None and not args.duration > 0:
        raise SimcrowdError(
            f"--duration: expected a positive number of seconds, got {args.duration}"
        )
    problem = output_budget(scenario, args.duration, args.out)  # before any work
    if problem:
        raise SimcrowdError(problem)
    out = check_output_folder(args.out, "--out", ours=_run_folder, force=args.force)
    meta = write_run(out, scenario, args.seed, args.duration, progress=not args.no_progress)
    print(
        f"simcrowd run: {scenario.name}, seed {meta['seed']}: {meta['frames']} frames, {meta['people']} people -> {out}"
    )
    return 0
