"""stable-baselines3 models as navigation policies (``simcrowd nav-eval --policy sb3:PATH.zip``),
read without running code from the files where that can be done.

A stable-baselines3 model file (a zip) holds its network weights (``*.pth``, read by torch with
``weights_only=True``) and a JSON ``data`` entry in which some values are cloudpickled: the
policy class, the observation and action spaces, the rollout buffer class and the learning
schedules. Unpickling runs whatever code the file names, so :func:`load_model` replaces each
of those values without unpickling it: the spaces are the environment's (the file's action
space is compared by the type, shape and size its JSON lists), a stable-baselines3 policy or
buffer class is imported by the name its JSON lists, schedules (used only in training) become
constants. A value it does not know is left to stable-baselines3, which unpickles it; the
entries so read are returned, so that the command line can say so.

The observation statistics of a model trained on ``VecNormalize``-d observations,
``STEM.vecnormalize.pkl`` beside ``STEM.zip`` (a pickled ``VecNormalize``, as
``examples/ppo_groupnav.py`` writes it), are read by :func:`read_vecnormalize` with an
unpickler that builds numpy arrays and nothing else: no class of the file is imported or
constructed, the statistics' arrays are taken from the stored attributes, and a file that
names anything else is refused. Observations are then scaled as ``VecNormalize.normalize_obs``
does, bit for bit (:class:`ObservationScaler`).

Only load models you trust: a model's network decides how the robot moves.
"""

from __future__ import annotations

import importlib
import io
import json
import pickle
import re
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .observation import PolicyError

__all__ = [
    "TRUST_NOTE",
    "ObservationScaler",
    "SB3Policy",
    "vecnormalize_path",
    "read_vecnormalize",
    "load_model",
    "load_sb3_policy",
]

#: What the command line prints for an ``sb3:`` policy.
TRUST_NOTE = (
    "stable-baselines3 model files can hold pickled code; nav-eval reads the known entries "
    "without unpickling, but load only models you trust"
)


def vecnormalize_path(model_path: str | Path) -> Path:
    """The observation statistics file of a stable-baselines3 model: ``STEM.vecnormalize.pkl``
    beside ``STEM.zip``."""
    model_path = Path(model_path)
    stem = model_path.name[: -len(".zip")] if model_path.name.endswith(".zip") else model_path.name
    return model_path.with_name(f"{stem}.vecnormalize.pkl")


# --------------------------------------------------------------------- observation statistics
@dataclass(frozen=True)
class ObservationScaler:
    """``VecNormalize``'s observation scaling with fixed statistics.

    Attributes:
        mean, var: ``{key: float64 array}`` per normalised observation key (``""`` for a
            non-dict observation), the shape of that entry.
        clip_obs: scaled values are clipped to ``[-clip_obs, clip_obs]``.
        epsilon: added to the variance.
        norm_obs: whether observations are scaled at all.
    """

    mean: Mapping[str, np.ndarray]
    var: Mapping[str, np.ndarray]
    clip_obs: float
    epsilon: float
    norm_obs: bool = True

    def _scale(self, x, key: str) -> np.ndarray:
        return np.clip(
            (x - self.mean[key]) / np.sqrt(self.var[key] + self.epsilon),
            -self.clip_obs,
            self.clip_obs,
        )

    def normalize_obs(self, obs: Any) -> Any:
        """The observation scaled as ``VecNormalize.normalize_obs`` scales it (float32)."""
        if not self.norm_obs:
            return obs
        if isinstance(obs, Mapping):
            out = {k: np.array(v, copy=True) for k, v in obs.items()}
            for key in self.mean:
                out[key] = self._scale(obs[key], key).astype(np.float32)
            return out
        return self._scale(obs, "").astype(np.float32)


