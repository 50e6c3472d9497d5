"""The person store: everybody in the world as one struct of arrays.

:class:`People` keeps one array per column, row ``k`` being person ``k`` of the current
state and the same row of the physics world (:class:`~simcrowd.crowd.world.World`); appending
adds rows at the end, deleting keeps the order of the rest. Person ids are handed out by
the store (``0, 1, 2, ...`` over a run, never reused) and looked up with :meth:`People.row`.

What a person is doing, the ``mode`` column: :data:`WALK` (following a route),
:data:`APPROACH` (walking to a spot in a standing group), :data:`STAND` (in a standing
group), :data:`QUEUE` (in a queue).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["People", "WALK", "APPROACH", "STAND", "QUEUE"]

#: Values of the ``mode`` column.
WALK, APPROACH, STAND, QUEUE = 0, 1, 2, 3

# name: (dtype, shape of one row, meaning)
_COLUMNS: dict[str, tuple[type, tuple[int, ...], str]] = {
    "pid": (np.int64, (), "person id, unique over the run"),
    "v0": (np.float64, (), "desired walking speed, m/s"),
    "radius": (np.float64, (), "body radius (shoulder half-width), m"),
    "height": (np.float64, (), "body height, m"),
    "mass": (np.float64, (), "body mass, kg"),
    "unit": (np.int64, (), "walking unit the person follows a route with, -1 for none"),
    "group": (np.int64, (), "social group label, -1 alone"),
    "mode": (np.int8, (), "WALK, APPROACH, STAND or QUEUE"),
    "reach": (np.float64, (), "distance at which the current target counts as reached, m"),
    "heading": (np.float64, (), "body orientation, rad counter-clockwise from +x"),
    "sink": (np.int64, (), "index of the sink the current route leg ends in, -1 for none"),
    "position": (np.float64, (2,), "position, m"),
    "velocity": (np.float64, (2,), "velocity, m/s"),
    "target": (np.float64, (2,), "point the person steers to, m"),
    "heading_velocity": (np.float64, (2,), "smoothed velocity the walking heading follows, m/s"),
    "spacing": (np.float64, (), "factor on the walking group's spacing (its source's), 1 default"),
}

# Filled with zeros when :meth:`People.append` is not given them.
_ZERO_ON_APPEND = ("velocity", "heading_velocity")
# Filled with ones when :meth:`People.append` is not given them.
_ONE_ON_APPEND = ("spacing",)


class People:
    """Everybody in the world, one row per person.

    Columns (attributes, each an array with ``n`` rows):

    - ``pid`` ``int64[n]``: person id, unique over the run.
    - ``v0`` ``float64[n]``: desired walking speed, m/s.
    - ``radius`` ``float64[n]``: body radius (shoulder half-width), m.
    - ``height`` ``float64[n]``: body height, m.
    - ``mass`` ``float64[n]``: body mass, kg.
    - ``unit`` ``int64[n]``: walking unit the person follows a route with, -1 for none.
    - ``group`` ``int64[n]``: social group label, -1 alone.
    - ``mode`` ``int8[n]``: :data:`WALK`, :data:`APPROACH`, :data:`STAND` or :data:`QUEUE`.
    - ``reach`` ``float64[n]``: distance at which the current target counts as reached, m.
    - ``heading`` ``float64[n]``: body orientation, rad counter-clockwise from +x.
    - ``sink`` ``int64[n]``: index of the sink the current route leg ends in, -1 for none.
    - ``position`` ``float64[n, 2]`` m, ``velocity`` ``float64[n, 2]`` m/s,
      ``target`` ``float64[n, 2]`` m (the point the person steers to),
      ``heading_velocity`` ``float64[n, 2]`` m/s (the smoothed velocity a walking person's
      heading follows).
    - ``spacing`` ``float64[n]``: factor on the member margin and attraction reach of the
      person's walking group (its source's ``spacing``; 1 for everybody else).

    Columns may be replaced by arrays of the same shape and dtype (the simulation does so
    with positions and velocities after each physics step) or changed in place.
    """

    COLUMNS = tuple(_COLUMNS)

    def __init__(self) -> None:
        for name, (dtype, shape, _) in _COLUMNS.items():
            setattr(self, name, np.zeros((0, *shape), dtype))
        self._row: dict[int, int] = {}
        self._issued = 0
        self._layout = 0
        self._walking_groups: np.ndarray | None = None
        self._walking_members: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def n(self) -> int:
        """Number of people now in the world."""
        return int(self.pid.shape[0])

    @property
    def issued(self) -> int:
        """Number of person ids handed out so far: everybody who ever entered the world."""
        return self._issued

    def new_ids(self, k: int) -> np.ndarray:
        """``k`` fresh person ids ``int64[k]`` (not yet in the store; :meth:`append` adds them)."""
        ids = np.arange(self._issued, self._issued + k)
        self._issued += k
        return ids

    def append(self, columns: Mapping[str, np.ndarray]) -> None:
        """Add people at the end: ``columns`` maps every column name to ``k`` rows (cast to
        the column's dtype); ``velocity`` and ``heading_velocity`` may be left out (zeros),
        and ``spacing`` (ones)."""
        k = int(np.asarray(columns["pid"]).shape[0])
        for name, (dtype, shape, _) in _COLUMNS.items():
            if name in columns:
                rows = np.asarray(columns[name], dtype)
            elif name in _ZERO_ON_APPEND:
                rows = np.zeros((k, *shape), dtype)
            elif name in _ONE_ON_APPEND:
                rows = np.ones((k, *shape), dtype)
            else:
                raise KeyError(f"People.append: column '{name}' missing")
            setattr(self, name, np.concatenate([getattr(self, name), rows]))
        self._reindex()

    def delete(self, rows: np.ndarray) -> None:
        """Remove the people at ``rows`` (``int[k]``); later rows move up, order kept.
        Nothing changes (not even the :meth:`walking_groups` cache) when ``rows`` is empty."""
        if len(rows) == 0:
            return
        keep = np.ones(self.n, bool)
        keep[rows] = False
        for name in _COLUMNS:
            setattr(self, name, getattr(self, name)[keep])
        self._reindex()

    @property
    def layout(self) -> int:
        """A counter of the changes of rows (appends and deletes): a person's row stays the same
        while it does."""
        return self._layout

    def _reindex(self) -> None:
        self._layout += 1
        self._row = {int(p): k for k, p in enumerate(self.pid)}
        self._walking_groups = None
        self._walking_members = None

    def row(self, pid: int) -> int:
        """The row of person ``pid`` (KeyError when not in the world)."""
        return self._row[pid]

    def __contains__(self, pid: object) -> bool:
        return pid in self._row

    def walking_groups(self) -> np.ndarray:
        """Dense walking-group index ``int64[n]``: people walking (mode WALK) with a group label
        get ``0, 1, ...`` per group, everybody else -1.

        Computed once and kept until rows are appended or deleted or
        :meth:`walking_groups_changed` is called.
        """
        if self._walking_groups is None:
            g = np.where((self.mode == WALK) & (self.group >= 0), self.group, -1)
            out = np.full(self.n, -1, np.int64)
            m = g >= 0
            if m.any():
                _, inv = np.unique(g[m], return_inverse=True)
                out[m] = inv
            self._walking_groups = out
        return self._walking_groups

    def walking_group_members(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The members of the walking groups: their rows ``int64[k]`` (ascending), their
        :meth:`walking_groups` index ``int64[k]`` and the member count of each group
        ``float64[G]``; cached like :meth:`walking_groups`."""
        if self._walking_members is None:
            wg = self.walking_groups()
            rows = np.flatnonzero(wg >= 0)
            gi = wg[rows]
            count = np.bincount(gi, minlength=int(wg.max()) + 1 if rows.size else 0).astype(float)
            self._walking_members = (rows, gi, count)
        return self._walking_members

    def walking_groups_changed(self) -> None:
        """Recompute :meth:`walking_groups` at its next call."""
        self._walking_groups = None
        self._walking_members = None
