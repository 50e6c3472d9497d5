"""Stress plans: a base scenario, a duration, seeds and axes of fixed severity levels.

A plan is a YAML file, validated as strictly as a scenario (the same YAML-node walker,
:class:`simcrowd.scenario.parse.NodeParser`): an unknown key, a wrong type, an impossible level
raises :class:`PlanError` ``FILE:LINE: key.path: message`` with a "did you mean" hint::

    name: default
    description: what the plan is for
    scenario: campus            # a shipped scenario's name or a file (relative to the plan first)
    duration: 60                # seconds simulated per cell
    seeds: 0-2                  # or [0, 1, 2]
    noise: clean                # the base noise preset every axis starts from
    axes:
      - name: box_jitter        # letters, digits, _ and - (a folder name of the cache)
        description: detector box centre jitter (std, fraction of the box size)
        unit: fraction of box size
        parameter: sensor.noise.detector.center_sigma
        levels: [0, 0.05, 0.1, 0.2, 0.3]   # the clean (base) value first

Every axis sets one knob (:data:`KNOBS`) and leaves the rest of the base set-up as it is:

* ``sensor.noise.detector.FIELD``, ``sensor.noise.tracker.FIELD``: a field of
  :class:`~simcrowd.sensors.config.DetectorNoise` / :class:`~simcrowd.sensors.config.TrackerNoise`
  over the base preset (``center_sigma`` box jitter, ``miss_base`` misses, ``fp_rate`` false
  positives, ``switch_prob`` identity switches, ``max_gap`` fragmentation, ...);
* ``sensor.visibility.FIELD``: a field of :class:`~simcrowd.sensors.config.VisibilityConfig`
  (``max_range``: camera range, meters);
* ``scenario.KNOB``: a factor of the scenario through
  :class:`simcrowd.datasets.randomize.Variation` / :func:`~simcrowd.datasets.randomize.apply_variation`
  (:data:`SCENARIO_KNOBS`: ``density``, ``group_spacing``, ``speed``, ``group_share``,
  ``join_leave_rate``, ``join_rate``, ``leave_rate``, ``standing_scale``);
* ``windows.length``, ``windows.stride``: frames per evaluation window and frames between
  window frames (JRDB-Act: 16 and 2) of :func:`simcrowd.sensors.windows.recording_samples`.

**The clean level first.** ``levels[0]`` must be the knob's value in the base set-up (the
scenario's sensor with the plan's noise preset; factor 1 for ``scenario.*``; 16 and 2 for
``windows.*``): every curve starts at the same clean cell, and a plan whose first level is
something else is an error. Levels are distinct; at least two.

**Cells and seeds.** A cell is (axis, level, seed). Its world is simulated with seed ``s``
(the plan seed, :class:`simcrowd.crowd.simulation.Simulation`) and its sensor noise is drawn with
:func:`~simcrowd.sensors.pipeline.sensor_rng` of the same ``s``, whatever the axis and the
level: common random numbers, so that two levels of an axis differ only in the knob (the same
people walk the same paths, the same random draws decide jitter and misses) and a curve's
steps are not drowned by the crowd's seed-to-seed spread. Consequences: the cells of all
sensor and window axes of one seed share one simulated world, and the clean cells of all axes
are one and the same cell. :func:`cell_definition` lists everything a cell depends on;
:func:`cell_key` hashes it (the cache key).
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from groupdet.errors import ConfigError, did_you_mean

from .. import __version__
from ..datasets.generate import parse_seeds
from ..errors import GenerateError, ScenarioError, ScenarioNotFoundError, SimcrowdError
from ..scenario import Scenario, open_scenario
from ..scenario.catalog import SCENARIOS_DIR, resolve_reference
from ..scenario.parse import NodeParser, compose_yaml, read_text
from ..sensors.config import PRESETS, SensorConfig
from .knobs import (
    KNOBS,
    SCENARIO_KNOBS,
    CellSetup,
    Knob,
    _as_kind,
    base_value,
    cell_setup,
    identity_variation,
)

__all__ = [
    "PlanError",
    "StressError",
    "PLANS_DIR",
    "Knob",
    "KNOBS",
    "SCENARIO_KNOBS",
    "Axis",
    "StressPlan",
    "CellSetup",
    "parse_plan",
    "load_plan",
    "open_plan",
    "available_plans",
    "identity_variation",
    "cell_setup",
    "cell_definition",
    "cell_key",
    "world_key",
    "MIN_DURATION",
]

#: The shipped plans (``simcrowd stress default`` finds ``simcrowd/scenarios/stress/default.yaml``).
PLANS_DIR = SCENARIOS_DIR / "stress"
#: Seconds a cell needs at least: one key frame (15 frames at 15 fps) after 2 s of tracks.
MIN_DURATION = 3.0
#: Bumped when the cache's cell content changes meaning.
CACHE_VERSION = 1


class PlanError(ScenarioError):
    """A stress plan file is invalid; ``str()`` is ``FILE:LINE: key.path: message``."""


class StressError(SimcrowdError, ValueError):
    """A bad ``simcrowd stress`` argument or output folder (one-line message)."""


# ----------------------------------------------------------------------------- records


@dataclass(frozen=True)
class Axis:
    """One axis of a plan.

    Attributes:
        name: its name (a folder of the cache: letters, digits, ``_``, ``-``).
        description: what it varies, for plot titles.
        unit: the unit of the levels, for plot axes.
        parameter: the knob (a key of :data:`KNOBS`).
        levels: the severity values, the clean (base) value first.
    """

    name: str
    description: str
    unit: str
    parameter: str
    levels: tuple[Any, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "unit": self.unit,
            "parameter": self.parameter,
            "levels": list(self.levels),
        }


@dataclass(frozen=True, eq=False)
class StressPlan:
    """A validated stress plan.

    Attributes:
        name, description: as written.
        scenario: the base scenario (parsed; ``scenario.path`` its file).
        duration: seconds simulated per cell.
        seeds: the seeds, sorted, distinct.
        noise: the base noise preset's name.
        sensor: the base sensor (the scenario's with ``noise`` in place of its preset).
        axes: the axes in file order.
        path: the plan file.
    """

    name: str
    description: str
    scenario: Scenario
    duration: float
    seeds: tuple[int, ...]
    noise: str
    sensor: SensorConfig
    axes: tuple[Axis, ...]
    path: str

    def axis(self, name: str) -> Axis:
        return next(a for a in self.axes if a.name == name)

    def with_overrides(
        self, seeds: list[int] | None = None, duration: float | None = None
    ) -> StressPlan:
        """The plan with ``--seeds`` / ``--duration`` in place of its own (None: kept)."""
        return replace(
            self,
            seeds=self.seeds if seeds is None else tuple(sorted(set(int(s) for s in seeds))),
            duration=self.duration if duration is None else float(duration),
        )

    def cells(self) -> list[tuple[str, int, int]]:
        """Every ``(axis name, level index, seed)``, in plan order."""
        return [(a.name, i, s) for a in self.axes for i in range(len(a.levels)) for s in self.seeds]

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "scenario": self.scenario.name,
            "scenario_file": str(self.scenario.path),
            "duration": self.duration,
            "seeds": list(self.seeds),
            "noise": self.noise,
            "axes": [a.to_dict() for a in self.axes],
        }


def _digest(obj: Any) -> str:
    return hashlib.sha256(
        json.dumps(obj, sort_keys=True, separators=(",", ":")).encode("utf-8")
    ).hexdigest()


def _file_sha(path: str) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""


def world_definition(plan: StressPlan, setup: CellSetup, seed: int) -> dict[str, Any]:
    """Everything the simulated world of a cell depends on (JSON-ready)."""
    return {
        "simcrowd": __version__,
        "scenario": {"name": plan.scenario.name, "sha256": _file_sha(str(plan.scenario.path))},
        "duration": float(plan.duration),
        "world_seed": int(seed),
        "variation": setup.variation.to_dict(),
    }


def cell_definition(plan: StressPlan, setup: CellSetup, seed: int) -> dict[str, Any]:
    """Everything a cell's windows depend on (JSON-ready): the world, the sensor and its
    seed, the window parameters and :data:`CACHE_VERSION`."""
    return {
        "cache_version": CACHE_VERSION,
        "world": world_definition(plan, setup, seed),
        "sensor_seed": int(seed),
        "sensor": setup.sensor.to_dict(),
        "windows": {
            "length": setup.length,
            "stride": setup.stride,
            "step": setup.step,
            "box_source": "detections",
        },
    }


def cell_key(definition: dict[str, Any]) -> str:
    """The cache key of a cell: SHA-256 of its canonical JSON :func:`cell_definition`."""
    return _digest(definition)


def world_key(definition: dict[str, Any]) -> str:
    """The key of a cell's world (cells with one world key share one simulation)."""
    return _digest(definition["world"])


# ----------------------------------------------------------------------------- parsing

_TOP_KEYS = {
    "name": True,
    "description": False,
    "scenario": True,
    "duration": True,
    "seeds": True,
    "noise": False,
    "axes": True,
}
_AXIS_KEYS = {"name": True, "description": True, "unit": True, "parameter": True, "levels": True}
_AXIS_NAME = re.compile(r"[A-Za-z0-9_-]+")


class _PlanParser(NodeParser):
    def fail(self, node: yaml.Node | None, path: str, msg: str) -> PlanError:
        line = node.start_mark.line + 1 if node is not None else None
        return PlanError(self.file, line, path, msg)


def _fmt(v: Any) -> str:
    return "null" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


def _scenario(p: _PlanParser, node: yaml.Node, file: str) -> Scenario:
    spec = p.string(node, "scenario")
    try:
        return open_scenario(resolve_reference(spec, file))
    except ScenarioNotFoundError as exc:
        raise p.fail(node, "scenario", str(exc)) from None
    except ScenarioError as exc:
        raise p.fail(node, "scenario", f"the scenario is invalid: {exc}") from None


def _seeds(p: _PlanParser, node: yaml.Node) -> tuple[int, ...]:
    if isinstance(node, yaml.SequenceNode):
        seeds = [p.integer(n, f"seeds[{i}]", 0) for i, n in enumerate(p.seq(node, "seeds", 1))]
        if len(set(seeds)) != len(seeds):
            raise p.fail(node, "seeds", f"expected distinct seeds, got {seeds}")
        return tuple(sorted(seeds))
    value = p.scalar(node, "seeds")
    if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
        return (int(value),)
    try:
        return tuple(parse_seeds(str(value)))
    except GenerateError:
        raise p.fail(
            node,
            "seeds",
            f'expected a list of integers >= 0 or a range like "0-2" or "0,3,5-7", got {value!r}',
        ) from None


def _axis(
    p: _PlanParser, node: yaml.Node, path: str, scenario: Scenario, sensor: SensorConfig, noise: str
) -> Axis:
    m = p.mapping(node, path, _AXIS_KEYS)
    name = p.string(m["name"][1], f"{path}.name")
    if not _AXIS_NAME.fullmatch(name):
        raise p.fail(
            m["name"][1],
            f"{path}.name",
            f"expected letters, digits, '_' and '-' only (a folder name), got {name!r}",
        )
    description = p.string(m["description"][1], f"{path}.description").strip()
    unit = p.string(m["unit"][1], f"{path}.unit").strip()
    for key, text in (("description", description), ("unit", unit)):
        if not text:
            raise p.fail(m[key][1], f"{path}.{key}", "expected a non-empty text")
    pnode = m["parameter"][1]
    parameter = p.string(pnode, f"{path}.parameter")
    if parameter not in KNOBS:
        raise p.fail(
            pnode,
            f"{path}.parameter",
            f"unknown parameter '{parameter}'; {did_you_mean(parameter, KNOBS, 'known parameters:')}",
        )
    level_nodes = p.seq(m["levels"][1], f"{path}.levels", 2)
    levels: list[Any] = []
    for i, ln in enumerate(level_nodes):
        where = f"{path}.levels[{i}]"
        value = p.scalar(ln, where)
        try:
            value = _as_kind(value, KNOBS[parameter].value)
            cell_setup(scenario, sensor, parameter, value)
        except ConfigError as exc:
            raise p.fail(ln, where, f"{parameter} = {_fmt(value)}: {exc.message}") from None
        except (ValueError, ScenarioError) as exc:
            raise p.fail(
                ln, where, f"{parameter} = {_fmt(value)}: {getattr(exc, 'message', exc)}"
            ) from None
        if value in levels:
            raise p.fail(ln, where, f"level {_fmt(value)} given twice; levels must be distinct")
        levels.append(value)
    clean = base_value(parameter, sensor)
    if levels[0] != clean:
        base = (
            f"noise preset '{noise}' of scenario {scenario.name}"
            if parameter.startswith("sensor.")
            else "the base set-up"
        )
        raise p.fail(
            level_nodes[0],
            f"{path}.levels[0]",
            f"the first level must be the clean (base) value of {parameter}, "
            f"{_fmt(clean)} under {base}; got {_fmt(levels[0])} (put the clean level first)",
        )
    return Axis(name, description, unit, parameter, tuple(levels))


def parse_plan(text: str, file: str = "<string>") -> StressPlan:
    """Parse and validate stress plan YAML ``text``; ``file`` names it in errors and is the
    folder a relative ``scenario`` path is looked for in first.

    Raises:
        PlanError: ``FILE:LINE: key.path: message`` (see the module docstring).
    """
    root = compose_yaml(text, file, "a stress plan mapping", PlanError)
    p = _PlanParser(file)
    top = p.mapping(root, "", _TOP_KEYS)
    name = p.string(top["name"][1], "name")
    description = p.string(top["description"][1], "description") if "description" in top else ""
    scenario = _scenario(p, top["scenario"][1], file)
    duration = p.number(top["duration"][1], "duration", MIN_DURATION)
    seeds = _seeds(p, top["seeds"][1])
    noise = scenario.sensor.noise.name.removesuffix("+custom")
    if "noise" in top:
        noise = p.string(top["noise"][1], "noise")
        if noise not in PRESETS:
            raise p.fail(
                top["noise"][1],
                "noise",
                f"unknown noise preset '{noise}'; {did_you_mean(noise, PRESETS)}",
            )
    sensor = scenario.sensor.with_noise(noise)
    axes: list[Axis] = []
    for i, an in enumerate(p.seq(top["axes"][1], "axes", 1)):
        axis = _axis(p, an, f"axes[{i}]", scenario, sensor, noise)
        if any(a.name == axis.name for a in axes):
            raise p.fail(an, f"axes[{i}].name", f"axis name '{axis.name}' used twice")
        axes.append(axis)
    return StressPlan(
        name, description, scenario, duration, seeds, noise, sensor, tuple(axes), file
    )


def load_plan(path: str | Path) -> StressPlan:
    """Read and validate a plan file.

    Raises:
        FileNotFoundError: no such file; :class:`PlanError`: not UTF-8, not YAML, not a plan.
    """
    return parse_plan(read_text(path, PlanError), str(path))


def available_plans(folder: str | Path | None = None) -> dict[str, Path]:
    """``{name: file}`` of the shipped plans (``simcrowd/scenarios/stress/*.yaml``), by file stem."""
    folder = PLANS_DIR if folder is None else Path(folder)
    return (
        {p.stem: p for p in sorted(folder.glob("*.yaml")) if p.is_file()} if folder.is_dir() else {}
    )


def open_plan(spec: str | Path) -> StressPlan:
    """The plan ``spec`` names: an existing file, else a shipped plan's name (``default``).

    Raises:
        StressError: neither (the message suggests a close name and lists the shipped plans).
        PlanError: the file is not a valid plan.
    """
    path = Path(spec)
    if path.is_file():
        return load_plan(path)
    if path.is_dir():
        raise StressError(f"plan {spec}: is a folder, expected a stress plan YAML file")
    known = available_plans()
    stem = path.stem if path.suffix in (".yaml", ".yml") and path.parent == Path(".") else str(spec)
    if stem in known:
        return load_plan(known[stem])
    hint = did_you_mean(stem, known, "shipped plans:")
    raise StressError(f"plan {spec}: no such file or shipped plan; {hint}")