class _Record:
    """What an object of the statistics file becomes: its stored attributes, nothing run."""

    def __init__(self, *args: Any, **kwargs: Any):
        self.args = args

    def __setstate__(self, state: Any) -> None:
        if (
            isinstance(state, tuple)
            and len(state) == 2
            and all(isinstance(x, (dict, type(None))) for x in state)
        ):  # (dict, slots)
            state = {**(state[0] or {}), **(state[1] or {})}
        self.state = state if isinstance(state, dict) else {"": state}


def _placeholder(*args: Any, **kwargs: Any) -> _Record:
    return _Record(*args)


#: The globals a pickled VecNormalize names: numpy arrays are rebuilt, every other name
#: (classes of stable-baselines3, gymnasium spaces, numpy random generators) becomes a
#: record of its stored attributes.
_NUMPY = {
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
}
_RECORDED = re.compile(
    r"^(stable_baselines3\.common\.(vec_env\.vec_normalize|running_mean_std)"
    r"|gymnasium\.spaces(\.\w+)?|numpy\.random(\.\w+)?|collections)$"
)


class _StatisticsUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _NUMPY:
            return super().find_class(module, name)
        if module == "collections" and name == "OrderedDict":
            return dict
        if _RECORDED.match(module):
            return _Record if name[:1].isupper() else _placeholder
        raise pickle.UnpicklingError(f"it names {module}.{name}, which is not read from a file")


def _array(rms: Any, attr: str, where: str) -> np.ndarray:
    state = getattr(rms, "state", None)
    if not isinstance(state, dict) or not isinstance(state.get(attr), np.ndarray):
        raise PolicyError(f"{where}: no {attr} array")
    return state[attr].astype(np.float64, copy=False)


def read_vecnormalize(path: str | Path) -> ObservationScaler:
    """The observation statistics of a pickled ``VecNormalize`` (see the module doc), read
    without importing or constructing any class the file names.

    Raises:
        PolicyError: the file cannot be read, names anything beyond what a VecNormalize
            holds, or holds no observation statistics.
    """
    path = Path(path)
    try:
        obj = _StatisticsUnpickler(io.BytesIO(path.read_bytes())).load()
    except Exception as exc:  # a truncated or foreign file
        raise PolicyError(f"cannot read the observation statistics {path}: {exc}") from None
    state = getattr(obj, "state", None)
    if not isinstance(state, dict) or "obs_rms" not in state:
        raise PolicyError(f"{path} holds no VecNormalize statistics")
    rms = state["obs_rms"]
    norm_obs = bool(state.get("norm_obs", True))
    try:
        if isinstance(rms, dict):
            keys = state.get("norm_obs_keys") or list(rms)
            mean = {str(k): _array(rms[k], "mean", f"{path}: obs_rms[{k!r}]") for k in keys}
            var = {str(k): _array(rms[k], "var", f"{path}: obs_rms[{k!r}]") for k in keys}
        else:
            mean = {"": _array(rms, "mean", f"{path}: obs_rms")}
            var = {"": _array(rms, "var", f"{path}: obs_rms")}
        clip_obs, epsilon = float(state["clip_obs"]), float(state["epsilon"])
    except (KeyError, TypeError, ValueError) as exc:
        raise PolicyError(f"{path} holds no VecNormalize statistics ({exc})") from None
    return ObservationScaler(mean, var, clip_obs, epsilon, norm_obs)


# --------------------------------------------------------------------- the model
def _named_class(entry: Mapping[str, Any]) -> Any:
    """A stable-baselines3 class named by a serialized entry's readable attributes (its
    ``__module__`` and the qualified name in its ``__init__``'s repr), or None."""
    module = entry.get("__module__")
    init = str(entry.get("__init__", ""))
    m = re.match(r"<function (\w+)\.__init__ at ", init)
    if not (isinstance(module, str) and module.startswith("stable_baselines3.") and m):
        return None
    try:
        cls = getattr(importlib.import_module(module), m.group(1))
    except (ImportError, AttributeError):
        return None
    return cls if isinstance(cls, type) else None


