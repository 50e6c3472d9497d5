"""The navigation reward: CrowdNav's terms by default, plus group-space terms.

Per environment step of ``dt`` seconds, with ``d`` the smallest surface-to-surface distance
from the robot to anybody:

- ``goal``: ``+goal`` on reaching the goal;
- ``collision``: ``collision`` (negative) on touching a person or a wall;
- ``discomfort``: ``(d - discomfort_distance) * discomfort_scale * dt`` while
  ``d < discomfort_distance``;
- ``timeout``: ``timeout`` at the time limit;
- ``intrusion``: ``intrusion * dt`` per group space the robot stands in;
- ``cut_through``: ``cut_through`` per group the step cut through (a new crossing);
- ``progress``: ``progress * (previous goal distance - goal distance)`` (potential-based,
  0 by default; CrowdNav++ uses 2).

As in CrowdNav, ``goal``, ``collision`` and ``discomfort`` are exclusive (collision first,
then the goal, else discomfort); the others add. Every term is reported, zeros included,
in ``info["reward_terms"]``; the reward is their sum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from groupdet.params import Interval, Satisfies, Validated

__all__ = ["RewardConfig", "REWARD_TERMS", "reward_terms"]

#: The names of the terms, in the order ``info["reward_terms"]`` lists them.
REWARD_TERMS = (
    "goal",
    "collision",
    "discomfort",
    "timeout",
    "intrusion",
    "cut_through",
    "progress",
)

#: Any finite number (a weight may be negative).
_FINITE = Satisfies(
    lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
    "a finite number",
)


@dataclass(frozen=True)
class RewardConfig(Validated):
    """Weights of the reward terms (see the module doc); the defaults are CrowdNav's for
    its terms, and a group space costs like a collision per second spent in it.

    Attributes:
        goal, collision, timeout: one-off terms.
        discomfort_distance: m; discomfort_scale: per m per s.
        intrusion: per second in a group space. cut_through: per crossing.
        progress: per meter of progress towards the goal.
    """

    goal: float = 1.0
    collision: float = -0.25
    discomfort_distance: float = 0.2
    discomfort_scale: float = 0.5
    timeout: float = 0.0
    intrusion: float = -0.25
    cut_through: float = -0.25
    progress: float = 0.0

    constraints: ClassVar = {
        "goal": [_FINITE],
        "collision": [_FINITE],
        "discomfort_distance": [Interval(float, 0, None)],
        "discomfort_scale": [_FINITE],
        "timeout": [_FINITE],
        "intrusion": [_FINITE],
        "cut_through": [_FINITE],
        "progress": [_FINITE],
    }


def reward_terms(
    cfg: RewardConfig,
    *,
    dt: float,
    collision: bool,
    success: bool,
    timeout: bool,
    d_min: float,
    intrusions: int,
    new_cut_throughs: int,
    goal_before: float,
    goal_after: float,
) -> dict[str, float]:
    """The terms of one step (``{name: value}`` in :data:`REWARD_TERMS` order).

    Args:
        dt: the step, s. collision, success, timeout: what happened this step.
        d_min: smallest surface distance robot-people, m (inf with nobody).
        intrusions: group spaces the robot is in after the step.
        new_cut_throughs: groups the step began to cut through.
        goal_before, goal_after: distance to the goal before and after the step, m.
    """
    t = dict.fromkeys(REWARD_TERMS, 0.0)
    if collision:
        t["collision"] = float(cfg.collision)
    elif success:
        t["goal"] = float(cfg.goal)
    elif d_min < cfg.discomfort_distance:
        t["discomfort"] = float((d_min - cfg.discomfort_distance) * cfg.discomfort_scale * dt)
    if timeout and not (collision or success):
        t["timeout"] = float(cfg.timeout)
    t["intrusion"] = float(cfg.intrusion * dt * intrusions)
    t["cut_through"] = float(cfg.cut_through * new_cut_throughs)
    t["progress"] = float(cfg.progress * (goal_before - goal_after))
    return t
