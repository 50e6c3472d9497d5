"""Pluggable data sources: spec prefixes that other packages provide.

A data spec ``PREFIX:REST`` whose prefix is none of groupdet's own (``jrdb``, ``biwi``,
``ucy``, ``windows``) is looked up in the entry-point group :data:`ENTRY_POINT_GROUP`
(``importlib.metadata``): a package registers a parser there, e.g. in its
``pyproject.toml``::

    [project.entry-points."groupdet.data_sources"]
    sim = "simcrowd.datasets.stream:parse_source"

The entry point is a callable ``parse(spec: str, rest: str) -> DataSource`` that checks the
whole spec (raising :class:`~groupdet.errors.SpecError` with one line naming what is wrong)
and does no other work. A :class:`DataSource` makes windows on demand, so a training set of
such a source is drawn anew every epoch (:class:`groupdet.train.StreamingSet`) and no
files are read or written.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import metadata
from typing import Any, Protocol, runtime_checkable

from ..errors import SpecError
from ..tracks import Sample

__all__ = ["ENTRY_POINT_GROUP", "DataSource", "plugin_names", "parse_plugin_spec"]

#: The entry-point group holding data-source parsers (name = the spec prefix).
ENTRY_POINT_GROUP = "groupdet.data_sources"


@runtime_checkable
class DataSource(Protocol):
    """What a plugin's parser returns.

    Attributes:
        text: the spec as given.
        name: a short display name.
        windows_per_epoch: windows :meth:`samples` makes per call (> 0).
    """

    text: str
    name: str
    windows_per_epoch: int

    def samples(self, role: str, seed: int = 0, stream: int = 0, epoch: int = 0) -> list[Sample]:
        """The samples of one draw, in a fixed order.

        Args:
            role: ``"train"`` (new samples for every ``(seed, stream, epoch)``) or
                ``"val"`` (fixed samples: the same whatever the seed, stream and epoch).
            seed: the training run's seed.
            stream: the source's index among the run's training sets.
            epoch: the epoch (0-based).
        """
        ...


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def plugin_names() -> list[str]:
    """The prefixes the installed data-source plugins provide, sorted."""
    return sorted(_entry_points())


def parse_plugin_spec(spec: str, kind: str, rest: str, own: Sequence[str]) -> DataSource:
    """Parse ``spec`` with the plugin registered for ``kind``.

    Args:
        spec: the whole spec.
        kind, rest: its prefix and what follows the ``:``.
        own: groupdet's own spec forms (for the message when no plugin has ``kind``).

    Raises:
        SpecError: no plugin provides ``kind`` (the message names the spec, the known forms
            and the installed plugins), the plugin fails to load (it names the entry point
            and the import error) or the plugin refuses the spec.
    """
    ep = _entry_points().get(kind)
    if ep is None:
        plugins = plugin_names()
        installed = (
            f"; data-source plugins installed: {', '.join(p + ':' for p in plugins)}"
            if plugins
            else f"; no data-source plugin is installed (entry-point group {ENTRY_POINT_GROUP})"
        )
        raise SpecError(
            f"data spec {spec!r}: unknown prefix {kind!r}; expected one of: "
            f"{'; '.join(own)}{installed}"
        )
    try:
        parse = ep.load()
    except Exception as exc:  # an installed but broken plugin
        raise SpecError(
            f"data spec {spec!r}: the data source {kind!r} ({ep.value}, entry-point group "
            f"{ENTRY_POINT_GROUP}) could not be loaded: {type(exc).__name__}: {exc}"
        ) from None
    source = parse(spec, rest)
    if not isinstance(source, DataSource):
        raise SpecError(
            f"data spec {spec!r}: the data source {kind!r} ({ep.value}) returned "
            f"{type(source).__name__}, not a DataSource"
        )
    return source
