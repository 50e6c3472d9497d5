"""Walking units and the events of walking groups.

- :class:`Leg` and :class:`WalkingUnit`: people who walk together (one person alone, or a
  group spawned together) along a shared route.
- :class:`WalkingGroups`: the part of :class:`~simcrowd.crowd.behaviour.Behaviour` that
  changes walking groups mid-walk. With a source's ``leave_rate``, a member of one of its
  groups leaves it (alone, at about their own speed, to one of the source's ``exits``), and
  a group left with one member is dissolved (the one left is alone, label -1); with its
  ``join_rate``, the person walking alone nearest to a group, within
  :data:`~simcrowd.scenario.limits.WALK_JOIN_REACH` m, joins it: they take its route, label
  and speed at once, and the group forces draw them in. Labels change in the step the
  event happens.

No draw is made for a scenario whose sources have neither rate, so such runs are the same
bit for bit as without these events.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scenario.limits import WALK_JOIN_MAX, WALK_JOIN_REACH
from .agents import WALK
from .groups import group_speed_factor

__all__ = ["Leg", "WalkingUnit", "WalkingGroups"]


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg of a route: walk to ``point`` until within ``reach``.

    Attributes:
        point: ``float64[2]`` the goal point, meters.
        reach: distance (m) at which the point counts as reached.
        kind: ``"waypoint"``, ``"sink"`` or ``"queue"``: what the leg ends in.
        name: the scenario's name of that waypoint, sink or queue.
    """

    point: np.ndarray
    reach: float
    kind: str
    name: str


@dataclass
class WalkingUnit:
    """People who walk together (one person alone, or a group spawned together).

    Attributes:
        members: person ids.
        legs: the shared route, one goal point per leg for everybody.
        leg: index of the current leg.
        group_id: the group label, -1 for a person alone.
        leave_rate: per member, per second: a member of a group leaves it mid-walk, alone
            to one of ``exits`` (its source's ``leave_rate``; 0 for none).
        exits: sink names leavers walk to.
        join_rate: per second: the nearest person walking alone within
            :data:`~simcrowd.scenario.limits.WALK_JOIN_REACH` m joins the group (its source's
            ``join_rate``; 0 for none).
    """

    members: list[int]
    legs: list[Leg]
    leg: int
    group_id: int
    leave_rate: float = 0.0
    exits: tuple[str, ...] = ()
    join_rate: float = 0.0


class WalkingGroups:
    """Walking-group events, mixed into :class:`~simcrowd.crowd.behaviour.Behaviour` (which
    holds ``people``, ``units``, ``rng``, ``dt`` and the walking helpers these use)."""

    def _walking_events(self) -> None:
        """Walking groups (all members walking, not queueing) with a ``leave_rate`` lose
        members, those with a ``join_rate`` gain one; drawn unit by unit in the order the
        units were made, leaves before joins."""
        people = self.people
        for uid in list(self.units):
            unit = self.units.get(uid)
            if unit is None or unit.group_id < 0:
                continue
            if unit.leave_rate <= 0 and unit.join_rate <= 0:
                continue
            rows = [people.row(p) for p in unit.members]
            if len(rows) < 2 or (people.mode[rows] != WALK).any():
                continue
            if unit.leave_rate > 0:
                self._walking_leaves(unit, rows)
            if unit.join_rate > 0 and unit.group_id >= 0:
                self._walking_join(uid, unit)

    def _walking_join(self, uid: int, unit: WalkingUnit) -> None:
        """With probability ``join_rate * dt``, the person walking alone (not queueing)
        nearest to ``unit``'s members, within the reach, joins it."""
        if len(unit.members) >= WALK_JOIN_MAX or self.rng.random() >= unit.join_rate * self.dt:
            return
        people = self.people
        alone = np.flatnonzero((people.mode == WALK) & (people.group == -1) & (people.unit >= 0))
        if not alone.size:
            return
        rows = [people.row(p) for p in unit.members]
        d = np.linalg.norm(
            people.position[alone][:, None, :] - people.position[rows][None, :, :], axis=2
        ).min(axis=1)
        if d.min() >= WALK_JOIN_REACH:
            return
        row = int(alone[int(np.argmin(d))])
        self._detach_from_unit(row)
        leg = unit.legs[unit.leg]
        unit.members.append(int(people.pid[row]))
        people.unit[row] = uid
        people.group[row] = unit.group_id
        people.v0[row] = people.v0[rows[0]]
        people.spacing[row] = people.spacing[rows[0]]
        people.target[row] = people.target[rows[0]]
        people.reach[row] = leg.reach
        people.sink[row] = self._sink_of(leg)
        people.walking_groups_changed()

    def _walking_leaves(self, unit: WalkingUnit, rows: list[int]) -> None:
        """Each member of ``unit`` (at ``rows``) leaves with probability ``leave_rate * dt``."""
        people = self.people
        leave = self.rng.random(len(rows)) < unit.leave_rate * self.dt
        if not leave.any():
            return
        # back to about the members' own mean speed: the group walks at a factor of it
        own = people.v0[rows[0]] / group_speed_factor(len(rows))
        for row, lv in zip(rows, leave):
            if lv and len(unit.members) > 1:
                unit.members.remove(int(people.pid[row]))
                exit_ = unit.exits[int(self.rng.integers(len(unit.exits)))]
                self._start_walk(row, [Leg(self._sink_point(exit_), 0.5, "sink", exit_)])
                people.v0[row] = max(own, 0.8)
        if len(unit.members) == 1:  # one left: no group any more
            unit.group_id = -1
            row = people.row(unit.members[0])
            people.group[row] = -1
            people.v0[row] = own
            people.walking_groups_changed()
