"""``simcrowd nav-eval --policy P [--policy P2 ...] --scenario S --episodes N --seed S --json OUT``.

Runs ``N`` episodes of ``simcrowd/GroupNav-v0`` per policy, the same seeds (``S .. S+N-1``)
for every policy, prints a table of the episode metrics (rates for success, collision,
timeout and out_of_bounds; mean ± std over episodes for the others) and writes them, with every episode's
record, to ``OUT`` as JSON (atomically). Policies: ``straight``, ``social-force``,
``group-sf``, ``mpc``, ``oracle`` (knows the crowd's future: :mod:`simcrowd.nav.oracle`),
``learned``, ``learned:PATH``, ``MODULE:CLASS`` or ``sb3:PATH.zip`` (:mod:`simcrowd.nav.evaluate`;
an ``sb3:`` model is read without unpickling where it can be, and a note says to load only
models you trust). ``--config FILE`` reads the environment's settings from a YAML file of
:class:`~simcrowd.nav.config.NavConfig` fields; the flags given replace its values.
Every argument, the policies, the scenario and the output path are checked before any
episode runs (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--policy",
        action="append",
        required=True,
        metavar="P",
        help="straight, social-force, group-sf, mpc, oracle, learned, learned:PATH, MODULE:CLASS "
        "or sb3:PATH.zip (load only models you trust); a name, oracle or MODULE:CLASS takes "
        "constructor parameters, e.g. 'mpc?horizon=1.5&goal_ends=false'; repeat for more",
    )
    parser.add_argument(
        "--scenario",
        default=None,
        help="navigation scenario file or shipped name (required unless --config names one)",
    )
    parser.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="a YAML file of environment settings (NavConfig fields: scenario, observation, "
        "robot, reward, ...); the flags given replace its values",
    )
    parser.add_argument("--episodes", type=int, required=True, help="episodes per policy")
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="first episode seed (default 0); episode i uses seed + i",
    )
    parser.add_argument(
        "--robot",
        choices=("holonomic", "unicycle"),
        default=None,
        help="robot kinematics (default holonomic, or the config's)",
    )
    parser.add_argument(
        "--observation",
        choices=("ground_truth", "perceived"),
        default=None,
        help="what the policies see (default ground_truth, or the config's); metrics are always "
        "from ground truth",
    )
    parser.add_argument(
        "--discrete", action="store_true", help="the 81 discrete actions instead of continuous ones"
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    parser.add_argument("--json", required=True, metavar="OUT", help="output JSON file")


def _env_options(args: argparse.Namespace) -> dict:
    """The environment's keywords: the flags, over the ``--config`` file's settings when one
    is given (then every setting is listed, as a plain mapping).

    Raises:
        SimcrowdError: no scenario at all, or a bad config file (its line).
    """
    from ..errors import SimcrowdError

    flags = {
        "scenario": args.scenario,
        "observation": args.observation,
        "robot": args.robot,
        "discrete": True if args.discrete else None,
    }
    given = {k: v for k, v in flags.items() if v is not None}
    if args.config is None:
        if args.scenario is None:
            raise SimcrowdError("--scenario: required (or --config FILE naming a scenario)")
        return {
            "scenario": args.scenario,
            "observation": args.observation or "ground_truth",
            "robot": args.robot or "holonomic",
            "discrete": args.discrete,
        }
    from groupdet.errors import ConfigError

    from ..nav.config import load_nav_config

    try:
        cfg = load_nav_config(args.config)
    except FileNotFoundError:
        raise SimcrowdError(f"--config {args.config}: no such file") from None
    except IsADirectoryError:
        raise SimcrowdError(f"--config {args.config}: is a folder") from None
    try:
        return cfg.with_options(**given).to_dict()
    except ConfigError as exc:
        raise SimcrowdError(f"--config {args.config}: {exc}") from None


def run(args: argparse.Namespace) -> int:
    from groupdet.errors import GroupdetError
    from groupdet.fileio import atomic_write_text, check_output_file

    from ..nav.evaluate import (
        aggregate,
        check_policy_spec,
        evaluate,
        load_policy,
        make_env,
        summary_table,
        to_jsonable,
    )
    from ..nav.policies import PolicyError

    # Everything is checked before any episode runs.
    if args.episodes < 1:
        raise PolicyError(f"--episodes: expected an integer >= 1, got {args.episodes}")
    if args.seed < 0:
        raise PolicyError(f"--seed: expected an integer >= 0, got {args.seed}")
    if args.workers < 1:
        raise PolicyError(f"--workers: expected an integer >= 1, got {args.workers}")
    dupes = sorted({p for p in args.policy if args.policy.count(p) > 1})
    if dupes:
        raise PolicyError(f"--policy {dupes[0]} given twice")
    out = Path(args.json)
    try:
        check_output_file(out, "--json")
    except GroupdetError as exc:
        raise PolicyError(str(exc)) from None
    for spec in args.policy:
        check_policy_spec(spec)
    env_kwargs = _env_options(args)
    env = make_env(env_kwargs)  # the scenario and the options, checked by the environment
    try:
        for spec in args.policy:
            policy = load_policy(spec, env, seed=args.seed)
            if spec.startswith("sb3:"):
                from ..nav.sb3 import TRUST_NOTE

                print(f"note: --policy {spec}: {TRUST_NOTE}", file=sys.stderr)
                if getattr(policy, "unpickled", None):
                    print(
                        f"note: --policy {spec}: unpickled the model's "
                        f"{', '.join(policy.unpickled)}",
                        file=sys.stderr,
                    )
    finally:
        env.close()

    print(
        f"simcrowd nav-eval: {env_kwargs['scenario']}, {env_kwargs['robot']}, "
        f"{env_kwargs['observation']}, {len(args.policy)} "
        f"polic{'ies' if len(args.policy) != 1 else 'y'} x {args.episodes} episodes (seeds {args.seed}-{args.seed + args.episodes - 1}), "
        f"{args.workers} worker{'s' if args.workers != 1 else ''}",
        file=sys.stderr,
    )
    start = time.perf_counter()

    def progress(spec, records):
        print(
            f"  {spec}: {len(records)} episodes, {time.perf_counter() - start:.1f} s",
            file=sys.stderr,
        )

    results = evaluate(
        args.policy, env_kwargs, args.episodes, args.seed, workers=args.workers, progress=progress
    )
    summaries = {spec: aggregate(records) for spec, records in results.items()}
    doc = {
        "env": "simcrowd/GroupNav-v0",
        "options": env_kwargs,
        "episodes": args.episodes,
        "seed": args.seed,
        "seeds": list(range(args.seed, args.seed + args.episodes)),
        "policies": {
            spec: {"summary": summaries[spec], "episodes": results[spec]} for spec in args.policy
        },
    }
    atomic_write_text(out, json.dumps(to_jsonable(doc), indent=1, allow_nan=False) + "\n")
    print(summary_table(summaries))
    print(f"\n{time.perf_counter() - start:.1f} s; results {out}", file=sys.stderr)
    return 0
