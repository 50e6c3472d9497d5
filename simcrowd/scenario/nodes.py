"""The YAML node tree of the strictly validated files (scenarios, check suites, stress
plans): :class:`NodeParser` walks it and names the file, the line and the key path of every
error; lines come from the nodes' marks (``yaml.compose``), never from the text.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from groupdet.errors import did_you_mean

from ..errors import ScenarioError
from .limits import LIMITS
from .spec import Rect

__all__ = ["NodeParser", "compose_yaml", "read_text", "plain_value", "node_index", "get", "shown"]

_SC = yaml.constructor.SafeConstructor()
#: A decimal number written as text (YAML 1.1 reads ``1e3`` and ``1.0e12`` as strings).
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


class NodeParser:
    """Walks the YAML node tree; every error names file, line and key path."""

    def __init__(self, file: str, root: yaml.Node | None = None):
        self.file = file
        self.index = node_index(root) if root is not None else {}

    def at(self, path: str, fallback: yaml.Node | None = None) -> yaml.Node | None:
        """The value node of the entry ``path`` names (``sources[0].area``), or of the
        nearest enclosing entry written in the file; ``fallback`` when none is."""
        probe = path
        while probe:
            if probe in self.index:
                return self.index[probe]
            probe = probe[: max(probe.rfind("."), probe.rfind("["), 0)]
        return fallback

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

    @staticmethod
    def kind(node) -> str:
        """What a node is, for messages: ``a mapping``, ``a list`` or the value's repr."""
        return _kind(node)

    def scalar(self, node, path) -> Any:
        if not isinstance(node, yaml.ScalarNode):
            raise self.fail(node, path, f"expected a single value, got {_kind(node)}")
        return _SC.construct_object(node)

    def number(
        self, node, path, lo: float | None = None, hi: float | None = None, lo_open: bool = False
    ) -> float:
        v = self.scalar(node, path)
        if isinstance(v, str) and _NUMBER.fullmatch(v.strip()):
            v = float(v)  # 1e3, 1.0e12: numbers YAML 1.1 reads as text
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(node, path, f"expected a finite number, got {shown(v)}")
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            op = ">" if lo_open else ">="
            raise self.fail(node, path, f"expected a number {op} {lo:g}, got {v:g}")
        if hi is not None and v > hi:
            raise self.fail(node, path, f"expected a number <= {hi:g}, got {v:g}")
        return v

    def limited(self, node, path, key: str) -> float | int:
        """A number in the range :data:`.limits.LIMITS` holds for ``key`` (``"Source.rate"``)."""
        iv = LIMITS[key]
        if iv.kind is int:
            return self.integer(node, path, iv.low, iv.high)
        return self.number(node, path, iv.low, iv.high, lo_open=iv.closed in ("right", "neither"))

    def integer(self, node, path, lo: int | None = None, hi: int | None = None) -> int:
        v = self.scalar(node, path)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(node, path, f"expected an integer, got {shown(v)}")
        if lo is not None and v < lo:
            raise self.fail(node, path, f"expected an integer >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.fail(node, path, f"expected an integer <= {hi}, got {v}")
        return int(v)

    def string(self, node, path) -> str:
        v = self.scalar(node, path)
        if not isinstance(v, str):
            raise self.fail(node, path, f"expected a string, got {shown(v)}")
        return v

    def boolean(self, node, path) -> bool:
        v = self.scalar(node, path)
        if not isinstance(v, bool):
            raise self.fail(node, path, f"expected true or false, got {shown(v)}")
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
    value = _SC.construct_object(node)
    mark = node.start_mark
    if isinstance(value, str) and node.end_mark.line > mark.line and mark.buffer:
        # a value over several lines (a whole text that is no scenario): its first line only
        first = mark.buffer[mark.pointer :].split("\n", 1)[0]
        return shown(first) + " ..."
    return shown(value)


def _kind(node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "a mapping"
    if isinstance(node, yaml.SequenceNode):
        return "a list"
    value = _SC.construct_object(node)
    mark = node.start_mark
    if isinstance(value, str) and node.end_mark.line > mark.line and mark.buffer:
        # a value over several lines (a whole text that is no scenario): its first line only
        first = mark.buffer[mark.pointer :].split("\n", 1)[0]
        return shown(first) + " ..."
    return shown(value)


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


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` for a message, at most one line of ``limit`` characters: a file that
    is no scenario (a whole text read as one value) is never echoed."""
    text = repr(value)
    if isinstance(value, str) and ("\n" in value or len(text) > limit):
        first = value.strip().splitlines()[0] if value.strip() else ""
        text = repr(first[:limit]) + (" ..." if len(first) > limit or "\n" in value.strip() else "")
    elif len(text) > limit:
        text = text[:limit] + " ..."
    return text


def get(m: dict, key: str, conv, default: Any, path: str) -> Any:
    """``conv(value node, key path)`` of ``m[key]`` (a :meth:`NodeParser.mapping`), or
    ``default`` when the key is absent."""
    if key not in m:
        return default
    return conv(m[key][1], f"{path}.{key}" if path else key)


def node_index(root: yaml.Node) -> dict[str, yaml.Node]:
    """``{key path: value node}`` of every entry under ``root`` (``sources[0].area``,
    ``world.walls[1][0]``), for errors found after the records are built."""
    out: dict[str, yaml.Node] = {}

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for knode, vnode in node.value:
                if isinstance(knode, yaml.ScalarNode):
                    sub = f"{path}.{knode.value}" if path else str(knode.value)
                    out.setdefault(sub, vnode)
                    walk(vnode, sub)
        elif isinstance(node, yaml.SequenceNode):
            for i, n in enumerate(node.value):
                sub = f"{path}[{i}]"
                out[sub] = n
                walk(n, sub)

    walk(root, "")
    return out


def plain_value(p: NodeParser, node, path: str, marks: dict) -> Any:
    """The Python value of a YAML node (mappings with string keys, no duplicates), recording
    ``marks[key path] = (key node, value node)`` for every mapping entry."""
    return _plain(p, node, path, marks)
