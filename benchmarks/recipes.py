"""The recipes the benchmarks' rows start from, and a row's recipe with its overrides.

A recipe here is a mapping of ``key.path`` to value in the keys of ``groupdet train
--recipe`` files: ``model.*`` (``groupdet.nn.DetectorConfig``'s fields and ``ablation``),
``loss.*`` (``LossConfig``), ``optim.*`` (``TrainConfig``'s optimisation fields),
``data.key_every``, ``data.augment.*`` (``AugmentConfig``), ``selection.k`` (``best`` or a
fixed k mode), ``inference.linkage_cut``. The benchmark supplies the data sources of each
fold and the seed; a row's recipe has none.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

from groupdet.augment import AugmentConfig
from groupdet.errors import GroupdetError, did_you_mean
from groupdet.losses import LossConfig
from groupdet.nn.config import ABLATIONS, DetectorConfig
from groupdet.train import TrainConfig

__all__ = ["RECIPES", "RowRecipe", "row_recipe", "KEYS"]

#: The shipped model's recipe without its data (``docs/detector.md``, "The shipped model").
SHIPPED: dict[str, Any] = {
    "model.dim": 32,
    "model.layers": 2,
    "model.heads": 4,
    "loss.bce": 1.0,
    "loss.eig": 0.01,
    "loss.count": 0.01,
    "loss.per_window": True,
    "optim.epochs": 25,
    "optim.lr": 5e-3,
    "optim.batch_size": 8,
    "optim.affinity_prior": 0.05,
    "data.key_every": 3,
    "data.augment.crop": 24,
    "selection.k": "best",
}

#: Recipe name -> its settings (keys left out take their defaults, the paper's).
RECIPES: dict[str, Mapping[str, Any]] = {"shipped": SHIPPED, "paper": {}}

_NOT_OPTIM = ("seed", "loss", "augment", "k_mode", "threads")
#: Keys of a recipe a benchmark row does not set, and who does.
_SET_BY_THE_BENCHMARK = {
    "seed": "the benchmark sets each run's seed (--seeds)",
    "data.train": "the benchmark sets each fold's training sources",
    "data.val": "the benchmark sets the validation sources (--val)",
    "optim.threads": "runs use one thread each",
}


def _keys() -> dict[str, Any]:
    """Every settable key and its constraints (for checking a value given as text)."""
    out: dict[str, Any] = {}
    for f in fields(DetectorConfig):
        if f.init and f.name != "linkage_cut":
            out[f"model.{f.name}"] = DetectorConfig.constraints.get(f.name, [])
    out["model.ablation"] = None
    for f in fields(LossConfig):
        out[f"loss.{f.name}"] = LossConfig.constraints.get(f.name, [])
    for f in fields(TrainConfig):
        if f.name not in _NOT_OPTIM:
            out[f"optim.{f.name}"] = TrainConfig.constraints.get(f.name, [])
    for f in fields(AugmentConfig):
        out[f"data.augment.{f.name}"] = AugmentConfig.constraints.get(f.name, [])
    out["data.key_every"] = None
    out["selection.k"] = None
    out["inference.linkage_cut"] = DetectorConfig.constraints["linkage_cut"]
    return out


#: The keys a row may set.
KEYS = tuple(_keys())


@dataclass(frozen=True)
class RowRecipe:
    """A resolved row recipe: the architecture, the optimisation settings (seed 0, one
    thread; the benchmark sets the seed per run) and how training windows are cut."""

    model: DetectorConfig
    train: TrainConfig
    key_every: int


def _parse(text: str) -> Any:
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null", "best"):
        return None if low != "best" else "best"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text.strip()


def row_recipe(name: str, overrides: Sequence[str] = ()) -> RowRecipe:
    """Recipe ``name`` of :data:`RECIPES` with ``overrides`` (``"key.path=value"``, applied in
    order) resolved into configs.

    Raises:
        ValueError: an unknown recipe or key, a malformed override, or a value a config
            rejects (naming the key).
    """
    if name not in RECIPES:
        raise ValueError(f"recipe {name!r}: {did_you_mean(name, RECIPES, 'recipes:')}")
    settings = dict(RECIPES[name])
    keys = _keys()
    for item in overrides:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq:
            raise ValueError(f"override {item!r}: expected key.path=value")
        if key in _SET_BY_THE_BENCHMARK:
            raise ValueError(f"override {item!r}: {_SET_BY_THE_BENCHMARK[key]}")
        if key not in keys:
            raise ValueError(f"override {item!r}: {did_you_mean(key, keys, 'keys:')}")
        settings[key] = _parse(text)
    by: dict[str, dict[str, Any]] = {"model": {}, "loss": {}, "optim": {}, "augment": {}}
    for key, value in settings.items():
        section, _, rest = key.partition(".")
        if section == "data" and rest.startswith("augment."):
            by["augment"][rest.split(".", 1)[1]] = value
        elif section in ("model", "loss", "optim"):
            by[section][rest] = value
    ablation = by["model"].pop("ablation", "none")
    if ablation not in ("none", *ABLATIONS):
        raise ValueError(
            f"model.ablation: {did_you_mean(str(ablation), ['none', *ABLATIONS], 'ablations:')}"
        )
    k = settings.get("selection.k", "best")
    try:
        model = DetectorConfig(**by["model"]).with_ablation(ablation)
        if "inference.linkage_cut" in settings:
            model = replace(model, linkage_cut=settings["inference.linkage_cut"])
        train = TrainConfig(
            **by["optim"],
            loss=LossConfig(**by["loss"]),
            augment=AugmentConfig(**by["augment"]),
            k_mode=None if k == "best" else k,
            threads=1,
        )
    except (GroupdetError, TypeError) as exc:
        raise ValueError(str(exc)) from None
    key_every = settings.get("data.key_every", 1)
    if not isinstance(key_every, int) or isinstance(key_every, bool) or key_every < 1:
        raise ValueError(f"data.key_every: expected an integer >= 1, got {key_every!r}")
    return RowRecipe(model, train, key_every)
