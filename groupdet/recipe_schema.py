"""The schema of a training recipe (:mod:`groupdet.recipe`): its sections and keys, their
constraints and defaults, and the check that turns a parsed YAML mapping into a complete,
validated set of values.

The keys of ``model``, ``loss``, ``optim`` and ``data.augment`` are the fields of
:class:`~groupdet.nn.DetectorConfig`, :class:`~groupdet.losses.LossConfig`,
:class:`~groupdet.train.TrainConfig` and :class:`~groupdet.augment.AugmentConfig`, with their
constraints (:mod:`groupdet.params`); :func:`resolve` checks a mapping against
:func:`schema` and fills in every default, and an error names the key path
(:class:`~groupdet.errors.ConfigError`, which :class:`RecipeError` locates in the file).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from .augment import AugmentConfig
from .checkpoint import K_MODES
from .datasets.spec import parse_data_spec, parse_weighted_spec
from .errors import ConfigError, SpecError
from .losses import LossConfig
from .nn.config import ABLATIONS, DetectorConfig
from .params import STRING, Interval, Options, check_keys, check_value
from .retired import RETIRED_IN, RETIRED_KEYS
from .scoring import SCORE_RULES
from .symmetry import SYMMETRY
from .train import TrainConfig
from .yamlio import LocatedError

__all__ = [
    "SECTIONS",
    "RETIRED",
    "INFERENCE_FIELDS",
    "RecipeError",
    "Field",
    "schema",
    "resolve",
    "join_key",
    "normal_value",
    "built",
]

#: The top-level keys of a recipe, in the order :meth:`Recipe.to_yaml` writes them.
SECTIONS = ("model", "loss", "optim", "data", "selection", "inference", "seed")
#: Key paths of options that were removed from the code, with the value that switched each
#: off: a recipe written before the removal (a checkpoint's ``recipe`` entry) may still hold
#: such a key at that value, and it is dropped; any other value is an error (the option is
#: gone). A field removed from a config record leaves the recipe keys with it; a line here
#: keeps the older checkpoints' recipes readable.
RETIRED: dict[str, Any] = dict(RETIRED_KEYS)  # groupdet.retired; docs/results.md
#: TrainConfig fields that live outside ``optim``.
_NOT_OPTIM = ("seed", "loss", "augment", "k_mode")


class RecipeError(LocatedError):
    """A recipe value is invalid; ``str()`` is ``"FILE:LINE: key.path: message"`` for a
    recipe read from a file (``where``), else ``"key.path: message"``."""


@dataclass(frozen=True)
class Field:
    """One scalar key: its constraints (:mod:`groupdet.params`) and default."""

    constraints: tuple
    default: Any


class _TrainSources:
    """``data.train``: a list of ``{spec, weight}``."""


class _Specs:
    """``data.val``: a list of data specs."""


def _fields_of(cls: type, skip: Iterable[str] = ()) -> dict[str, Field]:
    default = cls()
    return {
        f.name: Field(tuple(cls.constraints[f.name]), getattr(default, f.name))
        for f in fields(cls)
        if f.init and f.name not in skip
    }


#: DetectorConfig fields that a recipe sets in its ``inference`` section, not in ``model``.
INFERENCE_FIELDS = (
    "linkage_cut",
    "pixel_linkage_cut",
    "pixel_cut_per_halving",
    "pixel_window_frames",
    "pixel_window_seconds",
    "pixel_distance_frames",
    "fill_gaps",
    "panorama_lift",
    "top_view_blend",
    "attention_neighbours",
    "pinhole_lift",
)


def schema() -> dict[str, Any]:
    default = DetectorConfig()
    return {
        "model": {
            **_fields_of(DetectorConfig, INFERENCE_FIELDS),
            "ablation": Field((Options("none", *ABLATIONS),), "none"),
        },
        "loss": _fields_of(LossConfig),
        "optim": _fields_of(TrainConfig, _NOT_OPTIM),
        "data": {
            "train": _TrainSources,
            "val": _Specs,
            "key_every": Field((Interval(int, 1, None),), 1),
            "augment": _fields_of(AugmentConfig),
            "prepare": Field((None, STRING), None),
        },
        "selection": {"k": Field((Options("best", *K_MODES),), "best")},
        "inference": {
            "k": Field((Options("selected", *K_MODES),), "selected"),
            "symmetry": Field((SYMMETRY,), "none"),
            **{
                name: Field(tuple(DetectorConfig.constraints[name]), getattr(default, name))
                for name in INFERENCE_FIELDS
            },
            "score": Field((Options(*SCORE_RULES),), "product"),
        },
        "seed": Field(tuple(TrainConfig.constraints["seed"]), TrainConfig().seed),
        "members": Field((Interval(int, 1, 16),), 1),
    }


def join_key(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def normal_value(value: Any, kind: Field) -> Any:
    """Integers given for a float field become floats (as the command line read them)."""
    floats = any(isinstance(c, Interval) and c.kind is float for c in kind.constraints)
    if floats and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _train_sources(value: Any, path: str) -> list[dict[str, Any]]:
    if value is None:
        value = []
    if not isinstance(value, list):
        raise ConfigError(path, f"expected a list of {{spec, weight}}, got {value!r}")
    out = []
    for i, item in enumerate(value):
        sub = f"{path}[{i}]"
        if isinstance(item, str):
            try:
                w = parse_weighted_spec(item)
            except SpecError as exc:
                raise ConfigError(sub, str(exc)) from None
            item = {"spec": w.spec, "weight": w.weight}
        if not isinstance(item, Mapping):
            raise ConfigError(
                sub, f"expected {{spec: SPEC, weight: W}} or 'SPEC[@W]', got {item!r}"
            )
        check_keys(item, ("spec", "weight"), sub)
        if "spec" not in item:
            raise ConfigError(sub, "missing key 'spec' (a data spec, e.g. ucy:zara01)")
        spec = _spec(item["spec"], f"{sub}.spec")
        weight = item.get("weight", 1.0)
        check_value(weight, [Interval(float, 0, None, closed="neither")], f"{sub}.weight")
        out.append({"spec": spec, "weight": float(weight)})
    return out


def _spec(value: Any, path: str) -> str:
    check_value(value, [STRING], path)
    try:
        parse_data_spec(value)
    except SpecError as exc:
        raise ConfigError(path, str(exc)) from None
    return value


def resolve(schema: Mapping[str, Any], data: Any, path: str) -> dict[str, Any]:
    """The complete, checked values of one mapping level of the schema."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        what = "a recipe: a mapping of " if not path else "a mapping of "
        raise ConfigError(path, f"expected {what}{', '.join(schema)}, got {data!r}")
    data = dict(data)
    for key in [k for k in data if k not in schema and join_key(path, str(k)) in RETIRED]:
        off, value = RETIRED[join_key(path, key)], data.pop(key)
        if value != off or isinstance(value, bool) != isinstance(off, bool):
            raise ConfigError(
                join_key(path, key),
                f"a retired option (its code is in commit {RETIRED_IN}); this groupdet reads it "
                f"only as {off!r} (off)",
            )
    check_keys(data, schema, path)
    out: dict[str, Any] = {}
    for name, kind in schema.items():
        sub, given = join_key(path, name), name in data
        value = data.get(name)
        if isinstance(kind, dict):
            out[name] = resolve(kind, value, sub)
        elif kind is _TrainSources:
            out[name] = _train_sources(value, sub)
        elif kind is _Specs:
            value = [] if value is None else value
            if not isinstance(value, list):
                raise ConfigError(sub, f"expected a list of data specs, got {value!r}")
            out[name] = [_spec(v, f"{sub}[{i}]") for i, v in enumerate(value)]
        else:
            value = value if given else copy.deepcopy(kind.default)
            check_value(value, kind.constraints, sub)
            out[name] = normal_value(value, kind)
    return out


def built(build: Any, prefixes: Mapping[str, str]) -> Any:
    """``build()``, with a record's own key (``DetectorConfig.heads``) named as in a recipe."""
    try:
        return build()
    except ConfigError as exc:
        head, _, rest = exc.key.partition(".")
        key = f"{prefixes[head]}.{rest}" if head in prefixes and rest else exc.key
        raise ConfigError(key, exc.message) from None
