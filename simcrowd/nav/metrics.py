"""Episode metrics of a navigation episode, always from ground truth.

:class:`EpisodeRecorder` is fed the robot's start and goal, then one call per environment
step; :meth:`EpisodeRecorder.metrics` gives the dict that the environment puts in
``info["episode_metrics"]`` at the end of an episode:

- ``success``, ``collision``, ``timeout``, ``out_of_bounds`` (bools: how it ended; at most
  one is true; ``out_of_bounds``: the robot's centre left the world's bounds);
- ``time_to_goal``: s, NaN unless it succeeded;
- ``path_length``: m travelled; ``path_ratio``: path length over the straight start-goal
  distance;
- ``min_distance``: smallest surface-to-surface distance to anybody, m (NaN with nobody);
- ``discomfort_rate``: share of steps closer than the comfort distance to somebody;
- ``intrusion_rate``: share of steps ending inside a group space;
- ``cut_throughs``: groups cut through (:mod:`~simcrowd.nav.groupspace`; each crossing of a
  group counts once, a new one when the robot has left its space and comes back);
- ``jerk``: mean norm of the third derivative of the position, m/s^3, and ``angular_jerk``
  of the heading, rad/s^3 (finite differences of the step velocities);
- ``people_slowdown``: how much the people near the robot (walking, within ``near`` m of it)
  fall short of their desired speed, mean of ``max(0, 1 - speed / desired speed)`` over
  those people and steps (0: nobody slowed; NaN if nobody walked near).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["EpisodeRecorder", "METRIC_NAMES", "people_slowdown"]

#: The keys of ``info["episode_metrics"]``.
METRIC_NAMES = (
    "success",
    "collision",
    "timeout",
    "out_of_bounds",
    "time_to_goal",
    "path_length",
    "path_ratio",
    "min_distance",
    "discomfort_rate",
    "intrusion_rate",
    "cut_throughs",
    "jerk",
    "angular_jerk",
    "people_slowdown",
)


def people_slowdown(
    robot_xy: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    v0: np.ndarray,
    walking: np.ndarray,
    near: float,
    dist: np.ndarray | None = None,
) -> tuple[float, int]:
    """``(sum of max(0, 1 - speed / v0), count)`` over the walking people within ``near`` m of ``robot_xy``;
    ``dist`` ``float64[n]`` their centre distances from ``robot_xy`` (m,
    ``np.hypot(*(position - robot_xy).T)``) when the caller has them."""
    if not len(position):
        return 0.0, 0
    if dist is None:
        dist = np.hypot(*(position - robot_xy).T)
    sel = walking & (dist <= near)
    if not sel.any():
        return 0.0, 0
    speed = np.hypot(*velocity[sel].T)
    return float(np.maximum(0.0, 1.0 - speed / np.maximum(v0[sel], 1e-9)).sum()), int(sel.sum())


class EpisodeRecorder:
    """Accumulates one episode (see the module doc).

    Args:
        start, goal: ``(x, y)`` m. dt: the environment step, s.
        discomfort_distance: comfort distance, m.
    """

    def __init__(self, start, goal, dt: float, discomfort_distance: float = 0.2):
        self.start = np.asarray(start, np.float64)
        self.goal = np.asarray(goal, np.float64)
        self.dt = float(dt)
        self.discomfort_distance = float(discomfort_distance)
        self.steps = 0
        self.path_length = 0.0
        self.min_distance = math.inf
        self.discomfort_steps = 0
        self.intrusion_steps = 0
        self.cut_throughs = 0
        self.velocities: list[tuple[float, float]] = [(0.0, 0.0)]
        self.headings: list[float] = []
        self.slow_sum = 0.0
        self.slow_count = 0
        self.end: dict[str, bool] = {
            "success": False,
            "collision": False,
            "timeout": False,
            "out_of_bounds": False,
        }
        self.time = 0.0

    def add_step(
        self,
        *,
        moved: float,
        velocity,
        heading: float,
        d_min: float,
        intruding: bool,
        new_cut_throughs: int,
        slowdown: tuple[float, int],
    ) -> None:
        """One step: ``moved`` m, the robot's ``velocity`` (m/s) and ``heading`` (rad) after
        it, the smallest distance to anybody, whether it ends inside a group space, the new
        cut-throughs and :func:`people_slowdown`'s pair."""
        self.steps += 1
        self.time = self.steps * self.dt
        self.path_length += float(moved)
        self.min_distance = min(self.min_distance, float(d_min))
        self.discomfort_steps += int(d_min < self.discomfort_distance)
        self.intrusion_steps += int(intruding)
        self.cut_throughs += int(new_cut_throughs)
        self.velocities.append((float(velocity[0]), float(velocity[1])))
        self.headings.append(float(heading))
        self.slow_sum += slowdown[0]
        self.slow_count += slowdown[1]

    def finish(
        self, success: bool, collision: bool, timeout: bool, out_of_bounds: bool = False
    ) -> None:
        self.end = {
            "success": bool(success),
            "collision": bool(collision),
            "timeout": bool(timeout),
            "out_of_bounds": bool(out_of_bounds),
        }

    def metrics(self) -> dict:
        """The episode's metrics (keys :data:`METRIC_NAMES`)."""
        dt, n = self.dt, max(self.steps, 1)
        straight = float(np.linalg.norm(self.goal - self.start))
        v = np.asarray(self.velocities, np.float64)
        jerk = np.diff(v, n=2, axis=0) / dt**2 if len(v) >= 3 else np.zeros((0, 2))
        h = np.asarray(self.headings, np.float64)
        w = (np.mod(np.diff(h) + np.pi, 2 * np.pi) - np.pi) / dt if len(h) >= 2 else np.zeros(0)
        ajerk = np.diff(w, n=2) / dt**2 if len(w) >= 3 else np.zeros(0)
        return {
            **self.end,
            "time_to_goal": self.time if self.end["success"] else math.nan,
            "path_length": self.path_length,
            "path_ratio": self.path_length / straight if straight > 1e-9 else math.nan,
            "min_distance": self.min_distance if math.isfinite(self.min_distance) else math.nan,
            "discomfort_rate": self.discomfort_steps / n,
            "intrusion_rate": self.intrusion_steps / n,
            "cut_throughs": int(self.cut_throughs),
            "jerk": float(np.linalg.norm(jerk, axis=1).mean()) if len(jerk) else 0.0,
            "angular_jerk": float(np.abs(ajerk).mean()) if len(ajerk) else 0.0,
            "people_slowdown": self.slow_sum / self.slow_count if self.slow_count else math.nan,
        }
