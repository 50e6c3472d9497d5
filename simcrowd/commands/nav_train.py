"""``simcrowd nav-train --recipe FILE --out DIR [--resume] [--no-progress]``.

Trains the learned navigation policy of a recipe (:mod:`simcrowd.nav.recipe`,
:mod:`simcrowd.nav.training`): behaviour cloning from a hand-made policy, then PPO; writes
``DIR/policy.pt`` (``simcrowd nav-eval --policy learned:DIR/policy.pt``), ``DIR/curve.png``,
``DIR/eval.json``, ``DIR/log.jsonl``, ``DIR/recipe.yaml`` and a checkpoint per stage and
iteration in ``DIR/checkpoints/``. The recipe, its scenes and the output folder are checked
before any work (exit 2): ``DIR`` must be new or empty, or, with ``--resume``, a run of the
same recipe, which then continues from its last checkpoint. Ctrl-C keeps the last checkpoint.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--recipe", required=True, metavar="FILE", help="a navigation recipe (YAML)"
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="the run folder")
    parser.add_argument(
        "--resume", action="store_true", help="continue the run in DIR from its last checkpoint"
    )
    parser.add_argument("--no-progress", action="store_true", help="print no progress lines")


def check(args: argparse.Namespace):
    """The recipe, after every check that needs no training (exit 2 on failure).

    Raises:
        NavRecipeError, SimcrowdError, GroupdetError: one line naming the flag or the file.
    """
    import importlib.util

    from groupdet.fileio import check_output_folder

    from ..errors import SimcrowdError
    from ..nav.recipe import load_nav_recipe, nav_recipe_from_text
    from ..nav.training import RUN_MARKER, is_run_folder

    recipe = load_nav_recipe(args.recipe)
    out = Path(args.out)
    check_output_folder(out, "--out", ours=is_run_folder)
    if is_run_folder(out):
        if not args.resume:
            raise SimcrowdError(
                f"--out {out}: holds a nav-train run; add --resume to continue it, or name "
                "another folder"
            )
        stored = nav_recipe_from_text((out / RUN_MARKER).read_text(encoding="utf-8"))
        if stored != recipe:
            raise SimcrowdError(
                f"--resume: {out / RUN_MARKER} is another recipe than {args.recipe}; resume "
                "with the recipe the run started with"
            )
    elif args.resume:
        raise SimcrowdError(f"--resume: {out} holds no nav-train run to resume")
    if recipe["ppo"]["timesteps"] and importlib.util.find_spec("stable_baselines3") is None:
        raise SimcrowdError(
            "ppo.timesteps > 0 needs stable-baselines3 (pip install 'simcrowd-groupdet[rl]')"
        )
    from ..nav.env import GroupNavEnv

    for i, scene in enumerate(recipe["scenes"]):
        try:
            GroupNavEnv(recipe.nav_config(scene)).close()
        except SimcrowdError as exc:
            raise SimcrowdError(f"{args.recipe}: scenes[{i}]: {exc}") from None
    return recipe


def run(args: argparse.Namespace) -> int:
    recipe = check(args)
    from ..nav.training import train_policy

    try:
        result = train_policy(recipe, args.out, resume=args.resume, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(
            f"nav-train: interrupted; the last checkpoint is kept in {Path(args.out) / 'checkpoints'}"
            f" (continue with --resume)",
            file=sys.stderr,
        )
        raise
    print(f"policy {result['policy']}")
    print(f"learning curve {result['curve']}")
    for scene, summary in result["eval"].items():
        s, c = summary["success"], summary["collision"]
        print(
            f"eval {scene}: success {s['rate']:.2f} ({s['count']}/{s['n']}), collision {c['rate']:.2f}"
        )
    print(f"{result['seconds']:.0f} s", file=sys.stderr)
    return 0
