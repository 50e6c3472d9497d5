"""Scenario files: the YAML node tree -> validated :mod:`.spec` records.

Validation is strict: an unknown key, a wrong type or an impossible value (a negative
speed, a spawn area crossing a wall, a route naming no waypoint) raises
:class:`~simcrowd.errors.ScenarioError` naming the file, the line and the key path
(``FILE:LINE: sources[0].rate: message``), with a "did you mean" suggestion for misspelt
keys and names. Lines come from the YAML node tree (``yaml.compose``), so every value
keeps its position in the file. The ``sensor:`` section is parsed by
:func:`simcrowd.sensors.config.sensor_config_from_dict`; its
:class:`~groupdet.errors.ConfigError` key path is turned into the line of that entry.

All lengths are meters, times seconds, rates per second.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import yaml

from groupdet.errors import ConfigError, did_you_mean

from ..crowd.state import RobotPose
from ..errors import ScenarioError
from ..sensors.config import SensorConfig, sensor_config_from_dict
from .spec import (
    DEFAULT_GROUP_SIZES,
    Distribution,
    Formation,
    NavSpec,
    PeopleSpec,
    Queue,
    Rect,
    RobotSpec,
    Scenario,
    Sink,
    Source,
    Waypoint,
)

__all__ = ["parse_scenario", "load_scenario", "NodeParser", "plain_value", "SCENARIO_KEYS"]

_SC = yaml.constructor.SafeConstructor()


class NodeParser:
    """Walks the YAML node tree; every error names file, line and key path."""

    def __init__(self, file: str):
        self.file = file

    def fail(self, node: yaml.Node | None, path: str, msg: str) -> ScenarioError:
        line = node.start_mark.line + 1 if node is not None else None
        return ScenarioError(self.file, line, path, msg)

    def mapping(self, node, path, keys: dict[str, bool]) -> dict[str, tuple[yaml.Node, yaml.Node]]:
        """Check a mapping: only ``keys`` allowed, those with True required.

        Returns ``{key: (key_node, value_node)}``.
        """
        if not isinstance(node, yaml.MappingNode):
            raise self.fail(node, path, f"expected a mapping, got {_kind(node)}")
        out: dict[str, tuple[yaml.Node, yaml.Node]] = {}
        for knode, vnode in node.value:
            key = _SC.construct_object(knode)
            sub = f"{path}.{key}" if path else str(key)
            if not isinstance(key, str):
                raise self.fail(knode, sub, "keys must be strings")
            if key in out:
                raise self.fail(knode, sub, "duplicate key")
            if key not in keys:
                raise self.fail(
                    knode, sub, f"unknown key '{key}'; {did_you_mean(key, keys, 'allowed keys:')}"
                )
            out[key] = (knode, vnode)
        for key, required in keys.items():
            if required and key not in out:
                raise self.fail(node, f"{path}.{key}" if path else key, "required key missing")
        return out

    def scalar(self, node, path) -> Any:
        if not isinstance(node, yaml.ScalarNode):
            raise self.fail(node, path, f"expected a single value, got {_kind(node)}")
        return _SC.construct_object(node)

    def number(
        self, node, path, lo: float | None = None, hi: float | None = None, lo_open: bool = False
    ) -> float:
        v = self.scalar(node, path)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(node, path, f"expected a finite number, got {v!r}")
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            op = ">" if lo_open else ">="
            raise self.fail(node, path, f"expected a number {op} {lo:g}, got {v:g}")
        if hi is not None and v > hi:
            raise self.fail(node, path, f"expected a number <= {hi:g}, got {v:g}")
        return v

    def integer(self, node, path, lo: int | None = None, hi: int | None = None) -> int:
        v = self.scalar(node, path)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(node, path, f"expected an integer, got {v!r}")
        if lo is not None and v < lo:
            raise self.fail(node, path, f"expected an integer >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.fail(node, path, f"expected an integer <= {hi}, got {v}")
        return int(v)

    def string(self, node, path) -> str:
        v = self.scalar(node, path)
        if not isinstance(v, str):
            raise self.fail(node, path, f"expected a string, got {v!r}")
        return v

    def boolean(self, node, path) -> bool:
        v = self.scalar(node, path)
        if not isinstance(v, bool):
            raise self.fail(node, path, f"expected true or false, got {v!r}")
        return v

    def seq(self, node, path, min_len: int = 0) -> list[yaml.Node]:
        if not isinstance(node, yaml.SequenceNode):
            raise self.fail(node, path, f"expected a list, got {_kind(node)}")
        if len(node.value) < min_len:
            raise self.fail(
                node, path, f"expected at least {min_len} entries, got {len(node.value)}"
            )
        return list(node.value)

    def point(self, node, path) -> tuple[float, float]:
        items = self.seq(node, path)
        if len(items) != 2:
            raise self.fail(node, path, f"expected a point [x, y], got {len(items)} numbers")
        return (self.number(items[0], f"{path}[0]"), self.number(items[1], f"{path}[1]"))

    def points(self, node, path, min_len: int) -> tuple[tuple[float, float], ...]:
        return tuple(
            self.point(n, f"{path}[{i}]") for i, n in enumerate(self.seq(node, path, min_len))
        )

    def rect(self, node, path) -> Rect:
        items = self.seq(node, path)
        if len(items) != 4:
            raise self.fail(
                node, path, f"expected a rectangle [x0, y0, x1, y1], got {len(items)} numbers"
            )
        x0, y0, x1, y1 = (self.number(n, f"{path}[{i}]") for i, n in enumerate(items))
        if not (x0 < x1 and y0 < y1):
            raise self.fail(
                node, path, f"expected x0 < x1 and y0 < y1, got [{x0:g}, {y0:g}, {x1:g}, {y1:g}]"
            )
        return Rect(x0, y0, x1, y1)


def _kind(node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "a mapping"
    if isinstance(node, yaml.SequenceNode):
        return "a list"
    return repr(_SC.construct_object(node))


def _get(m: dict, key: str, conv: Callable, default: Any, path: str) -> Any:
    if key not in m:
        return default
    return conv(m[key][1], f"{path}.{key}" if path else key)


_DIST_DEFAULTS = {
    # Weidmann 1993: free walking speed 1.34 +- 0.26 m/s.
    "speed": Distribution(1.34, 0.26, 0.5, 2.2),
    # Shoulder half-width; body ellipse approximated by a disc.
    "radius": Distribution(0.23, 0.02, 0.18, 0.28),
    "height": Distribution(1.70, 0.09, 1.45, 2.00),
    "mass": Distribution(72.0, 12.0, 45.0, 110.0),
}


def _distribution(
    p: NodeParser, node, path, default: Distribution, positive: bool = True
) -> Distribution:
    m = p.mapping(node, path, {"mean": False, "std": False, "min": False, "max": False})
    lo = 0.0 if positive else None
    mean = _get(m, "mean", lambda n, q: p.number(n, q, lo, lo_open=True), default.mean, path)
    std = _get(m, "std", lambda n, q: p.number(n, q, 0.0), default.std, path)
    mn = _get(m, "min", lambda n, q: p.number(n, q, lo, lo_open=True), min(default.min, mean), path)
    mx = _get(m, "max", lambda n, q: p.number(n, q, lo, lo_open=True), max(default.max, mean), path)
    if not mn <= mean <= mx:
        raise p.fail(node, path, f"expected min <= mean <= max, got {mn:g} <= {mean:g} <= {mx:g}")
    return Distribution(mean, std, mn, mx)


def _group_sizes(p: NodeParser, node, path) -> tuple[tuple[int, float], ...]:
    if not isinstance(node, yaml.MappingNode):
        raise p.fail(node, path, f"expected a mapping size: weight, got {_kind(node)}")
    out = []
    for knode, vnode in node.value:
        size = p.integer(knode, f"{path}.<key>", 1, 12)
        w = p.number(vnode, f"{path}.{size}", 0.0)
        out.append((size, w))
    total = sum(w for _, w in out)
    if total <= 0:
        raise p.fail(node, path, "expected at least one positive weight")
    return tuple(sorted((s, w / total) for s, w in out))


def _segments_intersect(a, b, c, d) -> bool:
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < 0) and (o3 * o4 < 0)


def _point_in_polygon(x: float, y: float, poly) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def _rect_crosses_segment(r: Rect, a, b) -> bool:
    if r.contains(*a) or r.contains(*b):
        return True
    corners = [(r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1), (r.x0, r.y1)]
    return any(_segments_intersect(a, b, corners[i], corners[(i + 1) % 4]) for i in range(4))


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


def _plain(p: NodeParser, node, path: str, marks: dict) -> Any:
    """The Python value of a YAML node (mappings with string keys, no duplicates), recording
    ``marks[key path] = (key node, value node)`` for every mapping entry."""
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for knode, vnode in node.value:
            key = _SC.construct_object(knode)
            sub = f"{path}.{key}"
            if not isinstance(key, str):
                raise p.fail(knode, sub, "keys must be strings")
            if key in out:
                raise p.fail(knode, sub, "duplicate key")
            marks[sub] = (knode, vnode)
            out[key] = _plain(p, vnode, sub, marks)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_plain(p, n, f"{path}[{i}]", marks) for i, n in enumerate(node.value)]
    return _SC.construct_object(node)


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


def compose_yaml(
    text: str, file: str, expected: str, error: type[ScenarioError] = ScenarioError
) -> yaml.Node:
    """The YAML node tree of ``text`` (every value keeps its line), for the strictly validated
    files (scenarios, check suites, stress plans).

    Raises:
        ScenarioError: (or ``error``, a subclass) ``FILE:LINE: not valid YAML: ...``, or
            ``FILE:1: empty file; expected <expected>``.
    """
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        raise error(file, line, "", f"not valid YAML: {getattr(exc, 'problem', exc)}") from None
    if root is None:
        raise error(file, 1, "", f"empty file; expected {expected}")
    return root


def read_text(path: str | Path, error: type[ScenarioError] = ScenarioError) -> str:
    """The UTF-8 text of a strictly validated file (scenario, check suite, stress plan).

    Raises:
        FileNotFoundError: no such file; ``error`` (a :class:`ScenarioError`): not UTF-8.
    """
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(str(path), None, "", f"not UTF-8 text ({exc.reason})") from None


def parse_scenario(text: str, file: str = "<string>") -> Scenario:
    """Parse and validate scenario YAML ``text``; ``file`` names it in error messages."""
    root = compose_yaml(text, file, "a scenario mapping")
    p = NodeParser(file)
    top = p.mapping(root, "", _TOP_KEYS)

    name = p.string(top["name"][1], "name")
    description = _get(top, "description", p.string, "", "")
    duration = p.number(top["duration"][1], "duration", 0.0, lo_open=True)
    seed = _get(top, "seed", lambda n, q: p.integer(n, q, 0), 0, "")
    fps = _get(top, "fps", lambda n, q: p.integer(n, q, 1, 120), 15, "")
    if abs(fps * 0.4 - round(fps * 0.4)) > 1e-9:
        raise p.fail(
            top["fps"][1],
            "fps",
            f"0.4 s (the ETH/UCY export step) must be a whole number of frames: use 5, 10, 15, 20, 25 or 30, got {fps}",
        )
    spf = _get(
        top,
        "steps_per_frame",
        lambda n, q: p.integer(n, q, 1, 100),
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

    # world
    wnode = top["world"][1]
    w = p.mapping(wnode, "world", {"bounds": True, "walls": False, "obstacles": False})
    bounds = p.rect(w["bounds"][1], "world.bounds")
    walls = tuple(
        p.points(n, f"world.walls[{i}]", 2)
        for i, n in enumerate(_get(w, "walls", p.seq, [], "world"))
    )
    obstacles = tuple(
        p.points(n, f"world.obstacles[{i}]", 3)
        for i, n in enumerate(_get(w, "obstacles", p.seq, [], "world"))
    )
    for i, line in enumerate(walls):
        for j, (x, y) in enumerate(line):
            if not bounds.contains(x, y):
                raise p.fail(
                    w["walls"][1].value[i].value[j],
                    f"world.walls[{i}][{j}]",
                    f"point ({x:g}, {y:g}) lies outside world.bounds",
                )

    segs: list = []
    for line in walls:
        segs += list(zip(line[:-1], line[1:]))
    for poly in obstacles:
        segs += list(zip(poly, poly[1:] + poly[:1]))

    def check_free(x, y, node, path, what):
        if not bounds.contains(x, y):
            raise p.fail(node, path, f"{what} ({x:g}, {y:g}) lies outside world.bounds")
        for k, poly in enumerate(obstacles):
            if _point_in_polygon(x, y, poly):
                raise p.fail(node, path, f"{what} ({x:g}, {y:g}) lies inside world.obstacles[{k}]")

    def check_area(r: Rect, node, path, what):
        if not (bounds.contains(r.x0, r.y0) and bounds.contains(r.x1, r.y1)):
            raise p.fail(node, path, f"{what} lies outside world.bounds")
        for k, poly in enumerate(obstacles):
            if _point_in_polygon(*r.center, poly):
                raise p.fail(node, path, f"{what} lies inside world.obstacles[{k}]")
        for a, b in segs:
            if _rect_crosses_segment(r, a, b):
                raise p.fail(
                    node,
                    path,
                    f"{what} crosses the wall segment ({a[0]:g}, {a[1]:g})-({b[0]:g}, {b[1]:g})",
                )

    # people
    people_m = (
        p.mapping(top["people"][1], "people", {k: False for k in _DIST_DEFAULTS})
        if "people" in top
        else {}
    )
    dists = {
        k: (_distribution(p, people_m[k][1], f"people.{k}", d) if k in people_m else d)
        for k, d in _DIST_DEFAULTS.items()
    }
    people = PeopleSpec(**dists)
    group_sizes = _get(
        top, "group_sizes", lambda n, q: _group_sizes(p, n, q), DEFAULT_GROUP_SIZES, ""
    )

    # waypoints
    waypoints: dict[str, Waypoint] = {}
    if "waypoints" in top:
        wn = top["waypoints"][1]
        if not isinstance(wn, yaml.MappingNode):
            raise p.fail(
                wn,
                "waypoints",
                f"expected a mapping name: {{at: [x, y], radius: r}}, got {_kind(wn)}",
            )
        for knode, vnode in wn.value:
            wname = p.string(knode, "waypoints.<key>")
            path = f"waypoints.{wname}"
            m = p.mapping(vnode, path, {"at": True, "radius": False})
            x, y = p.point(m["at"][1], f"{path}.at")
            check_free(x, y, m["at"][1], f"{path}.at", "waypoint")
            waypoints[wname] = Waypoint(
                wname,
                x,
                y,
                _get(m, "radius", lambda n, q: p.number(n, q, 0.0, lo_open=True), 1.0, path),
            )

    sinks: dict[str, Sink] = {}
    if "sinks" in top:
        sn = top["sinks"][1]
        if not isinstance(sn, yaml.MappingNode):
            raise p.fail(sn, "sinks", f"expected a mapping name: [x0, y0, x1, y1], got {_kind(sn)}")
        for knode, vnode in sn.value:
            sname = p.string(knode, "sinks.<key>")
            r = p.rect(vnode, f"sinks.{sname}")
            if not (bounds.contains(r.x0, r.y0) and bounds.contains(r.x1, r.y1)):
                raise p.fail(vnode, f"sinks.{sname}", "sink area lies outside world.bounds")
            sinks[sname] = Sink(sname, r)

    queues: dict[str, Queue] = {}
    for i, qn in enumerate(_get(top, "queues", p.seq, [], "")):
        path = f"queues[{i}]"
        m = p.mapping(
            qn,
            path,
            {
                "name": True,
                "head": True,
                "direction": True,
                "spacing": False,
                "service_time": True,
                "exit": True,
            },
        )
        qname = p.string(m["name"][1], f"{path}.name")
        head = p.point(m["head"][1], f"{path}.head")
        check_free(*head, m["head"][1], f"{path}.head", "queue head")
        dx, dy = p.point(m["direction"][1], f"{path}.direction")
        norm = math.hypot(dx, dy)
        if norm == 0:
            raise p.fail(m["direction"][1], f"{path}.direction", "expected a non-zero direction")
        ext = p.string(m["exit"][1], f"{path}.exit")
        if ext not in sinks:
            raise p.fail(m["exit"][1], f"{path}.exit", _unknown_name(ext, sinks, "sink"))
        queues[qname] = Queue(
            qname,
            head,
            (dx / norm, dy / norm),
            _get(m, "spacing", lambda n, q: p.number(n, q, 0.3, 3.0), 0.75, path),
            p.number(m["service_time"][1], f"{path}.service_time", 0.0, lo_open=True),
            ext,
        )

    sources = []
    for i, sn in enumerate(_get(top, "sources", p.seq, [], "")):
        path = f"sources[{i}]"
        m = p.mapping(
            sn,
            path,
            {
                "name": True,
                "area": True,
                "rate": False,
                "initial": False,
                "route": True,
                "group_sizes": False,
                "start": False,
                "stop": False,
            },
        )
        area = p.rect(m["area"][1], f"{path}.area")
        check_area(area, m["area"][1], f"{path}.area", "spawn area")
        route_nodes = p.seq(m["route"][1], f"{path}.route", 1)
        route = tuple(p.string(n, f"{path}.route[{j}]") for j, n in enumerate(route_nodes))
        for j, (rn, rname) in enumerate(zip(route_nodes, route)):
            last = j == len(route) - 1
            if last and rname not in sinks and rname not in queues:
                raise p.fail(
                    rn,
                    f"{path}.route[{j}]",
                    "a route must end with a sink or a queue: "
                    + _unknown_name(rname, {**sinks, **queues}, "sink or queue"),
                )
            if not last and rname not in waypoints:
                raise p.fail(rn, f"{path}.route[{j}]", _unknown_name(rname, waypoints, "waypoint"))
        start = _get(m, "start", lambda n, q: p.number(n, q, 0.0), 0.0, path)
        stop = _get(m, "stop", lambda n, q: p.number(n, q, 0.0), math.inf, path)
        if stop < start:
            raise p.fail(
                m["stop"][1], f"{path}.stop", f"expected stop >= start ({start:g}), got {stop:g}"
            )
        sources.append(
            Source(
                p.string(m["name"][1], f"{path}.name"),
                area,
                _get(m, "rate", lambda n, q: p.number(n, q, 0.0, 50.0), 0.0, path),
                _get(m, "initial", lambda n, q: p.integer(n, q, 0, 100000), 0, path),
                route,
                _get(m, "group_sizes", lambda n, q: _group_sizes(p, n, q), group_sizes, path),
                start,
                stop,
            )
        )

    formations = []
    for i, fn in enumerate(_get(top, "formations", p.seq, [], "")):
        path = f"formations[{i}]"
        m = p.mapping(
            fn,
            path,
            {
                "name": False,
                "center": True,
                "size": True,
                "radius": False,
                "join_rate": False,
                "leave_rate": False,
                "max_size": False,
                "exits": False,
                "idle": False,
            },
        )
        center = p.point(m["center"][1], f"{path}.center")
        if not bounds.contains(*center):  # the o-space may hold a table (an obstacle)
            raise p.fail(
                m["center"][1],
                f"{path}.center",
                f"formation centre ({center[0]:g}, {center[1]:g}) lies outside world.bounds",
            )
        size = p.integer(m["size"][1], f"{path}.size", 1, 12)
        exits = tuple(
            p.string(n, f"{path}.exits[{j}]")
            for j, n in enumerate(_get(m, "exits", p.seq, [], path))
        )
        for j, e in enumerate(exits):
            if e not in sinks:
                raise p.fail(
                    m["exits"][1].value[j], f"{path}.exits[{j}]", _unknown_name(e, sinks, "sink")
                )
        leave_rate = _get(m, "leave_rate", lambda n, q: p.number(n, q, 0.0, 10.0), 0.0, path)
        if leave_rate > 0 and not exits:
            raise p.fail(
                m["leave_rate"][1],
                f"{path}.leave_rate",
                "members who leave need somewhere to go: add exits: [SINK, ...]",
            )
        max_size = _get(m, "max_size", lambda n, q: p.integer(n, q, 1, 12), max(size, 6), path)
        if max_size < size:
            raise p.fail(
                m["max_size"][1],
                f"{path}.max_size",
                f"expected max_size >= size ({size}), got {max_size}",
            )
        formations.append(
            Formation(
                _get(m, "name", p.string, f"formation{i}", path),
                center,
                size,
                _get(m, "radius", lambda n, q: p.number(n, q, 0.2, 5.0), None, path),
                _get(m, "join_rate", lambda n, q: p.number(n, q, 0.0, 10.0), 0.0, path),
                leave_rate,
                max_size,
                exits,
                _get(m, "idle", lambda n, q: p.number(n, q, 0.0, 0.5), 0.05, path),
            )
        )

    robot = None
    if "robot" in top:
        m = p.mapping(
            top["robot"][1], "robot", {"path": True, "speed": False, "radius": False, "loop": False}
        )
        rpath = p.points(m["path"][1], "robot.path", 2)
        for j, (x, y) in enumerate(rpath):
            check_free(x, y, m["path"][1].value[j], f"robot.path[{j}]", "robot path point")
        robot = RobotSpec(
            rpath,
            _get(m, "speed", lambda n, q: p.number(n, q, 0.0, 5.0), 1.0, "robot"),
            _get(m, "radius", lambda n, q: p.number(n, q, 0.05, 2.0, lo_open=True), 0.35, "robot"),
            _get(m, "loop", p.boolean, False, "robot"),
        )

    # sensor: validated by simcrowd.sensors.config; its errors come back with the entry's line.
    marks: dict = {}
    sensor_values = _plain(p, top["sensor"][1], "sensor", marks) if "sensor" in top else None
    try:
        sensor = sensor_config_from_dict(sensor_values, where="sensor")
    except ConfigError as exc:
        raise _sensor_error(p, exc, marks, top["sensor"][1] if "sensor" in top else root) from None
    sensor = _place_camera(sensor, bounds, robot)

    nav = None
    if "nav" in top:
        m = p.mapping(
            top["nav"][1],
            "nav",
            {
                "start": True,
                "goal": True,
                "min_distance": False,
                "time_limit": False,
                "robot_radius": False,
                "v_max": False,
                "w_max": False,
                "clearance": False,
            },
        )
        regions = {}
        for key in ("start", "goal"):
            r = p.rect(m[key][1], f"nav.{key}")
            check_area(r, m[key][1], f"nav.{key}", f"{key} region")
            regions[key] = r
        min_distance = _get(m, "min_distance", lambda n, q: p.number(n, q, 0.0), 0.0, "nav")
        s_, g_ = regions["start"], regions["goal"]
        # the farthest pair of points of the two rectangles
        far = math.hypot(
            max(abs(g_.x1 - s_.x0), abs(s_.x1 - g_.x0)), max(abs(g_.y1 - s_.y0), abs(s_.y1 - g_.y0))
        )
        if min_distance > far:
            raise p.fail(
                m["min_distance"][1],
                "nav.min_distance",
                f"no start and goal in the regions are {min_distance:g} m apart (at most {far:.3g} m)",
            )
        nav = NavSpec(
            s_,
            g_,
            min_distance,
            _get(
                m, "time_limit", lambda n, q: p.number(n, q, 0.0, 3600.0, lo_open=True), 30.0, "nav"
            ),
            _get(
                m, "robot_radius", lambda n, q: p.number(n, q, 0.05, 2.0, lo_open=True), 0.3, "nav"
            ),
            _get(m, "v_max", lambda n, q: p.number(n, q, 0.0, 5.0, lo_open=True), 1.0, "nav"),
            _get(m, "w_max", lambda n, q: p.number(n, q, 0.0, 10.0, lo_open=True), 1.0, "nav"),
            _get(m, "clearance", lambda n, q: p.number(n, q, 0.0, 5.0), 0.5, "nav"),
        )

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
        tuple(sources),
        tuple(formations),
        queues,
        robot,
        sensor,
        file,
        _get(top, "group_spacing", lambda n, q: p.number(n, q, 0.5, 2.0), 1.0, ""),
        nav,
    )


#: The plain value of a node with the position of every entry (for other strictly validated
#: files: check suites, stress plans).
plain_value = _plain
#: The top-level keys of a scenario file.
SCENARIO_KEYS = tuple(_TOP_KEYS)


def _unknown_name(name: str, known: dict, what: str) -> str:
    return f"no {what} named '{name}'; {did_you_mean(name, known, 'defined:')}"


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        FileNotFoundError: no such file; :class:`~simcrowd.errors.ScenarioError`: not
            UTF-8 text, not valid YAML, or not a valid scenario.
    """
    return parse_scenario(read_text(path), str(path))
