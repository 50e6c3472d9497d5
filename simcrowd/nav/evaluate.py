"""Evaluating navigation policies on ``simcrowd/GroupNav-v0`` (``simcrowd nav-eval``).

Every policy runs the same episodes: episode ``i`` resets the environment with seed
``seed + i`` and reseeds the policy with the same seed, so policies meet the same crowds
and the same start and goal. Each episode's ``info["episode_metrics"]`` (from ground
truth, see the environment) is kept with its seed, steps and return.

Pure functions condense them (:func:`aggregate`, :func:`summary_table`): rates for the
outcome metrics (success, collision, timeout, out_of_bounds: the share of episodes, and their count), mean
and standard deviation over episodes for the others, leaving out undefined values (None or
NaN: e.g. ``time_to_goal`` of an episode that did not reach the goal) and saying how many
episodes a figure rests on.

Policy specs (:func:`load_policy`): a shipped name (``straight``, ``social-force``,
``group-sf``, ``mpc``: :data:`simcrowd.nav.policies.POLICIES`); ``oracle`` for the planner that
knows the crowd's future (:mod:`.oracle`, evaluation only: it reads the simulation); ``learned`` for the shipped
learned policy (:mod:`.learned`, its weights in the package) or ``learned:PATH`` for a
checkpoint of ``simcrowd nav-train`` (read with ``torch.load(weights_only=True)``);
``MODULE:CLASS`` for a
user's class (built with ``CLASS.from_env(env, seed=seed)`` when it has one, else
``CLASS()``; it needs ``act(obs)``, and ``reset(seed)`` is called when present); or
``sb3:PATH.zip`` for a stable-baselines3 model (PPO; ``sb3:ALGO:PATH.zip`` for another
algorithm, e.g. ``sb3:sac:model.zip``), acting deterministically (:mod:`.sb3`: the model's
pickled entries are replaced without unpickling where they can be; load only models you
trust). A model trained on ``VecNormalize``-d observations has its statistics beside it,
``STEM.vecnormalize.pkl`` for ``STEM.zip`` (as ``examples/ppo_groupnav.py`` writes it): when
that file exists, its arrays are read without unpickling any object and each observation is
normalised with them (not updated) before the model acts. The model's action space must be
the environment's (``--discrete`` for a discrete model).

A shipped name, ``oracle`` or ``MODULE:CLASS`` takes constructor parameters after ``?``:
``mpc?goal_ends=false&horizon=1.5`` (values read as true/false, none, an int, a float or the
text; keys checked against the class's keyword parameters, and the class built once with
them when the spec is checked, so a bad key or value is reported before any episode runs).
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import METRIC_NAMES
from .policies import POLICIES, PolicyError
from .sb3 import vecnormalize_path

__all__ = [
    "ENV_ID",
    "METRICS",
    "RATES",
    "check_policy_spec",
    "learned_path",
    "load_policy",
    "vecnormalize_path",
    "run_episodes",
    "evaluate",
    "aggregate",
    "summary_table",
    "to_jsonable",
]

ENV_ID = "simcrowd/GroupNav-v0"

METRICS = METRIC_NAMES
"""The episode metrics in table order (the environment's ``info["episode_metrics"]``)."""

RATES = ("success", "collision", "timeout", "out_of_bounds")
"""Outcome metrics (booleans): reported as the share of episodes."""

UNITS = {
    "time_to_goal": "s",
    "path_length": "m",
    "min_distance": "m",
    "jerk": "m/s^3",
    "angular_jerk": "rad/s^3",
}

#: The oracle planner (:mod:`.oracle`): it reads the simulation, so it is not a shipped policy.
ORACLE = "oracle"

SB3_ALGOS = ("ppo", "a2c", "sac", "td3", "ddpg", "dqn")


# --- policies by spec ---------------------------------------------------------------------


def _sb3_parts(spec: str) -> tuple[str, Path]:
    rest = spec[len("sb3:") :]
    algo, sep, path = rest.partition(":")
    if sep and algo.lower() in SB3_ALGOS:
        return algo.lower(), Path(path)
    return "ppo", Path(rest)


def learned_path(spec: str) -> Path | None:
    """The checkpoint a ``learned`` or ``learned:PATH`` spec names (the shipped weights for
    ``learned``), or None for another spec."""
    if spec == "learned":
        from .learned import SHIPPED_WEIGHTS

        return SHIPPED_WEIGHTS
    if spec.startswith("learned:"):
        return Path(spec[len("learned:") :])
    return None


def split_policy_params(spec: str) -> tuple[str, dict[str, Any]]:
    """``"mpc?goal_ends=false&horizon=1.5"`` -> ``("mpc", {"goal_ends": False, "horizon": 1.5})``.

    Raises:
        PolicyError: an item without ``=``, an empty key or value, or a key given twice.
    """
    base, sep, query = spec.partition("?")
    if not sep:
        return spec, {}
    from groupdet.errors import SpecError
    from groupdet.registry import parse_params, read_plain

    try:
        texts = parse_params(spec, query, label="--policy")
    except SpecError as exc:
        raise PolicyError(str(exc)) from None
    return base, {key: read_plain(text) for key, text in texts.items()}


def _policy_class(base: str) -> Any:
    """The class of a shipped name, ``oracle`` or ``MODULE:CLASS`` (already checked)."""
    if base in POLICIES:
        return POLICIES[base]
    if base == ORACLE:
        from .oracle import OraclePlanner

        return OraclePlanner
    module, _, name = base.partition(":")
    return getattr(importlib.import_module(module), name)


def _check_params(spec: str, cls: Any, params: Mapping[str, Any]) -> None:
    """Every key a keyword parameter of ``cls`` (or of a class it derives from), and ``cls``
    built with them."""
    import inspect

    from groupdet.errors import did_you_mean

    accepted: set[str] = set()
    for klass in getattr(cls, "__mro__", (cls,)):
        init = vars(klass).get("__init__")
        if init is None:
            continue
        for k, p in inspect.signature(init).parameters.items():
            if k != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY):
                accepted.add(k)
    for key in params:
        if key not in accepted:
            raise PolicyError(
                f"--policy {spec}: unknown parameter {key!r}; "
                f"{did_you_mean(key, sorted(accepted), 'its parameters:')}"
            )
    try:
        cls(**params)
    except Exception as exc:  # the class's own check of its values
        raise PolicyError(f"--policy {spec}: {type(exc).__name__}: {exc}") from None


