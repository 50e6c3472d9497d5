"""``groupdet train --recipe FILE``: train the detector as a recipe says.

Example (the shipped model, see ``docs/detector.md`` and ``docs/recipes.md``)::

    benchmarks/make_training_data.sh runs/simdata 2 shipped
    groupdet train --recipe recipes/shipped.yaml --out runs/shipped
    groupdet train --recipe recipes/paper.yaml --set optim.lr=1e-3 --set model.ablation=gat --out runs/gat

Every value a model depends on comes from the recipe (:mod:`groupdet.recipe`); ``--set
key.path=VALUE`` overrides one, checked as the file's values are. The other options say
where and how the run goes, not what is trained. Everything is checked before any work: the
recipe, the overrides, the data files (the error quotes the recipe's ``data.prepare``) and
``--out``, which must not hold an earlier run unless ``--resume`` (continue it, with the same
recipe) or ``--force`` (replace it). ``OUT/best.pt`` is the checkpoint to use; every
checkpoint carries the resolved recipe, and ``OUT/recipe.yaml`` holds it too. A recipe with
``members: N`` trains N networks in ``OUT/member-0`` ... and packs their best checkpoints
into ``OUT/best.pt``.
"""

from __future__ import annotations

import argparse
import shutil
import sys

#: The files of a run in its output folder; any of them there is an earlier run.
RUN_FILES = ("best.pt", "last.pt", "history.json", "recipe.yaml")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--recipe", required=True, metavar="FILE", help="the recipe (YAML; see docs/recipes.md)"
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override one recipe value, e.g. optim.lr=1e-3 or 'data.val=[ucy:zara02]' "
        "(repeatable, applied in order)",
    )
    parser.add_argument(
        "--out", required=True, help="output folder (best.pt, last.pt, history.json, recipe.yaml)"
    )
    again = parser.add_mutually_exclusive_group()
    again.add_argument(
        "--resume", action="store_true", help="continue the run in OUT from its last.pt"
    )
    again.add_argument(
        "--force", action="store_true", help="replace an earlier run in OUT (its files are deleted)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def check_out(out: str, resume: bool, force: bool, recipe) -> list:
    """Check ``--out`` before any work; returns the earlier run's files to delete (``--force``).

    Raises:
        GroupdetError: OUT is not a folder that can be written; it holds an earlier run and
            neither ``--resume`` nor ``--force`` is given; ``--resume`` finds no ``last.pt``,
            or one of another recipe (``optim.epochs`` may differ: a run continues to more).
    """
    from pathlib import Path

    from ..checkpoint import load_checkpoint
    from ..errors import GroupdetError
    from ..fileio import check_output_folder
    from ..recipe import MEMBER_FOLDER, Recipe, RecipeError, load_recipe, recipe_difference

    folder = check_output_folder(out, "--out")
    found = [Path(folder, name) for name in RUN_FILES if Path(folder, name).exists()]
    found += sorted(p for p in Path(folder).glob(MEMBER_FOLDER.format(k="*")) if p.is_dir())
    if resume and recipe.members > 1:
        # a run of several networks: its recipe.yaml, written first, says what it trains
        written = Path(folder, "recipe.yaml")
        if not written.is_file():
            raise GroupdetError(f"--resume: {written}: no such file (no run to continue in {out})")
        stored = load_recipe(written).to_dict()
    elif resume:
        last = Path(folder, "last.pt")
        if not last.is_file():
            raise GroupdetError(f"--resume: {last}: no such file (no run to continue in {out})")
        stored = load_checkpoint(last).recipe
    if resume:
        if stored is None:
            raise GroupdetError(
                f"--resume: {Path(folder, 'last.pt')} holds no recipe (written before recipes); "
                "train it anew in another folder"
            )
        try:  # keys added since the run take their defaults, as the run had them
            stored = Recipe(stored).to_dict()
        except RecipeError:
            pass  # the difference below names what changed
        ours = recipe.to_dict()  # more (or fewer) epochs continue the same run
        stored = {**stored, "optim": {**stored.get("optim", {}), "epochs": ours["optim"]["epochs"]}}
        diff = recipe_difference(stored, ours)
        if diff:
            where = "recipe.yaml" if recipe.members > 1 else "last.pt"
            raise GroupdetError(
                f"--resume: {Path(folder, where)} was trained with another recipe ({diff}); "
                "resume with the same recipe, or use another --out"
            )
        return []
    if found and not force:
        raise GroupdetError(
            f"--out {out}: holds an earlier run ({', '.join(p.name for p in found)}); "
            "--resume continues it, --force replaces it, or choose another folder"
        )
    return found


def run(args: argparse.Namespace) -> int:
    from ..recipe import load_recipe, train_recipe

    recipe = load_recipe(args.recipe).with_overrides(args.set)
    for k in range(recipe.members):  # every member's recipe checks before any work
        recipe.member(k)
    stale = check_out(args.out, args.resume, args.force, recipe)
    recipe.check_data()
    progress = not args.no_progress
    sets = recipe.training_sets(progress=progress)
    val = recipe.val_windows(progress=progress)
    for path in stale:
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()
    argv = sys.argv[2:] if sys.argv[1:2] == ["train"] else sys.argv[1:]
    result = train_recipe(
        recipe,
        args.out,
        resume=args.resume,
        progress=progress,
        provenance={
            "command": "groupdet train " + " ".join(argv),
            "recipe_file": str(args.recipe),
            "overrides": list(args.set),
        },
        train_sets=sets,
        val_windows=val,
    )
    print(
        f"best epoch {result.best_epoch}: val group-match F1@2/3 = {result.best_score:.3f} "
        f"(k from {result.k_mode}); checkpoint {result.best_path}"
    )
    return 0
