"""The base of the navigation policies: :class:`Policy` turns a wanted velocity into an
action of the environment's space (continuous, or the nearest of the 81 discrete actions),
and the two floors, :class:`StraightToGoal` and :class:`RandomPolicy`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .actions import ROBOT_KINDS, to_discrete
from .observation import NavObservation, PolicyError, parse_observation

__all__ = ["Policy", "StraightToGoal", "RandomPolicy", "env_settings"]


def _check_kind(robot: str) -> str:
    if robot not in ROBOT_KINDS:
        raise PolicyError(f"robot: expected one of {', '.join(ROBOT_KINDS)}, got {robot!r}")
    return robot


def _unit(v: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > eps, v / np.maximum(n, eps), 0.0)


def _rot90(v: np.ndarray) -> np.ndarray:
    """``v`` turned 90 degrees to the left (counter-clockwise)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def env_settings(env: Any) -> dict[str, Any]:
    """What a policy reads from a GroupNav-v0 environment (wrapped or not): ``robot`` kind,
    ``v_max`` (m/s), ``w_max`` (rad/s), ``dt`` (s) and whether its action space is
    ``discrete``, as :class:`Policy`'s keyword arguments."""
    from gymnasium import spaces

    base = env.unwrapped
    return {
        "robot": base.robot_kind,
        "v_max": float(base.v_max),
        "w_max": float(base.w_max),
        "dt": float(base.dt),
        "discrete": isinstance(env.action_space, spaces.Discrete),
    }


class Policy:
    """A navigation policy: ``act(obs)`` maps a GroupNav-v0 observation to an action.

    Args:
        robot: ``"holonomic"`` or ``"unicycle"`` (the environment's ``robot_kind``).
        v_max: speed limit in m/s; None reads it from each observation (``robot[8]``).
        w_max: turn-rate limit in rad/s (unicycle only).
        dt: the environment's step in s.
        discrete: return indices of the 81 discrete actions instead of continuous actions.
        seed: for policies that draw random numbers (see :meth:`reset`).

    Subclasses implement :meth:`velocity` (the wanted velocity in the robot frame); the
    base class turns it into the action space's action. A policy keeps no state between
    steps beyond its random generator, so one instance serves many episodes.
    """

    name = "policy"

    def __init__(
        self,
        robot: str = "holonomic",
        v_max: float | None = None,
        w_max: float = 1.0,
        dt: float = 0.25,
        discrete: bool = False,
        seed: int | None = None,
    ):
        self.robot = _check_kind(robot)
        if v_max is not None and not v_max > 0:
            raise PolicyError(f"v_max: expected a speed > 0 m/s, got {v_max}")
        if not w_max > 0:
            raise PolicyError(f"w_max: expected a turn rate > 0 rad/s, got {w_max}")
        if not dt > 0:
            raise PolicyError(f"dt: expected a step > 0 s, got {dt}")
        self.v_max, self.w_max, self.dt, self.discrete = (
            v_max,
            float(w_max),
            float(dt),
            bool(discrete),
        )
        self.reset(seed)

    @classmethod
    def from_env(cls, env: Any, seed: int | None = None, **kwargs: Any) -> Policy:
        """The policy for ``env`` (a GroupNav-v0 environment, wrapped or not): robot kind,
        speed and turn limits, dt and a discrete action space read from it."""
        return cls(**env_settings(env), seed=seed, **kwargs)

    def reset(self, seed: int | None = None) -> None:
        """Reseed the random generator (call at each episode's reset for reproducible runs)."""
        self.rng = np.random.default_rng(seed)

    def _limits(self, o: NavObservation) -> float:
        v_max = self.v_max if self.v_max is not None else o.v_max
        if not v_max > 0:
            raise PolicyError(
                f"observation robot[8] (v_max): expected a speed > 0 m/s, got {v_max}"
            )
        return v_max

    def velocity(self, o: NavObservation, v_max: float) -> np.ndarray:
        """The wanted velocity (2,) in m/s, robot frame; its speed is clipped to ``v_max``."""
        raise NotImplementedError

    def act(self, obs: Mapping[str, Any]) -> np.ndarray | int:
        """The action for one observation (see the module docstring for the spaces)."""
        o = parse_observation(obs)
        v_max = self._limits(o)
        return self._finish(self._continuous(o, v_max), v_max)

    def _continuous(self, o: NavObservation, v_max: float) -> np.ndarray:
        vel = np.asarray(self.velocity(o, v_max), dtype=np.float64)
        return self.velocity_to_action(vel, v_max)

    def velocity_to_action(self, vel: np.ndarray, v_max: float) -> np.ndarray:
        """A wanted velocity (robot frame, m/s) as an action: holonomic, the velocity with its
        speed clipped to ``v_max``; unicycle, a turn toward its direction completed in one
        step where ``w_max`` allows, ``omega = clip(angle / dt)``, and the speed's component
        along the heading reached after the turn, ``v = |vel| max(0, cos(angle - omega dt))``."""
        speed = float(np.hypot(*vel))
        if speed > v_max:
            vel, speed = vel * (v_max / speed), v_max
        if self.robot == "holonomic":
            return vel
        if speed < 1e-9:
            return np.zeros(2)
        angle = math.atan2(vel[1], vel[0])
        omega = float(np.clip(angle / self.dt, -self.w_max, self.w_max))
        v = speed * max(0.0, math.cos(angle - omega * self.dt))
        return np.array([v, omega])

    def _finish(self, action: np.ndarray, v_max: float) -> np.ndarray | int:
        action = np.asarray(action, dtype=np.float64)
        if self.robot == "holonomic":
            speed = float(np.hypot(*action))
            if speed > v_max:
                action = action * (v_max / speed)
            action = np.clip(action, -v_max, v_max)
        else:
            action = np.array(
                [np.clip(action[0], 0.0, v_max), np.clip(action[1], -self.w_max, self.w_max)]
            )
        if self.discrete:
            return to_discrete(action, self.robot, v_max, self.w_max)
        return action.astype(np.float32)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(robot={self.robot!r}, discrete={self.discrete})"


def _goal_velocity(o: NavObservation, v_max: float, dt: float) -> np.ndarray:
    """Toward the goal at ``v_max``, slower in the last step so as not to overshoot it."""
    d = float(np.hypot(*o.goal))
    if d < 1e-9:
        return np.zeros(2)
    return o.goal / d * min(v_max, d / dt)


class StraightToGoal(Policy):
    """Head straight for the goal at ``v_max``, blind to people and groups (a floor)."""

    name = "straight"

    def velocity(self, o: NavObservation, v_max: float) -> np.ndarray:
        return _goal_velocity(o, v_max, self.dt)


class RandomPolicy(Policy):
    """A velocity drawn uniformly from the disc of radius ``v_max`` at every step (seeded by
    :meth:`~Policy.reset`): the floor a learned policy must clear."""

    name = "random"

    def velocity(self, o: NavObservation, v_max: float) -> np.ndarray:
        r = v_max * math.sqrt(float(self.rng.uniform()))
        a = float(self.rng.uniform(-math.pi, math.pi))
        return np.array([r * math.cos(a), r * math.sin(a)])