def check_policy_spec(spec: str) -> None:
    """Check a policy spec without building anything that needs an environment.

    Raises:
        PolicyError: an unknown name, a module or class that cannot be imported, a class
            without ``act``, a missing model file, stable-baselines3 not installed, or
            parameters (``?KEY=VALUE``) that the policy's class does not take.
    """
    base, params = split_policy_params(spec)
    if params:
        if learned_path(base) is not None or base.startswith("sb3:"):
            raise PolicyError(
                f"--policy {spec}: parameters (?KEY=VALUE) are for a shipped name, oracle or "
                "MODULE:CLASS, not a trained model"
            )
        check_policy_spec(base)
        _check_params(spec, _policy_class(base), params)
        return
    if spec in POLICIES or spec == ORACLE:
        return
    path = learned_path(spec)
    if path is not None:
        from .learned import load_checkpoint

        try:
            load_checkpoint(path)
        except PolicyError as exc:
            raise PolicyError(f"--policy {spec}: {exc}") from None
        return
    if spec.startswith("sb3:"):
        algo, path = _sb3_parts(spec)
        if not path.is_file():
            raise PolicyError(f"--policy {spec}: no model file {path}")
        if importlib.util.find_spec("stable_baselines3") is None:
            raise PolicyError(
                f"--policy {spec}: stable-baselines3 is not installed (pip install 'simcrowd-groupdet[rl]')"
            )
        return
    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise PolicyError(
            f"--policy {spec}: unknown policy; expected one of {', '.join(POLICIES)}, oracle, learned, learned:PATH, MODULE:CLASS or sb3:PATH.zip"
        )
    try:
        obj = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise PolicyError(f"--policy {spec}: cannot import {name} from {module}: {exc}") from None
    if not callable(getattr(obj, "act", None)):
        raise PolicyError(f"--policy {spec}: {module}.{name} has no act(obs) method")


