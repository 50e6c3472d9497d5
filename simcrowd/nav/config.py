"""The configuration of ``simcrowd/GroupNav-v0``: one frozen, validated :class:`NavConfig`.

Everything the environment depends on apart from its render mode is a field of
:class:`NavConfig`: the scenario, what the robot observes and how it moves, the sizes of the
observation, the time step, the reward weights and the grouper of perceived observations.
A config comes from keywords (``NavConfig(scenario="plaza", robot="unicycle")``), from a
plain mapping (:meth:`NavConfig.from_mapping`, e.g. the ``nav:`` section of a training
recipe; :meth:`NavConfig.to_dict` gives such a mapping back) or from a YAML file
(:func:`load_nav_config`)::

    scenario: courtyard
    observation: perceived
    grouper: baseline:proximity
    reward: {progress: 2.0}

Bad values raise :class:`groupdet.errors.ConfigError` (``NavConfig.max_humans: expected an
integer >= 1, got 0``; an unknown key: ``did you mean 'max_humans'?``); from a file,
:class:`NavConfigError` with the file and the line (``FILE:LINE: reward.progres: unknown
key ...``). This configuration is the environment's; the scenario's own ``nav:`` section
(start and goal regions, the robot's default radius and speeds) stays in the scenario.

All lengths are meters, times seconds, speeds m/s, turn rates rad/s.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

from groupdet.errors import ConfigError
from groupdet.params import (
    BOOLEAN,
    STRING,
    Interval,
    Options,
    Satisfies,
    Validated,
    check_keys,
    from_mapping,
)

from ..errors import ScenarioError
from .groupspace import DEFAULT_MARGIN
from .rewards import RewardConfig

__all__ = [
    "NavConfig",
    "NavConfigError",
    "load_nav_config",
    "parse_nav_config",
    "NAV_KEYS",
    "NAV_GROUPER",
]

#: The grouper of perceived observations: the shipped detector without its higher cut for
#: short pixel windows (``#pixel_halving@0``). The robot's track windows start empty at every
#: episode and are 8 steps (2 s) long. On the navigation validation seeds (``mpc``, 60
#: episodes a scene from seed 500000) it gave 261 successes of 300 and 30 collisions, against
#: 255 and 41 with the rise (benchmarks/results/sim_to_real_log.md, E55). Those are the seeds
#: it was chosen on. On fresh seeds 610000-610059 the two are level: 254 against 251, with
#: 40 collisions each (docs/logs/nav-grouper-fresh-rule.md). It reads the robot's panorama
#: in pixels (``#lift=none``): the shipped detector reads panoramas on the ground plane since
#: log E58. On fresh navigation seeds each lift lost: 247 successes against 258 (E58, seeds
#: 620000-620059), 242 against 250 (E59, 630000-), 241 against 249 (E60, 640000-;
#: docs/logs/nav-grouper-lift-heights-rule.md). The robot's own motion moves every lifted
#: track. Since log E76 the shipped checkpoint holds three networks; the grouper reads the
#: first alone (``#network=0``, the network it read before), as it runs at every env step.
NAV_GROUPER = "pretrained#network=0#pixel_halving@0#lift=none"


def _real(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


_POSITIVE = Satisfies(lambda v: _real(v) and v > 0, "a finite number > 0")
_DISTANCE = Satisfies(lambda v: _real(v) and v >= 0, "a finite number >= 0")
_COUNT = Interval(int, 1, None)
_INT_FIELDS = ("max_humans", "max_groups", "max_walls", "substeps")
_FLOAT_FIELDS = ("wall_range", "dt", "time_limit", "radius", "v_max", "w_max", "near", "margin")


#: :data:`simcrowd.nav.perception.TRUTH_PARTS` (kept here so the config needs no sensors).
_TRUTH_PARTS = ("missed", "false", "position", "velocity", "grouping")


class NavConfigError(ScenarioError):
    """A navigation config file is invalid: ``FILE:LINE: key.path: message`` (the attributes
    of :class:`~simcrowd.errors.ScenarioError`)."""


def _is_reward(v: Any) -> bool:
    return isinstance(v, RewardConfig)


@dataclass(frozen=True)
class NavConfig(Validated):
    """How ``simcrowd/GroupNav-v0`` is set up (see the module doc).

    Attributes:
        scenario: a navigation scenario's shipped name (``"plaza"``, ``"nav-plaza"``) or
            the path of a scenario file with a ``nav:`` section.
        observation: ``"ground_truth"`` or ``"perceived"``.
        robot: ``"holonomic"`` or ``"unicycle"``.
        discrete: ``Discrete(81)`` actions instead of a ``Box``.
        max_humans, max_groups, max_walls: rows of ``humans``, ``groups`` and ``walls`` in
            an observation (the nearest kept, the rest masked).
        wall_range: m; walls farther than this are not listed, listed ones are clipped to it.
        bounds_in_walls: the edges of the world's ``bounds`` are listed among the
            observation's walls (those that are not a wall already): a robot knows where its
            map ends. Leaving the bounds stays an ``out_of_bounds`` failure, and touching an
            edge is no collision; False lists the scenario's walls and obstacles only.
        dt: s, one environment step; substeps: simulation steps per environment step
            (``substeps / dt`` must be a whole number of simulation steps per second).
        robot_visible: people see and avoid the robot (else they walk through it).
        reward: the reward weights (:class:`~simcrowd.nav.rewards.RewardConfig`); a mapping
            of its fields is read into one.
        grouper: perceived only: a model spec for :func:`groupdet.registry.load_grouper`
            (default :data:`NAV_GROUPER`).
        time_limit: s; radius: m; v_max: m/s; w_max: rad/s: the robot's, None for the
            scenario's ``nav:`` values.
        near: m, the radius around the robot in which the people's slowdown is measured.
        margin: m, the group-space margin around walking groups.
        perceived_truth: perceived only: parts of the perception replaced by the truth
            (names from :data:`simcrowd.nav.perception.TRUTH_PARTS`: ``missed``, ``false``,
            ``position``, ``velocity``, ``grouping``; empty: none), to measure what each
            costs a policy.
    """

    scenario: str = "nav-plaza"
    observation: str = "ground_truth"
    robot: str = "holonomic"
    discrete: bool = False
    max_humans: int = 20
    max_groups: int = 8
    max_walls: int = 8
    wall_range: float = 5.0
    bounds_in_walls: bool = True
    dt: float = 0.25
    substeps: int = 2
    robot_visible: bool = True
    reward: RewardConfig = field(default_factory=RewardConfig)
    grouper: str = NAV_GROUPER
    time_limit: float | None = None
    radius: float | None = None
    v_max: float | None = None
    w_max: float | None = None
    near: float = 3.0
    margin: float = DEFAULT_MARGIN
    perceived_truth: tuple[str, ...] = ()

    constraints: ClassVar = {
        "scenario": [STRING],
        "observation": [Options("ground_truth", "perceived")],
        "robot": [Options("holonomic", "unicycle")],
        "discrete": [BOOLEAN],
        "max_humans": [_COUNT],
        "max_groups": [_COUNT],
        "max_walls": [_COUNT],
        "wall_range": [_POSITIVE],
        "bounds_in_walls": [BOOLEAN],
        "dt": [_POSITIVE],
        "substeps": [_COUNT],
        "robot_visible": [BOOLEAN],
        "reward": [Satisfies(_is_reward, "a RewardConfig or a mapping of its fields")],
        "grouper": [STRING],
        "time_limit": [None, _POSITIVE],
        "radius": [None, _POSITIVE],
        "v_max": [None, _POSITIVE],
        "w_max": [None, _POSITIVE],
        "near": [_DISTANCE],
        "margin": [_DISTANCE],
        "perceived_truth": [
            Satisfies(
                lambda v: isinstance(v, tuple) and all(p in _TRUTH_PARTS for p in v),
                "a list of " + ", ".join(_TRUTH_PARTS),
            )
        ],
    }

    def __post_init__(self) -> None:
        # Numbers of another type (numpy scalars, ints for float fields) become the field's
        # own; a path becomes its text; a mapping of reward weights a RewardConfig.
        for name in (*_INT_FIELDS, *_FLOAT_FIELDS):
            v = getattr(self, name)
            if isinstance(v, (bool, np.bool_)):
                continue
            if name in _INT_FIELDS and isinstance(v, numbers.Integral):
                object.__setattr__(self, name, int(v))
            elif name in _FLOAT_FIELDS and isinstance(v, numbers.Real):
                object.__setattr__(self, name, float(v))
        for name in ("discrete", "robot_visible", "bounds_in_walls"):
            if isinstance(getattr(self, name), np.bool_):
                object.__setattr__(self, name, bool(getattr(self, name)))
        if isinstance(self.perceived_truth, (list, str)):
            parts = self.perceived_truth
            parts = [parts] if isinstance(parts, str) else parts
            object.__setattr__(self, "perceived_truth", tuple(parts))
        if isinstance(self.scenario, Path):
            object.__setattr__(self, "scenario", str(self.scenario))
        if isinstance(self.reward, Mapping):
            try:
                reward = from_mapping(RewardConfig, self.reward)
            except ConfigError as exc:
                raise exc.within("NavConfig.reward") from None
            object.__setattr__(self, "reward", reward)
        super().__post_init__()

    def check(self) -> None:
        super().check()
        rate = self.substeps / self.dt
        if abs(rate - round(rate)) > 1e-6:
            raise ConfigError(
                "NavConfig.dt",
                f"substeps / dt must be a whole number of simulation steps per second, "
                f"got {self.substeps} / {self.dt:g} = {rate:g}",
            )

    # ------------------------------------------------------------------ mappings
    @classmethod
    def from_mapping(cls, data: Any, where: str = "") -> NavConfig:
        """A config from a plain mapping of its fields (``reward`` a mapping of
        :class:`RewardConfig` fields); absent keys keep their defaults.

        Raises:
            ConfigError: not a mapping, an unknown key (with a "did you mean" hint) or a bad
                value; the key path starts with ``where`` (``nav.reward.progress``).
        """
        if not isinstance(data, Mapping):
            raise ConfigError(where, f"expected a mapping of NavConfig fields, got {data!r}")
        check_keys(data, NAV_KEYS, where)
        reward = data.get("reward")
        if reward is not None and not isinstance(reward, (Mapping, RewardConfig)):
            raise ConfigError(
                f"{where}.reward" if where else "reward",
                f"expected a mapping of reward weights, got {reward!r}",
            )
        try:
            return cls(**dict(data))
        except ConfigError as exc:
            key = exc.key.split(".", 1)[1] if exc.key.startswith("NavConfig.") else exc.key
            raise ConfigError(key, exc.message, exc.unknown_key).within(where) from None

    def to_dict(self) -> dict[str, Any]:
        """The config as a plain mapping (``reward`` a mapping too) that
        :meth:`from_mapping` reads back to an equal config."""
        out = asdict(self)
        out["perceived_truth"] = list(self.perceived_truth)
        return out

    def with_options(self, **options: Any) -> NavConfig:
        """This config with some fields replaced (checked as :meth:`from_mapping` checks)."""
        if not options:
            return self
        check_keys(options, NAV_KEYS, "NavConfig")
        return replace(self, **options)


#: The keys of a navigation config (its fields, in order).
NAV_KEYS = tuple(f.name for f in fields(NavConfig))


# ---------------------------------------------------------------------- files
def _line_of(exc: ConfigError, marks: dict, root) -> Any:
    """The node an error's key path names: the key's for an unknown key, the value's
    otherwise, the nearest enclosing entry written in the file for a default."""
    probe = exc.key
    while probe and probe not in marks:
        probe = probe.rpartition(".")[0]
    if not probe:
        return root
    knode, vnode = marks[probe]
    return knode if (exc.unknown_key and probe == exc.key) else vnode


def parse_nav_config(text: str, file: str = "<string>", section: str | None = None) -> NavConfig:
    """A :class:`NavConfig` from YAML ``text`` (a mapping of its fields, or with ``section``
    the mapping under that top-level key, e.g. a recipe's ``nav``); ``file`` names it in
    errors. A relative ``scenario`` path that exists next to the file is read from there.

    Raises:
        NavConfigError: ``FILE:LINE: key.path: message`` for YAML that does not parse, a key
            or value that is not valid, or a missing ``section``.
    """
    from ..scenario.parse import NodeParser, compose_yaml, plain_value

    root = compose_yaml(text, file, "a mapping of navigation settings", NavConfigError)
    p = NodeParser(file)
    node, where = root, ""
    if section is not None:
        if not isinstance(root, yaml.MappingNode):
            raise NavConfigError(file, 1, "", f"expected a mapping with a '{section}' key")
        entries = {k.value: (k, v) for k, v in root.value if isinstance(k, yaml.ScalarNode)}
        if section not in entries:
            raise NavConfigError(file, 1, section, "required key missing")
        node, where = entries[section][1], section
    if not isinstance(node, yaml.MappingNode):
        raise NavConfigError(
            file,
            node.start_mark.line + 1,
            where,
            "expected a mapping of navigation settings (scenario, observation, robot, ...)",
        )
    marks: dict = {}
    try:
        data = plain_value(p, node, where, marks)
    except ScenarioError as exc:
        raise NavConfigError(exc.file, exc.line, exc.path.lstrip("."), exc.message) from None
    marks = {k.lstrip("."): v for k, v in marks.items()}
    scenario = data.get("scenario")
    if isinstance(scenario, str) and file != "<string>":
        beside = Path(file).parent / scenario
        if not Path(scenario).is_absolute() and beside.is_file():
            data["scenario"] = str(beside)
    try:
        return NavConfig.from_mapping(data, where)
    except ConfigError as exc:
        at = _line_of(exc, marks, node)
        raise NavConfigError(file, at.start_mark.line + 1, exc.key, exc.message) from None


def load_nav_config(path: str | Path, section: str | None = None) -> NavConfig:
    """Read a :class:`NavConfig` from a YAML file (see :func:`parse_nav_config`).

    Raises:
        FileNotFoundError: no such file; NavConfigError: not UTF-8 or not a valid config.
    """
    from ..scenario.parse import read_text

    return parse_nav_config(read_text(path, NavConfigError), str(path), section)
