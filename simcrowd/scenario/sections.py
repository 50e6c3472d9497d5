"""The sections of a scenario file, node tree -> :mod:`.spec` records: types and ranges
(:data:`.limits.LIMITS`) checked here with each value's line; what the records check
themselves (a distribution's order, a source's start and stop) comes back at the line of
the entry it names (:func:`build`).

All lengths are meters, times seconds, rates per second.
"""

from __future__ import annotations

import math
from typing import Any

import yaml

from groupdet.errors import ConfigError

from .nodes import NodeParser, get
from .spec import (
    Distribution,
    Formation,
    NavSpec,
    Queue,
    RobotSpec,
    Sink,
    Source,
    Waypoint,
)

__all__ = [
    "DIST_DEFAULTS",
    "build",
    "distribution",
    "group_sizes",
    "waypoints",
    "sinks",
    "queues",
    "sources",
    "formations",
    "robot",
    "nav",
]

DIST_DEFAULTS = {
    # Weidmann 1993: free walking speed 1.34 +- 0.26 m/s.
    "speed": Distribution(1.34, 0.26, 0.5, 2.2),
    # Shoulder half-width; body ellipse approximated by a disc.
    "radius": Distribution(0.23, 0.02, 0.18, 0.28),
    "height": Distribution(1.70, 0.09, 1.45, 2.00),
    "mass": Distribution(72.0, 12.0, 45.0, 110.0),
}


def build(p: NodeParser, cls: type, path: str, *args: Any) -> Any:
    """``cls(*args)``; its own check's :class:`~groupdet.errors.ConfigError`
    (``"Source.stop"``) becomes the parser's error at ``path.stop``'s line."""
    try:
        return cls(*args)
    except ConfigError as exc:
        name = cls.__name__
        field = exc.key[len(name) + 1 :] if exc.key.startswith(name + ".") else ""
        sub = f"{path}.{field}" if field else path
        raise p.fail(p.at(sub), sub, exc.message) from None


def _lim(p: NodeParser, key: str):
    return lambda n, q: p.limited(n, q, key)


def distribution(p: NodeParser, node, path, default: Distribution) -> Distribution:
    m = p.mapping(node, path, {"mean": False, "std": False, "min": False, "max": False})
    mean = get(m, "mean", _lim(p, "Distribution.mean"), default.mean, path)
    std = get(m, "std", _lim(p, "Distribution.std"), default.std, path)
    mn = get(m, "min", _lim(p, "Distribution.min"), min(default.min, mean), path)
    mx = get(m, "max", _lim(p, "Distribution.max"), max(default.max, mean), path)
    return build(p, Distribution, path, mean, std, mn, mx)


def group_sizes(p: NodeParser, node, path) -> tuple[tuple[int, float], ...]:
    if not isinstance(node, yaml.MappingNode):
        raise p.fail(node, path, f"expected a mapping size: weight, got {p.kind(node)}")
    out = []
    for knode, vnode in node.value:
        size = p.integer(knode, f"{path}.<key>", 1, 12)
        w = p.number(vnode, f"{path}.{size}", 0.0)
        out.append((size, w))
    total = sum(w for _, w in out)
    if total <= 0:
        raise p.fail(node, path, "expected at least one positive weight")
    return tuple(sorted((s, w / total) for s, w in out))


def waypoints(p: NodeParser, node) -> dict[str, Waypoint]:
    if not isinstance(node, yaml.MappingNode):
        raise p.fail(
            node,
            "waypoints",
            f"expected a mapping name: {{at: [x, y], radius: r}}, got {p.kind(node)}",
        )
    out: dict[str, Waypoint] = {}
    for knode, vnode in node.value:
        name = p.string(knode, "waypoints.<key>")
        path = f"waypoints.{name}"
        m = p.mapping(vnode, path, {"at": True, "radius": False})
        x, y = p.point(m["at"][1], f"{path}.at")
        radius = get(m, "radius", _lim(p, "Waypoint.radius"), 1.0, path)
        out[name] = build(p, Waypoint, path, name, x, y, radius)
    return out


def sinks(p: NodeParser, node) -> dict[str, Sink]:
    if not isinstance(node, yaml.MappingNode):
        raise p.fail(
            node, "sinks", f"expected a mapping name: [x0, y0, x1, y1], got {p.kind(node)}"
        )
    out: dict[str, Sink] = {}
    for knode, vnode in node.value:
        name = p.string(knode, "sinks.<key>")
        out[name] = build(p, Sink, f"sinks.{name}", name, p.rect(vnode, f"sinks.{name}"))
    return out


_QUEUE_KEYS = {
    "name": True,
    "head": True,
    "direction": True,
    "spacing": False,
    "service_time": True,
    "exit": True,
}