def load_policy(spec: str, env: Any, seed: int | None = None) -> Any:
    """The policy ``spec`` names (see the module docstring), built for ``env``: an object with
    ``act(obs)`` and ``reset(seed)``.

    Raises:
        PolicyError: see :func:`check_policy_spec`.
    """
    check_policy_spec(spec)
    base, params = split_policy_params(spec)
    if not params and spec not in POLICIES and spec != ORACLE:
        path = learned_path(spec)
        if path is not None:
            from .learned import LearnedPolicy

            return LearnedPolicy.from_checkpoint(path, env, spec)
        if spec.startswith("sb3:"):
            from .sb3 import load_sb3_policy

            algo, path = _sb3_parts(spec)
            return load_sb3_policy(algo, path, env, spec)
    cls = _policy_class(base)  # a shipped name, oracle or MODULE:CLASS
    policy = cls.from_env(env, seed=seed, **params) if hasattr(cls, "from_env") else cls(**params)
    if not hasattr(policy, "reset"):
        policy.reset = lambda seed=None: None
    return policy


# --- episodes -----------------------------------------------------------------------------


def make_env(env_kwargs: Mapping[str, Any]) -> Any:
    """``gymnasium.make(ENV_ID, **env_kwargs)`` (importing simcrowd registers the id)."""
    import gymnasium

    import simcrowd  # noqa: F401  (registers the environment)

    return gymnasium.make(ENV_ID, **env_kwargs)


def run_episodes(
    spec: str,
    env_kwargs: Mapping[str, Any],
    seeds: Sequence[int],
    env: Any = None,
    max_steps: int = 100_000,
) -> list[dict[str, Any]]:
    """Run policy ``spec`` for one episode per seed; one record per episode:
    ``{"seed", "steps", "return", **episode_metrics}``.

    ``env`` is made from ``env_kwargs`` when not given (and closed again).

    Raises:
        PolicyError: the environment ended an episode without ``info["episode_metrics"]``,
            or an episode ran past ``max_steps`` steps.
    """
    own = env is None
    env = make_env(env_kwargs) if own else env
    try:
        policy = load_policy(spec, env, seed=int(seeds[0]) if len(seeds) else None)
        out = []
        for seed in seeds:
            obs, info = env.reset(seed=int(seed))
            policy.reset(int(seed))
            total, steps = 0.0, 0
            while True:
                obs, reward, terminated, truncated, info = env.step(policy.act(obs))
                total += float(reward)
                steps += 1
                if terminated or truncated:
                    break
                if steps >= max_steps:
                    raise PolicyError(
                        f"policy {spec}, seed {seed}: the episode did not end in {max_steps} steps"
                    )
            if "episode_metrics" not in info:
                raise PolicyError(
                    f"policy {spec}, seed {seed}: the episode ended without info['episode_metrics']"
                )
            out.append(
                {
                    "seed": int(seed),
                    "steps": steps,
                    "return": total,
                    **{k: _plain(v) for k, v in info["episode_metrics"].items()},
                }
            )
        return out
    finally:
        if own:
            env.close()


def _job(args: tuple[str, dict, list[int]]) -> list[dict[str, Any]]:
    spec, env_kwargs, seeds = args
    return run_episodes(spec, env_kwargs, seeds)


def _chunks(seeds: Sequence[int], n: int) -> list[list[int]]:
    n = max(1, min(n, len(seeds)))
    size = math.ceil(len(seeds) / n)
    return [list(seeds[i : i + size]) for i in range(0, len(seeds), size)]


