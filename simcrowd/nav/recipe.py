"""Training recipes of the learned navigation policy (``simcrowd nav-train --recipe FILE``).

A recipe is a YAML file (``recipes/nav-shipped.yaml`` makes the shipped policy); every key may
be left out and then takes its default (:data:`SCHEMA`, ``docs/navigation-policies.md``):

- ``nav``: the environment, the fields of :class:`~simcrowd.nav.config.NavConfig` (its
  ``scenario`` is replaced by each of ``scenes``);
- ``scenes``: the navigation scenes trained on (shipped names or files), in the order the
  vectorised environments take them (env ``i`` runs ``scenes[i % len(scenes)]``);
- ``model``: the network's sizes (:class:`~simcrowd.nav.learned.NetConfig`) and
  ``log_std_init``, the log of PPO's initial action standard deviation (m/s), and
  ``residual`` (``none``, ``mpc`` or ``group-sf``: the network corrects that policy's action,
  starting from zero, :class:`~simcrowd.nav.learned.NetConfig`);
- ``bc``: behaviour cloning: the ``expert`` (``mpc``, ``group-sf`` or ``oracle``, the planner
  that reads the simulator's future, :mod:`simcrowd.nav.oracle`), ``episodes`` per scene
  and round, ``dagger_rounds`` (after the expert's own episodes, rounds in which the network
  drives and the expert labels every step), ``epochs``, ``lr``, ``batch_size``,
  ``value_weight`` (the critic is fitted to the discounted returns too);
- ``ppo``: stable-baselines3 PPO after the warm start: ``timesteps`` in all, split into
  ``iterations`` (a checkpoint after each), ``n_envs``, ``vec`` (``dummy`` or ``subproc``),
  ``n_steps``, ``batch_size``, ``epochs``, ``lr``, ``gamma``, ``gae_lambda``, ``clip_range``,
  ``ent_coef``, ``vf_coef``, ``max_grad_norm``;
- ``eval``: ``episodes`` per scene on the evaluation seeds ``seed .. seed + episodes - 1``
  (``seed`` 0: the seeds ``simcrowd nav-eval`` uses by default);
- ``validate``: model selection on validation seeds (``seed`` >= :data:`VALIDATION_SEED_FLOOR`,
  apart from the eval seeds): with ``episodes`` > 0, the warm start and every ``every``-th PPO
  iteration (and the last) drive ``episodes`` per scene, and the policy is the one with the
  highest mean success over the scenes (then the fewest collisions, then the later);
- ``seed``: seeds the network's initialisation and the training seeds.

Seeds: training episodes use seeds of their own streams, all >= :data:`TRAIN_SEED_FLOOR`
(:func:`bc_seed`, :func:`ppo_seed`); evaluation seeds must lie below it, so no evaluation
episode is a training episode. Errors read ``FILE:LINE: key.path: message``
(:class:`NavRecipeError`) with a "did you mean" for a misspelt key.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from groupdet.errors import ConfigError
from groupdet.params import STRING, Interval, Options, check_keys, check_value
from groupdet.yamlio import LocatedError, dump_yaml, load_yaml

from .config import NAV_KEYS, NavConfig

__all__ = [
    "NavRecipe",
    "NavRecipeError",
    "SCHEMA",
    "TRAIN_SEED_FLOOR",
    "VALIDATION_SEED_FLOOR",
    "bc_seed",
    "ppo_seed",
    "load_nav_recipe",
    "nav_recipe_from_text",
]

#: Every training seed is at least this; evaluation seeds lie below it.
TRAIN_SEED_FLOOR = 1_000_000
#: Validation seeds are at least this (above nav-eval's evaluation seeds 0 ..).
VALIDATION_SEED_FLOOR = 100_000
_POS = Interval(float, 0, None, closed="neither")
_COUNT = Interval(int, 1, None)
_FRACTION = Interval(float, 0, 1)

#: ``{section: {key: (constraints, default)}}``; ``nav`` and ``scenes`` are read apart.
SCHEMA: dict[str, dict[str, tuple[tuple, Any]]] = {
    "model": {
        "d_model": ((Interval(int, 8, 1024),), 64),
        "heads": ((Interval(int, 1, 64),), 4),
        "layers": ((Interval(int, 1, 8),), 2),
        "log_std_init": ((Interval(float, -5, 1),), -1.0),
        "residual": ((Options("none", "mpc", "group-sf"),), "none"),
    },
    "bc": {
        "expert": ((Options("mpc", "group-sf", "oracle"),), "mpc"),
        "episodes": ((Interval(int, 0, None),), 20),
        "dagger_rounds": ((Interval(int, 0, 20),), 2),
        "epochs": ((Interval(int, 0, None),), 20),
        "lr": ((_POS,), 1e-3),
        "batch_size": ((_COUNT,), 256),
        "value_weight": ((Interval(float, 0, None),), 0.5),
    },
    "ppo": {
        "timesteps": ((Interval(int, 0, None),), 100_000),
        "iterations": ((_COUNT,), 10),
        "n_envs": ((Interval(int, 1, 256),), 4),
        "vec": ((Options("dummy", "subproc"),), "dummy"),
        "n_steps": ((Interval(int, 2, None),), 128),
        "batch_size": ((Interval(int, 2, None),), 128),
        "epochs": ((_COUNT,), 4),
        "lr": ((_POS,), 1e-4),
        "gamma": ((_FRACTION,), 0.99),
        "gae_lambda": ((_FRACTION,), 0.95),
        "clip_range": ((_POS,), 0.2),
        "ent_coef": ((Interval(float, 0, None),), 0.0),
        "vf_coef": ((Interval(float, 0, None),), 0.5),
        "max_grad_norm": ((_POS,), 0.5),
    },
    "eval": {
        "episodes": ((Interval(int, 0, None),), 20),
        "seed": ((Interval(int, 0, TRAIN_SEED_FLOOR - 1),), 0),
    },
    "validate": {
        "episodes": ((Interval(int, 0, None),), 0),
        "seed": ((Interval(int, VALIDATION_SEED_FLOOR, TRAIN_SEED_FLOOR - 1),), 500_000),
        "every": ((_COUNT,), 1),
    },
}
#: The top-level keys, in the order :meth:`NavRecipe.to_yaml` writes them.
SECTIONS = ("nav", "scenes", "model", "bc", "ppo", "eval", "validate", "seed")
_SEED = (Interval(int, 0, 999),)
_NAV_DEFAULT = {"scenario": "nav-courtyard"}


class NavRecipeError(LocatedError):
    """A navigation recipe value is invalid: ``FILE:LINE: key.path: message``."""


def bc_seed(recipe_seed: int, round_: int, scene: int, episode: int) -> int:
    """The seed of behaviour-cloning episode ``episode`` of scene ``scene`` in ``round_``."""
    return TRAIN_SEED_FLOOR + recipe_seed * 1_000_000 + round_ * 100_000 + scene * 10_000 + episode


def ppo_seed(recipe_seed: int, iteration: int, env: int) -> int:
    """The first seed of PPO environment ``env`` in ``iteration`` (its episodes take the
    following ones, up to 999 of them)."""
    return (
        TRAIN_SEED_FLOOR * 1000 + recipe_seed * 1_000_000 + iteration * 100_000 + env * 1_000
    ) % (2**31)


def _resolve(data: Any) -> dict[str, Any]:
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            "", f"expected a recipe: a mapping of {', '.join(SECTIONS)}, got {data!r}"
        )
    check_keys(data, SECTIONS, "")
    out: dict[str, Any] = {}
    nav = data.get("nav") or {}
    if not isinstance(nav, Mapping):
        raise ConfigError("nav", f"expected a mapping of NavConfig fields, got {nav!r}")
    check_keys(nav, NAV_KEYS, "nav")
    cfg = NavConfig.from_mapping({**_NAV_DEFAULT, **nav}, "nav")
    if cfg.discrete:
        raise ConfigError("nav.discrete", "the learned policy acts in a Box: expected false")
    out["nav"] = {k: v for k, v in cfg.to_dict().items() if k != "scenario"}
    scenes = data.get("scenes", ["courtyard"])
    if not isinstance(scenes, list) or not scenes:
        raise ConfigError("scenes", f"expected a non-empty list of scene names, got {scenes!r}")
    for i, s in enumerate(scenes):
        check_value(s, [STRING], f"scenes[{i}]")
    out["scenes"] = list(scenes)
    for section, keys in SCHEMA.items():
        given = data.get(section) or {}
        if not isinstance(given, Mapping):
            raise ConfigError(section, f"expected a mapping of {', '.join(keys)}, got {given!r}")
        check_keys(given, keys, section)
        part = {}
        for key, (constraints, default) in keys.items():
            value = given.get(key, default)
            check_value(value, constraints, f"{section}.{key}")
            floats = any(isinstance(c, Interval) and c.kind is float for c in constraints)
            part[key] = float(value) if floats else value
        out[section] = part
    seed = data.get("seed", 0)
    check_value(seed, _SEED, "seed")
    out["seed"] = seed
    if out["model"]["d_model"] % out["model"]["heads"]:
        raise ConfigError("model.heads", "expected a divisor of model.d_model")
    if out["ppo"]["timesteps"] and out["ppo"]["timesteps"] < out["ppo"]["iterations"] * (
        out["ppo"]["n_steps"] * out["ppo"]["n_envs"]
    ):
        raise ConfigError(
            "ppo.timesteps",
            "expected at least iterations x n_steps x n_envs (one rollout per iteration)",
        )
    if out["eval"]["seed"] + out["eval"]["episodes"] > TRAIN_SEED_FLOOR:
        raise ConfigError("eval.episodes", f"evaluation seeds must stay below {TRAIN_SEED_FLOOR}")
    ev, va = out["eval"], out["validate"]
    if va["seed"] + va["episodes"] > TRAIN_SEED_FLOOR:
        raise ConfigError(
            "validate.episodes", f"validation seeds must stay below {TRAIN_SEED_FLOOR}"
        )
    if (
        va["episodes"]
        and ev["episodes"]
        and (va["seed"] < ev["seed"] + ev["episodes"] and ev["seed"] < va["seed"] + va["episodes"])
    ):
        raise ConfigError("validate.seed", "expected validation seeds apart from the eval seeds")
    return out


class NavRecipe:
    """A complete, validated navigation recipe (see the module doc); ``source`` names the file
    it was read from, ``text`` is that file's text (stored in checkpoints).

    Raises:
        NavRecipeError: at the first invalid key (``FILE:LINE:`` when known).
    """

    def __init__(
        self,
        data: Mapping[str, Any] | None = None,
        *,
        source: str | None = None,
        marks: Mapping[str, tuple[int, int]] | None = None,
    ) -> None:
        self.source, marks = source, dict(marks or {})
        try:
            self.values = _resolve(data)
        except ConfigError as exc:
            raise NavRecipeError(
                exc.key, exc.message, _where(source, marks, exc.key, exc.unknown_key)
            ) from None

    def __eq__(self, other: object) -> bool:
        return isinstance(other, NavRecipe) and self.values == other.values

    def __hash__(self) -> int:
        return hash(json.dumps(self.values, sort_keys=True))

    def __getitem__(self, section: str) -> Any:
        return copy.deepcopy(self.values[section])

    def nav_config(self, scene: str) -> NavConfig:
        """The environment's config for one of the scenes."""
        return NavConfig.from_mapping({**self.values["nav"], "scenario": scene})

    def to_dict(self) -> dict[str, Any]:
        """Every value, as plain data; ``NavRecipe(r.to_dict()) == r``."""
        return copy.deepcopy(self.values)

    def to_yaml(self) -> str:
        """The complete recipe as YAML, which loads back equal."""
        return dump_yaml(self.to_dict())