def queues(p: NodeParser, nodes: list) -> dict[str, Queue]:
    out: dict[str, Queue] = {}
    for i, qn in enumerate(nodes):
        path = f"queues[{i}]"
        m = p.mapping(qn, path, _QUEUE_KEYS)
        name = p.string(m["name"][1], f"{path}.name")
        head = p.point(m["head"][1], f"{path}.head")
        dx, dy = p.point(m["direction"][1], f"{path}.direction")
        norm = math.hypot(dx, dy) or 1.0  # a zero direction: the record says so
        out[name] = build(
            p,
            Queue,
            path,
            name,
            head,
            (dx / norm, dy / norm),
            get(m, "spacing", _lim(p, "Queue.spacing"), 0.75, path),
            p.limited(m["service_time"][1], f"{path}.service_time", "Queue.service_time"),
            p.string(m["exit"][1], f"{path}.exit"),
        )
    return out


_SOURCE_KEYS = {
    "name": True,
    "area": True,
    "rate": False,
    "initial": False,
    "route": True,
    "group_sizes": False,
    "start": False,
    "stop": False,
    "leave_rate": False,
    "exits": False,
    "join_rate": False,
    "spacing": False,
}


def sources(p: NodeParser, nodes: list, default_sizes) -> tuple[Source, ...]:
    out = []
    for i, sn in enumerate(nodes):
        path = f"sources[{i}]"
        m = p.mapping(sn, path, _SOURCE_KEYS)
        area = p.rect(m["area"][1], f"{path}.area")
        route_nodes = p.seq(m["route"][1], f"{path}.route", 1)
        route = tuple(p.string(n, f"{path}.route[{j}]") for j, n in enumerate(route_nodes))
        sizes = get(m, "group_sizes", lambda n, q: group_sizes(p, n, q), default_sizes, path)
        args = (
            p.string(m["name"][1], f"{path}.name"),
            area,
            get(m, "rate", _lim(p, "Source.rate"), 0.0, path),
            get(m, "initial", _lim(p, "Source.initial"), 0, path),
            route,
            sizes,
            get(m, "start", _lim(p, "Source.start"), 0.0, path),
            get(m, "stop", _lim(p, "Source.stop"), math.inf, path),
            get(m, "leave_rate", _lim(p, "Source.leave_rate"), 0.0, path),
            tuple(
                p.string(n, f"{path}.exits[{j}]")
                for j, n in enumerate(get(m, "exits", p.seq, [], path))
            ),
            get(m, "join_rate", _lim(p, "Source.join_rate"), 0.0, path),
            get(m, "spacing", _lim(p, "Source.spacing"), 1.0, path),
        )
        out.append(build(p, Source, path, *args))
    return tuple(out)


_FORMATION_KEYS = {
    "name": False,
    "center": True,
    "size": True,
    "radius": False,
    "join_rate": False,
    "leave_rate": False,
    "max_size": False,
    "exits": False,
    "idle": False,
}


def formations(p: NodeParser, nodes: list) -> tuple[Formation, ...]:
    out = []
    for i, fn in enumerate(nodes):
        path = f"formations[{i}]"
        m = p.mapping(fn, path, _FORMATION_KEYS)
        center = p.point(m["center"][1], f"{path}.center")
        size = p.limited(m["size"][1], f"{path}.size", "Formation.size")
        exits = tuple(
            p.string(n, f"{path}.exits[{j}]")
            for j, n in enumerate(get(m, "exits", p.seq, [], path))
        )
        args = (
            get(m, "name", p.string, f"formation{i}", path),
            center,
            size,
            get(m, "radius", _lim(p, "Formation.radius"), None, path),
            get(m, "join_rate", _lim(p, "Formation.join_rate"), 0.0, path),
            get(m, "leave_rate", _lim(p, "Formation.leave_rate"), 0.0, path),
            get(m, "max_size", _lim(p, "Formation.max_size"), max(size, 6), path),
            exits,
            get(m, "idle", _lim(p, "Formation.idle"), 0.05, path),
        )
        out.append(build(p, Formation, path, *args))
    return tuple(out)


def robot(p: NodeParser, node) -> RobotSpec:
    m = p.mapping(node, "robot", {"path": True, "speed": False, "radius": False, "loop": False})
    return build(
        p,
        RobotSpec,
        "robot",
        p.points(m["path"][1], "robot.path", 2),
        get(m, "speed", _lim(p, "RobotSpec.speed"), 1.0, "robot"),
        get(m, "radius", _lim(p, "RobotSpec.radius"), 0.35, "robot"),
        get(m, "loop", p.boolean, False, "robot"),
    )


_NAV_DEFAULTS = {
    "min_distance": 0.0,
    "time_limit": 30.0,
    "robot_radius": 0.3,
    "v_max": 1.0,
    "w_max": 1.0,
    "clearance": 0.5,
}


def nav(p: NodeParser, node) -> NavSpec:
    keys = {"start": True, "goal": True, **{k: False for k in _NAV_DEFAULTS}}
    m = p.mapping(node, "nav", {**keys, "robot_visible": False})
    regions = [p.rect(m[k][1], f"nav.{k}") for k in ("start", "goal")]
    values = [get(m, k, _lim(p, f"NavSpec.{k}"), d, "nav") for k, d in _NAV_DEFAULTS.items()]
    visible = get(m, "robot_visible", p.boolean, True, "nav")
    return build(p, NavSpec, "nav", *regions, *values, visible)