def evaluate(
    specs: Sequence[str],
    env_kwargs: Mapping[str, Any],
    episodes: int,
    seed: int,
    workers: int = 1,
    progress: Callable[[str, list[dict]], None] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """``{spec: episode records}`` for every policy over seeds ``seed .. seed + episodes - 1``
    (records in seed order). With ``workers > 1`` the (policy, block of seeds) jobs run in
    that many processes, each making its own environment; results do not depend on it.
    ``progress(spec, records)`` is called as each policy completes."""
    seeds = list(range(seed, seed + episodes))
    results: dict[str, list[dict[str, Any]]] = {}
    if workers <= 1:
        for spec in specs:
            results[spec] = run_episodes(spec, env_kwargs, seeds)
            if progress:
                progress(spec, results[spec])
        return results
    from groupdet.workers import run_pool

    jobs = [(spec, dict(env_kwargs), chunk) for spec in specs for chunk in _chunks(seeds, workers)]
    finished: dict[int, list] = {}
    # Ctrl-C or SIGTERM stops the workers at once (groupdet.workers.run_pool).
    run_pool(_job, jobs, lambda job, records: finished.__setitem__(id(job), records), workers)
    done = [finished[id(job)] for job in jobs]
    for (spec, _, _), records in zip(jobs, done):
        results.setdefault(spec, []).extend(records)
    for spec in specs:
        results[spec].sort(key=lambda r: r["seed"])
        if progress:
            progress(spec, results[spec])
    return results


# --- condensing ---------------------------------------------------------------------------


def _plain(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    return v


def _defined(v: Any) -> bool:
    if v is None or isinstance(v, str):
        return False
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def aggregate(
    records: Iterable[Mapping[str, Any]], metrics: Sequence[str] = METRICS
) -> dict[str, dict[str, Any]]:
    """Condense episode records: per metric, for an outcome (:data:`RATES`)
    ``{"rate", "count", "n"}`` (the share and number of episodes where it is true), for the
    others ``{"mean", "std", "n"}`` (population std over the ``n`` episodes where the value
    is defined; NaN and n = 0 when none is). Also ``"episodes"``: ``{"n": episode count}``.
    A metric absent from every record is left out."""
    records = list(records)
    out: dict[str, dict[str, Any]] = {"episodes": {"n": len(records)}}
    for m in metrics:
        if not any(m in r for r in records):
            continue
        vals = [float(r[m]) for r in records if m in r and _defined(r[m])]
        if m in RATES:
            count = int(sum(v > 0.5 for v in vals))
            out[m] = {
                "rate": count / len(vals) if vals else math.nan,
                "count": count,
                "n": len(vals),
            }
        else:
            a = np.asarray(vals, dtype=np.float64)
            out[m] = {
                "mean": float(a.mean()) if a.size else math.nan,
                "std": float(a.std()) if a.size else math.nan,
                "n": int(a.size),
            }
    return out


def _cell(entry: Mapping[str, Any] | None, episodes: int) -> str:
    if entry is None:
        return "-"
    if "rate" in entry:
        if not entry["n"]:
            return "-"
        return f"{100 * entry['rate']:.0f}% ({entry['count']}/{entry['n']})"
    if not entry["n"]:
        return "-"
    text = f"{entry['mean']:.3g} ± {entry['std']:.2g}"
    return text if entry["n"] == episodes else f"{text} (n={entry['n']})"


def summary_table(
    summaries: Mapping[str, Mapping[str, Mapping[str, Any]]], metrics: Sequence[str] = METRICS
) -> str:
    """A Markdown table, one row per metric and one column per policy: rates as
    ``share (count/n)``, the others as ``mean ± std`` over episodes, with ``(n=k)`` where
    only k of the episodes define the value; ``-`` where none does."""
    names = list(summaries)
    lines = ["| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    present = [m for m in metrics if any(m in s for s in summaries.values())]
    for m in present:
        label = f"{m} ({UNITS[m]})" if m in UNITS else m
        cells = [_cell(summaries[p].get(m), summaries[p]["episodes"]["n"]) for p in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append(
        "| episodes | " + " | ".join(str(summaries[p]["episodes"]["n"]) for p in names) + " |"
    )
    return "\n".join(lines)


def to_jsonable(obj: Any) -> Any:
    """``obj`` with NaN and infinities as None and numpy scalars as Python ones (strict JSON)."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    obj = _plain(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
