"""``simcrowd run SCENARIO --seed S [--duration SEC] --out DIR``: simulate and write a run folder.

``SCENARIO`` is a YAML file or the name of a shipped scenario (``campus`` finds
``scenarios/campus.yaml``).

Writes ``states.csv`` (+ ``robot.csv``), the ETH/UCY export (``obsmat.txt``, ``groups.txt``,
``export_ids.csv``), ``scenario.yaml`` and ``run.json`` (formats: :mod:`simcrowd.io`). The
scenario is validated before anything is written; every file appears only when complete.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..cli import UserError


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="scenario YAML file, or the name of a shipped one (campus, plaza, ...)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the scenario's)")
    parser.add_argument("--duration", type=float, default=None, help="seconds to simulate (default: the scenario's)")
    parser.add_argument("--out", required=True, help="output folder (created if missing)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def scenario_path_or_fail(spec: str) -> Path:
    """The file of scenario ``spec`` (a path, or a shipped scenario's name such as
    ``campus``); an unknown one is a :class:`UserError` listing the shipped scenarios."""
    from ..scenario import ScenarioNotFoundError, resolve_scenario

    try:
        return resolve_scenario(spec)
    except ScenarioNotFoundError as exc:
        raise UserError(str(exc)) from None


def load_or_fail(spec: str):
    """Load a scenario (a file or a shipped scenario's name); a missing or invalid one is a
    :class:`UserError` (exit code 2). ``Scenario.path`` is the file it came from."""
    from ..scenario import ScenarioError, load_scenario

    path = scenario_path_or_fail(spec)
    try:
        return load_scenario(path)
    except IsADirectoryError:
        raise UserError(f"{path}: is a folder, expected a scenario YAML file") from None
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except ScenarioError as exc:
        raise UserError(str(exc)) from None


def run(args) -> int:
    from ..io import EthUcyWriter, StatesWriter, atomic_write_text
    from ..simulation import Simulation

    scenario = load_or_fail(args.scenario)
    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed: expected a non-negative integer, got {args.seed}")
    if args.duration is not None and not args.duration > 0:
        raise UserError(f"--duration: expected a positive number of seconds, got {args.duration}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    sim = Simulation(scenario, args.seed)
    out.mkdir(parents=True, exist_ok=True)
    states = StatesWriter(out, robot=scenario.robot is not None)
    eth = EthUcyWriter(out, scenario.fps)
    n_frames = 0
    try:
        for frame in sim.frames(args.duration, progress=not args.no_progress):
            states.write(frame)
            eth.write(frame)
            n_frames += 1
    except BaseException:
        states.abort()
        raise
    states.commit()
    eth.commit()
    shutil.copyfile(scenario.path, out / ".scenario.yaml.tmp")
    (out / ".scenario.yaml.tmp").replace(out / "scenario.yaml")
    meta = {"scenario": scenario.name, "seed": sim.seed, "duration": sim.time, "fps": scenario.fps,
            "dt": scenario.dt, "frames": n_frames, "people": sim.people.issued}
    atomic_write_text(out / "run.json", json.dumps(meta, indent=2) + "\n")
    print(f"simcrowd run: {scenario.name}, seed {sim.seed}: {n_frames} frames, {sim.people.issued} people -> {out}")
    return 0
