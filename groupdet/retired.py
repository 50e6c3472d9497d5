"""Options the experiments measured and did not keep (``docs/results.md``, "Retired
options"): their keys, the value at which each behaved as today's code, and the commit whose
code still has them.

A stored architecture (a checkpoint's ``config``) or a recipe (a file, or a checkpoint's
``recipe`` entry) that holds a retired key at that value reads as if it did not hold it
(:func:`drop_retired`; recipes: ``groupdet.recipe.RETIRED``, which is :data:`RETIRED_KEYS`);
one that switched the option on is refused, naming the key and :data:`RETIRED_IN`. This module imports nothing beyond ``groupdet.errors``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .errors import ConfigError

__all__ = ["RETIRED_IN", "RETIRED", "RETIRED_KEYS", "drop_retired"]

#: The commit whose code still has the retired options.
RETIRED_IN = "182d829"

#: Retired fields of ``DetectorConfig`` and their neutral values.
RETIRED: dict[str, Any] = {
    "node_input": "boxes",
    "pair_features": False,
    "distance_frames": "union",
    "affinity_skip": False,
}

#: Retired recipe keys (``groupdet.recipe``) and their neutral values.
RETIRED_KEYS: dict[str, Any] = {
    **{f"model.{k}": v for k, v in RETIRED.items()},
    "loss.pos_weight": 1.0,
    "optim.weight_decay": 0.0,
    "optim.weight_ema": 0.0,
    "data.augment.scale": 0.0,
}


def _refused(key: str, neutral: Any, value: Any) -> ConfigError:
    return ConfigError(
        key,
        f"the option was retired (its code is in commit {RETIRED_IN}); only {neutral!r}, "
        f"which behaves as today's code, is read, got {value!r}",
    )


def _neutral(value: Any, neutral: Any) -> bool:
    return value == neutral and isinstance(value, bool) == isinstance(neutral, bool)


def drop_retired(config: Mapping[str, Any], where: str = "config") -> dict[str, Any]:
    """``config`` (a stored ``DetectorConfig`` mapping) without the :data:`RETIRED` keys.

    Raises:
        ConfigError: a retired key at another value (``WHERE.KEY``, naming the commit).
    """
    out = dict(config)
    for key, neutral in RETIRED.items():
        if key in out:
            value = out.pop(key)
            if not _neutral(value, neutral):
                raise _refused(f"{where}.{key}", neutral, value)
    return out
