"""Reading a ``simcrowd/GroupNav-v0`` observation dict: :class:`NavObservation` holds its real
(unmasked) rows in the robot frame (x forward, y left, m and m/s), :func:`parse_observation`
checks the dict and applies the masks. Policies act from this alone, so the same policy runs
on ground-truth and on perceived observations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SimcrowdError

__all__ = ["PolicyError", "NavObservation", "closest_points", "parse_observation"]


class PolicyError(SimcrowdError, ValueError):
    """A policy cannot be built or cannot read an observation; one-line message."""


@dataclass(frozen=True)
class NavObservation:
    """The real (unmasked) rows of one observation, robot frame (x forward, y left).

    Attributes:
        goal: (2,) goal position, m. goal_distance: m. velocity: (2,) robot velocity, m/s.
        heading: robot heading in the world frame, rad. radius: robot radius, m.
        v_max: robot speed limit, m/s.
        human_pos, human_vel: (M, 2) m and m/s; human_radius: (M,) m;
        human_group: (M,) row index in the group arrays, -1 for none.
        group_centre, group_vel: (G, 2); group_size: (G,); group_extent: (G,) radius of the
        group-space disc, m; group_walking: (G,) bool; group_confidence: (G,) in [0, 1].
        wall_a, wall_b: (W, 2) end points of the listed wall segments (the parts within the
        environment's ``wall_range``), m; empty for an observation without ``walls``.
    """

    goal: np.ndarray
    goal_distance: float
    velocity: np.ndarray
    heading: float
    radius: float
    v_max: float
    human_pos: np.ndarray
    human_vel: np.ndarray
    human_radius: np.ndarray
    human_group: np.ndarray
    group_centre: np.ndarray
    group_vel: np.ndarray
    group_size: np.ndarray
    group_extent: np.ndarray
    group_walking: np.ndarray
    group_confidence: np.ndarray
    wall_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    wall_b: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def wall_closest(self) -> tuple[np.ndarray, np.ndarray]:
        """The closest point ``(W, 2)`` m of each wall segment to the robot (robot frame) and
        its distance ``(W,)`` m from the robot's centre."""
        return closest_points(self.wall_a, self.wall_b, np.zeros(2))


def closest_points(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points of segments ``a -> b`` (``(W, 2)``, m) to points ``p`` (``(..., 2)``).

    Returns ``(..., W, 2)`` closest points and ``(..., W)`` distances (m), any frame."""
    d = b - a
    dd = np.maximum((d * d).sum(-1), 1e-12)
    ap = p[..., None, :] - a
    t = np.clip((ap * d).sum(-1) / dd, 0.0, 1.0)
    q = a + t[..., None] * d
    return q, np.linalg.norm(p[..., None, :] - q, axis=-1)


def _array(obs: Mapping[str, Any], key: str, shape_tail: tuple[int, ...], ndim: int) -> np.ndarray:
    if key not in obs:
        raise PolicyError(
            f"observation has no {key!r} (expected the GroupNav-v0 dict with keys robot, humans, humans_mask, groups, groups_mask, human_group)"
        )
    a = np.asarray(obs[key])
    if a.ndim != ndim or a.shape[ndim - len(shape_tail) :] != shape_tail:
        raise PolicyError(
            f"observation[{key!r}]: expected shape (..., {', '.join(map(str, shape_tail))}) with {ndim} dimensions, got {a.shape}"
        )
    return a


def parse_observation(obs: Mapping[str, Any]) -> NavObservation:
    """The :class:`NavObservation` of a GroupNav-v0 observation dict (masks applied).

    Raises:
        PolicyError: a key is missing or an array has the wrong shape.
    """
    robot = _array(obs, "robot", (9,), 1).astype(np.float64)
    humans = _array(obs, "humans", (7,), 2).astype(np.float64)
    groups = _array(obs, "groups", (8,), 2).astype(np.float64)
    hmask = _array(obs, "humans_mask", (), 1).astype(bool)
    gmask = _array(obs, "groups_mask", (), 1).astype(bool)
    hgroup = _array(obs, "human_group", (), 1).astype(np.int64)
    if (
        hmask.shape[0] != humans.shape[0]
        or hgroup.shape[0] != humans.shape[0]
        or gmask.shape[0] != groups.shape[0]
    ):
        raise PolicyError(
            f"observation: masks {hmask.shape}, {gmask.shape} and human_group {hgroup.shape} do not match "
            f"humans {humans.shape} and groups {groups.shape}"
        )
    # Group rows are renumbered to the real ones; a human in a masked-out group has none.
    new_index = np.full(groups.shape[0] + 1, -1, dtype=np.int64)
    new_index[np.flatnonzero(gmask)] = np.arange(int(gmask.sum()))
    hg = hgroup[hmask]
    hg = np.where(
        (hg >= 0) & (hg < groups.shape[0]), new_index[np.clip(hg, 0, groups.shape[0])], -1
    )
    h, g = humans[hmask], groups[gmask]
    if "walls" in obs or "walls_mask" in obs:
        walls = _array(obs, "walls", (4,), 2).astype(np.float64)
        wmask = _array(obs, "walls_mask", (), 1).astype(bool)
        if wmask.shape[0] != walls.shape[0]:
            raise PolicyError(
                f"observation: walls_mask {wmask.shape} does not match walls {walls.shape}"
            )
        w = walls[wmask]
    else:  # an observation of an older environment: no walls known
        w = np.zeros((0, 4))
    return NavObservation(
        goal=robot[0:2].copy(),
        goal_distance=float(robot[2]),
        velocity=robot[3:5].copy(),
        heading=math.atan2(robot[6], robot[5]),
        radius=float(robot[7]),
        v_max=float(robot[8]),
        human_pos=h[:, 0:2],
        human_vel=h[:, 2:4],
        human_radius=h[:, 4],
        human_group=hg,
        group_centre=g[:, 0:2],
        group_vel=g[:, 2:4],
        group_size=g[:, 4],
        group_extent=g[:, 5],
        group_walking=g[:, 6] > 0.5,
        group_confidence=np.clip(g[:, 7], 0.0, 1.0),
        wall_a=w[:, 0:2],
        wall_b=w[:, 2:4],
    )
