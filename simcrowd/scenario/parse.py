"""Scenario files: the YAML node tree -> validated :mod:`.spec` records.

Validation is strict: an unknown key, a wrong type or an impossible value (a negative
speed, a spawn area crossing a wall, a route naming no waypoint, more people than a spawn
area fits, a run that would write more than 20 GB) raises
:class:`~simcrowd.errors.ScenarioError` naming the file, the line and the key path
(``FILE:LINE: sources[0].rate: message``), with a "did you mean" suggestion for misspelt
keys and names. Lines come from the YAML node tree (``yaml.compose``, :mod:`.nodes`), so
every value keeps its position in the file. Types and ranges are checked section by section
(:mod:`.sections`, the ranges of :data:`.limits.LIMITS`); what the records check themselves
(:meth:`.spec.Scenario.check`: names, places, capacities) comes back at the line of the
entry it names. The ``sensor:`` section is parsed by
:func:`simcrowd.sensors.config.sensor_config_from_dict`; its
:class:`~groupdet.errors.ConfigError` key path is turned into the line of that entry.

All lengths are meters, times seconds, rates per second.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace
from pathlib import Path

from groupdet.errors import ConfigError

from ..crowd.state import RobotPose
from ..errors import ScenarioError
from ..sensors.config import SensorConfig, sensor_config_from_dict
from . import sections
from .nodes import NodeParser, compose_yaml, get, plain_value, read_text
from .spec import DEFAULT_GROUP_SIZES, PeopleSpec, Rect, RobotSpec, Scenario

__all__ = [
    "parse_scenario",
    "load_scenario",
    "NodeParser",
    "plain_value",
    "compose_yaml",
    "read_text",
    "SCENARIO_KEYS",
]

_TOP_KEYS = {
    "name": True,
    "description": False,
    "duration": True,
    "seed": False,
    "fps": False,
    "steps_per_frame": False,
    "world": True,
    "people": False,
    "group_sizes": False,
    "waypoints": False,
    "sinks": False,
    "sources": False,
    "formations": False,
    "queues": False,
    "robot": False,
    "sensor": False,
    "group_spacing": False,
    "nav": False,
}
#: The top-level keys of a scenario file.
SCENARIO_KEYS = tuple(_TOP_KEYS)


def _sensor_error(p: NodeParser, exc: ConfigError, marks: dict, section) -> ScenarioError:
    """A :class:`ScenarioError` at the line of the entry ``exc.key`` names (its key's line for
    an unknown key, its value's otherwise; the nearest enclosing entry for a default)."""
    key = exc.key
    probe = key
    while probe and probe not in marks:
        probe = probe.rpartition(".")[0]
    if probe:
        knode, vnode = marks[probe]
        node = knode if (exc.unknown_key and probe == key) else vnode
    else:
        node = section
    return p.fail(node, key, exc.message)


def _place_camera(sensor: SensorConfig, bounds: Rect, robot: RobotSpec | None) -> SensorConfig:
    """A camera with a ``pose`` field but no pose, in a world without a robot, stands at the
    centre of the world bounds, facing +x."""
    cam = sensor.camera
    if robot is not None or "pose" not in {f.name for f in fields(cam)} or cam.pose is not None:
        return sensor
    cx, cy = bounds.center
    return replace(sensor, camera=replace(cam, pose=RobotPose(float(cx), float(cy), 0.0)))


def _timing(p: NodeParser, top: dict, root) -> tuple[int, int]:
    """``(fps, steps_per_frame)``: the file's rules (the ETH/UCY export's 0.4 s step)."""
    fps = get(top, "fps", lambda n, q: p.limited(n, q, "Scenario.fps"), 15, "")
    if abs(fps * 0.4 - round(fps * 0.4)) > 1e-9:
        raise p.fail(
            top["fps"][1],
            "fps",
            f"0.4 s (the ETH/UCY export step) must be a whole number of frames: use 5, 10, 15, 20, 25 or 30, got {fps}",
        )
    spf = get(
        top,
        "steps_per_frame",
        lambda n, q: p.limited(n, q, "Scenario.steps_per_frame"),
        max(1, math.ceil(30 / fps)),
        "",
    )
    if 1.0 / (fps * spf) > 0.05 + 1e-12:
        node = (
            top["steps_per_frame"][1]
            if "steps_per_frame" in top
            else top.get("fps", (None, root))[1]
        )
        raise p.fail(
            node,
            "steps_per_frame",
            f"the simulation step 1 / (fps * steps_per_frame) must be <= 0.05 s, got {1.0 / (fps * spf):.4g} s",
        )
    return fps, spf


def parse_scenario(text: str, file: str = "<string>") -> Scenario:
    """Parse and validate scenario YAML ``text``; ``file`` names it in error messages."""
    root = compose_yaml(text, file, "a scenario mapping")
    p = NodeParser(file, root)
    top = p.mapping(root, "", _TOP_KEYS)

    name = p.string(top["name"][1], "name")
    description = get(top, "description", p.string, "", "")
    duration = p.limited(top["duration"][1], "duration", "Scenario.duration")
    seed = get(top, "seed", lambda n, q: p.limited(n, q, "Scenario.seed"), 0, "")
    fps, spf = _timing(p, top, root)

    w = p.mapping(top["world"][1], "world", {"bounds": True, "walls": False, "obstacles": False})
    bounds = p.rect(w["bounds"][1], "world.bounds")
    walls = tuple(
        p.points(n, f"world.walls[{i}]", 2)
        for i, n in enumerate(get(w, "walls", p.seq, [], "world"))
    )
    obstacles = tuple(
        p.points(n, f"world.obstacles[{i}]", 3)
        for i, n in enumerate(get(w, "obstacles", p.seq, [], "world"))
    )

    keys = {k: False for k in sections.DIST_DEFAULTS}
    people_m = p.mapping(top["people"][1], "people", keys) if "people" in top else {}
    dists = {
        k: (sections.distribution(p, people_m[k][1], f"people.{k}", d) if k in people_m else d)
        for k, d in sections.DIST_DEFAULTS.items()
    }
    people = PeopleSpec(**dists)
    group_sizes = get(
        top, "group_sizes", lambda n, q: sections.group_sizes(p, n, q), DEFAULT_GROUP_SIZES, ""
    )
    waypoints = sections.waypoints(p, top["waypoints"][1]) if "waypoints" in top else {}
    sinks = sections.sinks(p, top["sinks"][1]) if "sinks" in top else {}
    queues = sections.queues(p, get(top, "queues", p.seq, [], ""))
    sources = sections.sources(p, get(top, "sources", p.seq, [], ""), group_sizes)
    formations = sections.formations(p, get(top, "formations", p.seq, [], ""))
    robot = sections.robot(p, top["robot"][1]) if "robot" in top else None

    # sensor: validated by simcrowd.sensors.config; its errors come back with the entry's line.
    marks: dict = {}
    sensor_values = plain_value(p, top["sensor"][1], "sensor", marks) if "sensor" in top else None
    try:
        sensor = sensor_config_from_dict(sensor_values, where="sensor")
    except ConfigError as exc:
        raise _sensor_error(p, exc, marks, top["sensor"][1] if "sensor" in top else root) from None
    sensor = _place_camera(sensor, bounds, robot)
    nav = sections.nav(p, top["nav"][1]) if "nav" in top else None
    spacing = get(
        top, "group_spacing", lambda n, q: p.limited(n, q, "Scenario.group_spacing"), 1.0, ""
    )
    try:
        return Scenario(
            name,
            description,
            duration,
            seed,
            fps,
            spf,
            bounds,
            walls,
            obstacles,
            people,
            group_sizes,
            waypoints,
            sinks,
            sources,
            formations,
            queues,
            robot,
            sensor,
            file,
            spacing,
            nav,
        )
    except ScenarioError as exc:  # what the records check: at the line of the entry named
        raise p.fail(p.at(exc.path, root), exc.path, exc.message) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        FileNotFoundError: no such file; :class:`~simcrowd.errors.ScenarioError`: not
            UTF-8 text, not valid YAML, or not a valid scenario.
    """
    return parse_scenario(read_text(path), str(path))
