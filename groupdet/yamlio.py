"""Safe YAML with line numbers: :func:`load_yaml` reads plain data and, for every key path
(``optim.lr``, ``data.train[2].spec``), the lines of its key and value, so that a file's
errors can read ``FILE:LINE: key.path: message`` (:class:`LocatedError`); :func:`dump_yaml`
writes plain data back in block style.

The loader is PyYAML's safe loader (no object construction), built from the composed node
tree (``yaml.compose`` marks every node), with two changes: a key given twice in one
mapping is an error (PyYAML keeps the last silently), and ``5e-3`` (no dot, text for YAML
1.1) reads as the number it looks like.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

import yaml

from .errors import ConfigError

__all__ = ["LocatedError", "load_yaml", "dump_yaml"]


class LocatedError(ConfigError):
    """A :class:`~groupdet.errors.ConfigError` at a place in a file: ``where`` is
    ``"FILE:LINE"`` (or another label, e.g. ``"--set TEXT"``), and ``str()`` is
    ``"<where>: <key>: <message>"``."""

    def __init__(self, key: str, message: str, where: str = "", unknown_key: bool = False):
        super().__init__(key, message, unknown_key)
        self.where = where
        if where:
            self.args = (f"{where}: {key}: {message}" if key else f"{where}: {message}",)


class _Loader(yaml.SafeLoader):
    """The safe loader, reading ``5e-3`` (no dot, which YAML 1.1 takes as text) as a number."""


_Loader.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _build(loader: yaml.SafeLoader, node: yaml.Node, path: str, marks: dict, source: str) -> Any:
    """Plain data from a composed node, recording each key path's lines in ``marks``."""
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                raise LocatedError(path, "expected a key name", f"{source}:{line}")
            key = str(loader.construct_object(key_node))
            sub = _join(path, key)
            if key in out:
                raise LocatedError(sub, "given twice", f"{source}:{line}")
            marks[sub] = (line, value_node.start_mark.line + 1)
            out[key] = _build(loader, value_node, sub, marks, source)
        return out
    if isinstance(node, yaml.SequenceNode):
        items = []
        for i, item in enumerate(node.value):
            sub = f"{path}[{i}]"
            marks[sub] = (item.start_mark.line + 1,) * 2
            items.append(_build(loader, item, sub, marks, source))
        return items
    return loader.construct_object(node, deep=True)


def load_yaml(text: str, source: str) -> tuple[Any, dict[str, tuple[int, int]]]:
    """Plain data of one YAML document and its marks: key path -> (line of the key, line of
    the value), 1-based; a list item's path is ``key[i]``. An empty document is None.

    Raises:
        LocatedError: not valid YAML, a key given twice or a key that is not a scalar
            (``where`` = ``"SOURCE:LINE"``).
    """
    loader = _Loader(text)
    marks: dict[str, tuple[int, int]] = {}
    try:
        node = loader.get_single_node()
        data = None if node is None else _build(loader, node, "", marks, source)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise LocatedError("", f"not valid YAML: {problem}", f"{source}{line}") from None
    finally:
        loader.dispose()
    return data, marks


class _Inline(dict):
    """A mapping written on one line."""


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(
    _Inline,
    lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v.items(), flow_style=True),
)


def dump_yaml(data: Any, inline: Iterable[str] = ()) -> str:
    """``data`` (plain mappings, lists, scalars) as block-style YAML in its own key order; the
    mappings of the lists at the key paths ``inline`` go on one line each
    (``- {spec: ucy:zara01, weight: 1.0}``). :func:`load_yaml` reads it back equal."""
    data = _copy(data)
    for path in inline:
        *parents, last = path.split(".")
        parent = data
        for part in parents:
            parent = parent[part]
        parent[last] = [_Inline(x) if isinstance(x, dict) else x for x in parent[last]]
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=100)


def _copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy(v) for v in data]
    return data