def _space_matches(entry: Mapping[str, Any], space: Any) -> bool:
    """Whether a serialized space's readable attributes describe ``space`` (its type and
    its size or shape)."""
    kind = str(entry.get(":type:", ""))
    if not kind.endswith(f".{type(space).__name__}'>"):
        return False
    if hasattr(space, "n") and "n" in entry:
        return str(entry["n"]) == str(int(space.n))
    shape = entry.get("_shape")
    return shape is None or str(shape).replace(" ", "") == str(list(space.shape)).replace(" ", "")


def load_model(algo: str, path: Path, env: Any, spec: str) -> tuple[Any, list[str]]:
    """The stable-baselines3 model at ``path`` (algorithm ``algo``) for ``env``, with the
    cloudpickled entries of its data replaced where they can be (see the module doc).

    Returns:
        ``(model, unpickled)``: the entries that stable-baselines3 unpickled.

    Raises:
        PolicyError: not a model file, or a model for another action space.
    """
    import stable_baselines3

    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError, OSError) as exc:
        raise PolicyError(f"--policy {spec}: not a stable-baselines3 model file: {exc}") from None
    custom: dict[str, Any] = {}
    unpickled: list[str] = []
    for key, entry in data.items():
        if not (isinstance(entry, dict) and ":serialized:" in entry):
            continue
        if key in ("observation_space", "action_space"):
            space = getattr(env, key)
            if key == "action_space" and not _space_matches(entry, space):
                kind = str(entry.get(":type:", "?")).rsplit(".", 1)[-1].rstrip("'>")
                hint = " (add --discrete)" if kind == "Discrete" else ""
                what = f"{kind}({entry['n']})" if "n" in entry else f"{kind}{entry.get('_shape')}"
                raise PolicyError(
                    f"--policy {spec}: the model acts in {what}, the environment in {space}{hint}"
                )
            custom[key] = space
        elif key in ("lr_schedule", "clip_range", "clip_range_vf", "exploration_schedule"):
            custom[key] = 0.0  # training schedules; the model only acts here
        elif key.endswith("_class") and (cls := _named_class(entry)) is not None:
            custom[key] = cls
        elif key.endswith("buffer_class"):
            custom[key] = None  # the algorithm's default buffer (training only)
        else:
            unpickled.append(key)
    cls = getattr(stable_baselines3, algo.upper())
    model = cls.load(str(path), device="cpu", custom_objects=custom, print_system_info=False)
    return model, unpickled


class SB3Policy:
    """A stable-baselines3 model as a policy (deterministic actions); ``scaler``: the
    observation statistics (:class:`ObservationScaler`) applied first, or None."""

    def __init__(self, model: Any, discrete: bool, scaler: ObservationScaler | None = None):
        self.model, self.discrete, self.normalizer = model, discrete, scaler
        #: entries of the model file that stable-baselines3 unpickled (see :func:`load_model`)
        self.unpickled: list[str] = []

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs: Mapping[str, Any]) -> Any:
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=True)
        return int(action) if self.discrete else np.asarray(action, dtype=np.float32)


def load_sb3_policy(algo: str, path: Path, env: Any, spec: str) -> SB3Policy:
    """The policy of the model at ``path`` for ``env``, with its observation statistics
    (:func:`vecnormalize_path`) when the file exists.

    Raises:
        PolicyError: see :func:`load_model` and :func:`read_vecnormalize` (the message
            starts with ``--policy SPEC``).
    """
    import torch
    from gymnasium import spaces

    # One thread for the small networks of these models: on a busy CPU more threads mostly wait
    # for each other (on the shared 2-core machine: 30-55 ms an action with 2 threads, 1.5 ms with 1).
    torch.set_num_threads(1)
    model, unpickled = load_model(algo, path, env, spec)
    scaler = None
    stats = vecnormalize_path(path)
    if stats.is_file():
        try:
            scaler = read_vecnormalize(stats)
        except PolicyError as exc:
            raise PolicyError(f"--policy {spec}: {exc}") from None
    policy = SB3Policy(model, isinstance(env.action_space, spaces.Discrete), scaler)
    policy.unpickled = unpickled
    return policy