def _where(source: str | None, marks: Mapping[str, tuple[int, int]], key: str, unknown: bool):
    if not source:
        return ""
    probe = key
    while probe:
        if probe in marks:
            return f"{source}:{marks[probe][0 if unknown and probe == key else 1]}"
        probe = probe.rpartition(".")[0]
    return f"{source}:1"


def nav_recipe_from_text(text: str, source: str = "<string>") -> NavRecipe:
    """A recipe from YAML text (``source`` names it in errors).

    Raises:
        NavRecipeError: not YAML, a key given twice, an unknown key or a bad value.
    """
    try:
        data, marks = load_yaml(text, source)
    except LocatedError as exc:
        raise NavRecipeError(exc.key, exc.message, exc.where) from None
    scenes = data.get("scenes") if isinstance(data, Mapping) else None
    if isinstance(scenes, list) and source != "<string>":
        here = Path(source).parent
        data["scenes"] = [
            str(here / s) if isinstance(s, str) and (here / s).is_file() else s for s in scenes
        ]
    return NavRecipe(data, source=source, marks=marks)


def load_nav_recipe(path: str | Path) -> NavRecipe:
    """Read a recipe file.

    Raises:
        NavRecipeError: no such file, not UTF-8, or not a valid recipe (``FILE:LINE``).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise NavRecipeError("", "no such file", str(path)) from None
    except IsADirectoryError:
        raise NavRecipeError("", "is a folder, not a recipe file", str(path)) from None
    except UnicodeDecodeError as exc:
        raise NavRecipeError("", f"not UTF-8 text: {exc}", str(path)) from None
    return nav_recipe_from_text(text, str(path))
