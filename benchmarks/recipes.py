"""The recipes the benchmarks' rows start from, and a row's recipe with its overrides.

A row names a recipe file of ``recipes/`` (:data:`RECIPES`) and overrides in its own keys,
``key.path=value`` as ``groupdet train --set`` reads them (``docs/recipes.md``): the
architecture, loss, optimisation, window cutting, augmentations, the k rule and the
linkage cut. What a benchmark decides per run is not a row's to set: the training and
validation sources of each fold and the seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from groupdet.errors import did_you_mean
from groupdet.nn.config import DetectorConfig
from groupdet.recipe import Recipe, RecipeError, load_recipe
from groupdet.train import TrainConfig

__all__ = ["RECIPES", "RowRecipe", "base_recipe", "row_recipe"]

ROOT = Path(__file__).resolve().parents[1]

#: Recipe name -> its file: ``shipped`` is how ``groupdet/weights/pretrained.pt`` is made,
#: ``prior-per-window`` the shipped recipe before recency weighting (log E35; most rows start
#: from it), ``paper`` the paper's settings.
RECIPES: dict[str, Path] = {
    "shipped": ROOT / "recipes" / "shipped.yaml",
    "prior-per-window": ROOT / "recipes" / "prior-per-window.yaml",
    "paper": ROOT / "recipes" / "paper.yaml",
}

#: Keys of a recipe a benchmark row does not set, and who does.
SET_BY_THE_BENCHMARK = {
    "seed": "the benchmark sets each run's seed (--seeds)",
    "data.train": "the benchmark sets each fold's training sources",
    "data.val": "the benchmark sets the validation sources (--val)",
    "optim.threads": "runs use one thread each",
}


@dataclass(frozen=True)
class RowRecipe:
    """A resolved row recipe: the architecture (with its linkage cut), the optimisation
    settings (the recipe's seed; the benchmark sets it per run) and how training windows are
    cut (``data.key_every``)."""

    model: DetectorConfig
    train: TrainConfig
    key_every: int


def base_recipe(name: str) -> Recipe:
    """Recipe ``name`` of :data:`RECIPES`, read from its file.

    Raises:
        ValueError: an unknown name (with a hint); a bad file (its ``FILE:LINE``).
    """
    if name not in RECIPES:
        raise ValueError(f"recipe {name!r}: {did_you_mean(name, RECIPES, 'recipes:')}")
    try:
        return load_recipe(RECIPES[name])
    except RecipeError as exc:
        raise ValueError(str(exc)) from None


def row_recipe(name: str, overrides: Sequence[str] = ()) -> RowRecipe:
    """Recipe ``name`` with ``overrides`` (``"key.path=value"``, in order; checked as
    ``groupdet train --set`` checks them), resolved into configs.

    Raises:
        ValueError: an unknown recipe or key, a malformed override, a key the benchmark sets,
            or a value the recipe rejects (naming the override and the key).
    """
    for item in overrides:
        key = str(item).partition("=")[0].strip()
        for taken, why in SET_BY_THE_BENCHMARK.items():
            if key == taken or key.startswith(taken + "."):
                raise ValueError(f"override {item!r}: {why}")
    try:
        recipe = base_recipe(name).with_overrides(list(overrides))
    except RecipeError as exc:
        raise ValueError(str(exc)) from None
    return RowRecipe(recipe.detector_config(), recipe.train_config(), recipe.data["key_every"])
