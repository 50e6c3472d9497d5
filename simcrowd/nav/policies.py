"""Navigation policies that need no learning, for ``simcrowd/GroupNav-v0``.

Every policy acts from the observation dict alone (:func:`parse_observation`), so the same
policy runs on ground-truth and on perceived observations; ``act(obs)`` returns an action of
the environment's action space:

* holonomic: ``float32 [v_forward, v_left]`` in m/s in the robot frame, speed <= ``v_max``;
* unicycle: ``float32 [v, omega]``, ``v`` in ``[0, v_max]`` m/s, ``omega`` in
  ``[-w_max, w_max]`` rad/s (positive = turn left);
* discrete (``discrete=True``): an ``int`` in ``[0, 81)``, the entry of :func:`discrete_actions`
  nearest to the continuous action the policy wanted (:func:`to_discrete`).

Frames: the observation is robot-centric (x forward, y left, metres); people's and groups'
velocities are world velocities expressed in the robot frame (m/s). A rollout (in
:class:`SamplingMPC`) happens in the robot frame of the current step, which is inertial over
the rollout (the robot's own turning is integrated explicitly).

Policies:

* :class:`StraightToGoal`: head for the goal at ``v_max`` (a floor).
* :class:`SocialForce`: Helbing-style goal attraction plus exponential repulsion from people,
  integrated as a velocity update that is stable at dt 0.25 s.
* :class:`GroupAwareSocialForce`: the same plus repulsion from group spaces (each group's disc
  of radius ``extent`` around its centre), stronger for standing groups.
* :class:`SamplingMPC`: after G-MPC: constant candidate actions rolled out for about 1 s
  against constant-velocity people and groups; cost = group-space proximity + personal
  space + collision + distance to goal; the cheapest candidate is taken.

Build one for an environment with ``Policy.from_env(env, seed=...)`` (reads
``env.unwrapped.robot_kind``, ``v_max``, ``w_max``, ``dt`` and whether the action space is
discrete), or by name with :func:`make_policy`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SimcrowdError

__all__ = [
    "PolicyError",
    "NavObservation",
    "parse_observation",
    "discrete_actions",
    "to_discrete",
    "Policy",
    "StraightToGoal",
    "SocialForce",
    "GroupAwareSocialForce",
    "SamplingMPC",
    "POLICIES",
    "make_policy",
    "RandomPolicy",
]

ROBOT_KINDS = ("holonomic", "unicycle")
N_SPEEDS, N_HEADINGS = 5, 16
"""The discrete action space: action 0 = stop, then 5 speeds x 16 headings (81 actions)."""


class PolicyError(SimcrowdError, ValueError):
    """A policy cannot be built or cannot read an observation; one-line message."""


# --- observations -------------------------------------------------------------------------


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


# --- actions ------------------------------------------------------------------------------


def _check_kind(robot: str) -> str:
    if robot not in ROBOT_KINDS:
        raise PolicyError(f"robot: expected one of {', '.join(ROBOT_KINDS)}, got {robot!r}")
    return robot


def discrete_actions(robot: str, v_max: float, w_max: float) -> np.ndarray:
    """The (81, 2) continuous actions of the discrete action space (CrowdNav's 81).

    Row 0 is stop; row ``1 + 16 * i + j`` is speed ``i`` (of 5, exponentially spaced up to
    ``v_max``: ``(e^((i+1)/5) - 1) / (e - 1) * v_max``) with heading ``j`` (of 16): for a
    holonomic robot the direction ``2 pi j / 16`` in the robot frame, the row being
    ``[v_forward, v_left]``; for a unicycle the turn rate ``linspace(-w_max, w_max, 16)[j]``,
    the row being ``[v, omega]``.
    """
    _check_kind(robot)
    speeds = (np.exp((np.arange(N_SPEEDS) + 1) / N_SPEEDS) - 1) / (math.e - 1) * v_max
    table = np.zeros((1 + N_SPEEDS * N_HEADINGS, 2))
    if robot == "holonomic":
        angles = 2 * np.pi * np.arange(N_HEADINGS) / N_HEADINGS
        table[1:, 0] = (speeds[:, None] * np.cos(angles)[None]).ravel()
        table[1:, 1] = (speeds[:, None] * np.sin(angles)[None]).ravel()
    else:
        rates = np.linspace(-w_max, w_max, N_HEADINGS)
        table[1:, 0] = np.repeat(speeds, N_HEADINGS)
        table[1:, 1] = np.tile(rates, N_SPEEDS)
    return table


def to_discrete(action: np.ndarray, robot: str, v_max: float, w_max: float) -> int:
    """The index of the :func:`discrete_actions` row nearest to a continuous ``action``
    (holonomic: Euclidean in m/s; unicycle: with ``v / v_max`` and ``omega / w_max`` scaled
    to the same range)."""
    table = discrete_actions(robot, v_max, w_max)
    scale = (
        np.array([1.0, 1.0])
        if robot == "holonomic"
        else np.array([1.0 / max(v_max, 1e-9), 1.0 / max(w_max, 1e-9)])
    )
    d = (((table - np.asarray(action, dtype=np.float64)[None]) * scale) ** 2).sum(axis=1)
    return int(np.argmin(d))


def _unit(v: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > eps, v / np.maximum(n, eps), 0.0)


def _rot90(v: np.ndarray) -> np.ndarray:
    """``v`` turned 90 degrees to the left (counter-clockwise)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


# --- the base class -----------------------------------------------------------------------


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
        from gymnasium import spaces

        base = env.unwrapped
        return cls(
            robot=base.robot_kind,
            v_max=float(base.v_max),
            w_max=float(base.w_max),
            dt=float(base.dt),
            discrete=isinstance(env.action_space, spaces.Discrete),
            seed=seed,
            **kwargs,
        )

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


class SocialForce(Policy):
    """A social-force robot (Helbing & Molnar 1995): goal attraction plus repulsion from people.

    Acceleration (m/s^2) = ``(v0 e_goal - v) / tau`` + per person
    ``A exp((r + r_j - d_j) / B) w(phi) (n_j + side t_j)``, with ``n_j`` the unit vector
    from the person to the robot, ``w(phi) = lam + (1 - lam)(1 + cos phi) / 2`` weighting
    people ahead of the goal direction more (anisotropy), and ``t_j`` a sideways push
    (``side`` of the repulsion) toward the side away from the person, so that a person
    straight ahead is passed instead of met head-on (left when exactly ahead). People are
    taken at their positions ``anticipation`` s ahead (constant velocity). The repulsion is
    clipped to ``a_max``; the velocity is updated as ``v + dt * a`` with ``dt / tau <= 1``
    (stable at dt 0.25 s: the goal term relaxes, never overshoots) and its speed clipped to
    ``v_max``.

    Walls (the observation's ``walls``, robot frame): each listed segment within
    ``wall_cutoff`` m of the body pushes with ``A_w exp(-gap / B_w) (n + side_w f t)`` from its
    closest point, ``gap`` the distance in m from the robot's body to it, ``n`` the unit
    vector from that point to the robot, ``t`` the wall's direction on the goal's side (left
    when the wall is square to the goal) and ``f = clip(-n . e_goal, 0, 1)`` (sideways only
    while the goal lies beyond the wall), so that a wall across the way is slid along to its
    end. Near a wall the other pushes (people, groups) lose their part toward it, scaled by
    ``clip(gap / wall_cutoff, 0, 1)``, and the final velocity's part toward each wall is cut
    so that one step of ``dt`` keeps ``wall_safety`` m of clearance (holonomic: that part is
    removed, the robot slides; unicycle: the speed is reduced).

    Args (beyond :class:`Policy`'s): A (m/s^2), B (m), tau (s), lam, side, anticipation (s),
    a_max (m/s^2), A_w (m/s^2), B_w (m), side_w, wall_cutoff (m), wall_safety (m).
    """

    name = "social-force"

    def __init__(
        self,
        *args: Any,
        A: float = 3.0,
        B: float = 0.5,
        tau: float = 0.5,
        lam: float = 0.35,
        side: float = 0.5,
        anticipation: float = 1.0,
        a_max: float = 8.0,
        A_w: float = 4.0,
        B_w: float = 0.25,
        side_w: float = 1.0,
        wall_cutoff: float = 1.0,
        wall_safety: float = 0.08,
        **kwargs: Any,
    ):
        super().__init__(*args, **kwargs)
        self.A, self.B, self.tau, self.lam, self.side = A, B, max(tau, self.dt), lam, side
        self.anticipation, self.a_max = anticipation, a_max
        self.A_w, self.B_w, self.side_w, self.wall_cutoff, self.wall_safety = (
            A_w,
            B_w,
            side_w,
            wall_cutoff,
            wall_safety,
        )

    def _wall_geometry(self, o: NavObservation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest points (W, 2) m, unit vectors from them to the robot (W, 2) and body gaps (W,) m."""
        q, d = o.wall_closest()
        n = np.where(d[:, None] > 1e-9, -q / np.maximum(d, 1e-9)[:, None], 0.0)
        return q, n, d - o.radius

    def _wall_force(self, o: NavObservation, e_goal: np.ndarray) -> np.ndarray:
        """Repulsion (2,) m/s^2 from the walls within ``wall_cutoff`` (see the class doc)."""
        if not len(o.wall_a):
            return np.zeros(2)
        _, n, gap = self._wall_geometry(o)
        near = gap < self.wall_cutoff
        if not near.any():
            return np.zeros(2)
        n, gap = n[near], gap[near]
        t = _unit(o.wall_b[near] - o.wall_a[near])
        # The wall's direction on the goal's side, the current motion breaking near-ties (so the
        # robot keeps sliding the way it goes instead of dithering in front of the middle of a
        # wall square to the goal); an exact tie: the direction to the left of the goal's.
        v_ref = max(float(o.v_max), 1e-9)
        along = t @ (e_goal + o.velocity / v_ref)
        sign = np.where(np.abs(along) > 1e-3, np.sign(along), np.sign(t @ _rot90(e_goal) + 1e-12))
        t = t * sign[:, None]
        facing = np.clip(-(n @ e_goal), 0.0, 1.0)[:, None]
        mag = self.A_w * np.exp(np.minimum(-gap / self.B_w, 10.0))
        return (mag[:, None] * (n + self.side_w * facing * t)).sum(axis=0)

    def _soften_toward_walls(self, o: NavObservation, f: np.ndarray) -> np.ndarray:
        """``f`` (2,) with its part toward each wall within ``wall_cutoff`` scaled by
        ``clip(gap / wall_cutoff, 0, 1)`` (pushes from people and groups cannot drive the robot
        into a wall)."""
        if not len(o.wall_a):
            return f
        _, n, gap = self._wall_geometry(o)
        for k in np.flatnonzero(gap < self.wall_cutoff):
            toward = -float(f @ n[k])  # > 0: pushing toward wall k
            if toward > 0:
                f = f + n[k] * toward * (1.0 - max(0.0, float(gap[k])) / self.wall_cutoff)
        return f

    def wall_guard(self, o: NavObservation, vel: np.ndarray) -> np.ndarray:
        """A robot-frame velocity (2,) m/s whose part toward each wall lets one step of ``dt``
        keep ``wall_safety`` m of clearance (that part removed where it would not)."""
        if not len(o.wall_a):
            return vel
        _, n, gap = self._wall_geometry(o)
        vel = np.array(vel, dtype=np.float64)
        for k in np.argsort(gap):
            allowed = max(0.0, float(gap[k]) - self.wall_safety) / self.dt
            toward = -float(vel @ n[k])
            if toward > allowed:
                vel = vel + n[k] * (toward - allowed)
        return vel

    def _continuous(self, o: NavObservation, v_max: float) -> np.ndarray:
        vel = self.wall_guard(o, np.asarray(self.velocity(o, v_max), dtype=np.float64))
        action = self.velocity_to_action(vel, v_max)
        if self.robot == "unicycle" and len(o.wall_a) and action[0] > 0:
            # the motion after the turn, not the wanted velocity, must keep clear
            h = action[1] * self.dt
            move = action[0] * np.array([math.cos(h), math.sin(h)])
            guarded = self.wall_guard(o, move)
            if not np.allclose(guarded, move):
                _, n, gap = self._wall_geometry(o)
                toward = -(n @ move)
                allowed = np.maximum(gap - self.wall_safety, 0.0) / self.dt
                scale = np.where(toward > allowed, allowed / np.maximum(toward, 1e-12), 1.0)
                action = np.array([action[0] * float(np.clip(scale.min(), 0.0, 1.0)), action[1]])
        return action

    def _people_force(self, o: NavObservation, e_goal: np.ndarray) -> np.ndarray:
        if not len(o.human_pos):
            return np.zeros(2)
        p = o.human_pos + o.human_vel * self.anticipation
        d = np.linalg.norm(p, axis=1)
        n = _unit(-p)  # person -> robot
        cos_phi = (-n) @ e_goal if np.any(e_goal) else np.ones(len(p))
        w = self.lam + (1 - self.lam) * (1 + cos_phi) / 2
        mag = self.A * np.exp(np.minimum((o.radius + o.human_radius - d) / self.B, 10.0)) * w
        # Sideways: away from the side the person is on (cross of goal direction and person).
        cross = e_goal[0] * p[:, 1] - e_goal[1] * p[:, 0]
        sign = np.where(cross > 1e-6, -1.0, 1.0)  # person on the left -> go right; ahead -> left
        t = _rot90(np.broadcast_to(e_goal, p.shape)) * sign[:, None]
        ahead = np.clip(cos_phi, 0.0, 1.0)[:, None]  # only people ahead push sideways
        return (mag[:, None] * (n + self.side * ahead * t)).sum(axis=0)

    def _extra_force(self, o: NavObservation, e_goal: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def velocity(self, o: NavObservation, v_max: float) -> np.ndarray:
        v_goal = _goal_velocity(o, v_max, self.dt)
        e_goal = _unit(o.goal)
        f_rep = self._soften_toward_walls(
            o, self._people_force(o, e_goal) + self._extra_force(o, e_goal)
        )
        f_rep = f_rep + self._wall_force(o, e_goal)
        norm = float(np.hypot(*f_rep))
        if norm > self.a_max:
            f_rep = f_rep * (self.a_max / norm)
        a = (v_goal - o.velocity) / self.tau + f_rep
        return o.velocity + self.dt * a


class GroupAwareSocialForce(SocialForce):
    """:class:`SocialForce` plus repulsion from group spaces.

    Each group (a disc of radius ``extent`` around its centre, taken ``anticipation`` s ahead
    for walking groups) pushes with ``A_g exp(-gap / B_g) (n + side t)``, ``gap`` the
    distance in m from the robot's body to the disc (negative inside), ``n`` the unit vector
    from the centre to the robot and ``t`` the sideways direction around the disc on the
    goal's side (left when the goal lies straight behind the centre). ``A_g`` is
    ``A_standing`` for standing groups and ``A_walking`` for walking ones, times the group's
    confidence. A group whose disc holds the goal does not push (the robot must go in).

    Args (beyond :class:`SocialForce`'s): A_standing, A_walking (m/s^2), B_g (m), group_side.
    """

    name = "group-sf"

    def __init__(
        self,
        *args: Any,
        A_standing: float = 6.0,
        A_walking: float = 3.0,
        B_g: float = 0.5,
        group_side: float = 1.0,
        **kwargs: Any,
    ):
        super().__init__(*args, **kwargs)
        self.A_standing, self.A_walking, self.B_g, self.group_side = (
            A_standing,
            A_walking,
            B_g,
            group_side,
        )

    def _extra_force(self, o: NavObservation, e_goal: np.ndarray) -> np.ndarray:
        if not len(o.group_centre):
            return np.zeros(2)
        c = o.group_centre + np.where(
            o.group_walking[:, None], o.group_vel * self.anticipation, 0.0
        )
        keep = np.linalg.norm(o.goal[None] - c, axis=1) > o.group_extent
        if not keep.any():
            return np.zeros(2)
        c, extent = c[keep], o.group_extent[keep]
        strength = (
            np.where(o.group_walking[keep], self.A_walking, self.A_standing)
            * o.group_confidence[keep]
        )
        d = np.linalg.norm(c, axis=1)
        gap = d - extent - o.radius
        n = _unit(-c)
        n = np.where(d[:, None] > 1e-9, n, _rot90(np.broadcast_to(e_goal, c.shape)))
        # Around the disc toward the goal: the tangent whose direction agrees with the goal's.
        t = _rot90(n)
        sign = np.where((t @ e_goal) < -1e-6, -1.0, 1.0)
        t = t * sign[:, None]
        facing = np.clip(-(n @ e_goal), 0.0, 1.0)[:, None]  # sideways only while the disc is ahead
        mag = strength * np.exp(np.minimum(-gap / self.B_g, 10.0))
        return (mag[:, None] * (n + self.group_side * facing * t)).sum(axis=0)


class SamplingMPC(Policy):
    """A sampling model-predictive controller with a group-space cost (after G-MPC).

    Candidates: constant actions held over ``horizon`` s (a lattice of speeds x headings,
    or of speeds x turn rates for a unicycle, plus ``n_random`` drawn uniformly from the
    action space with the policy's seeded generator; the 81 discrete actions when the
    action space is discrete). Each is rolled out with the robot's kinematics at
    ``substeps`` points per dt (holonomic: ``p += v dt``; unicycle: heading then position),
    people and groups moving at constant velocity. Cost, per candidate:

    * ``w_group * sum_g weight_g * mean_t exp(-gap_g(t) / sigma_group)``: ``gap_g`` the
      distance in m from the robot's body to group ``g``'s disc (negative inside);
      ``weight_g`` = confidence, times ``standing_weight`` for a standing group; a group
      whose disc holds the goal is left out;
    * ``w_personal * sum_j mean_t exp(-gap_j(t) / sigma_personal)`` (distance between bodies);
    * ``w_collision`` if the bodies touch at any point of the rollout;
    * ``w_goal * min_t |goal - p(t)|`` plus ``w_sight`` times, for every group disc that the
      line from the rollout's end to the goal crosses, how deep it crosses (m), a cheap
      cost-to-go that makes the robot start going around a group before it is near it;
    * walls (the observation's segments): ``w_wall * sum_w mean_t exp(-gap_w(t) / sigma_wall)``
      with ``gap_w`` the distance in m from the robot's body to segment ``w``,
      ``w_wall_collision`` if a rollout point touches a wall (``gap_w < 0``; larger than
      ``w_collision``: when every candidate meets someone, hitting a wall is not the way
      out, and stopping never hits one), and
      ``w_wall_sight`` times, for each wall the line from the rollout's end to the goal
      crosses, the shorter way (m) from the crossing to an end of the listed segment plus
      the robot's radius (a detour cost-to-go: a wall across the way is gone round).

    The cheapest candidate is returned. Everything is vectorised over candidates, rollout
    points, people and groups (about 100 x 8 x 20: about 2 ms).
    """

    name = "mpc"

    def __init__(
        self,
        *args: Any,
        horizon: float = 1.0,
        substeps: int = 2,
        n_speeds: int = 4,
        n_headings: int = 16,
        n_random: int = 32,
        w_goal: float = 1.0,
        w_sight: float = 2.0,
        w_group: float = 2.0,
        w_personal: float = 0.5,
        w_collision: float = 100.0,
        sigma_group: float = 0.3,
        sigma_personal: float = 0.2,
        standing_weight: float = 2.0,
        w_wall: float = 2.0,
        sigma_wall: float = 0.25,
        w_wall_sight: float = 1.0,
        w_wall_collision: float = 1000.0,
        **kwargs: Any,
    ):
        super().__init__(*args, **kwargs)
        if not horizon > 0 or substeps < 1 or n_speeds < 1 or n_headings < 1 or n_random < 0:
            raise PolicyError(
                "SamplingMPC: expected horizon > 0 s, substeps, n_speeds, n_headings >= 1 and n_random >= 0"
            )
        self.horizon, self.substeps = horizon, int(substeps)
        self.n_speeds, self.n_headings, self.n_random = (
            int(n_speeds),
            int(n_headings),
            int(n_random),
        )
        self.w_goal, self.w_sight, self.w_group, self.w_personal, self.w_collision = (
            w_goal,
            w_sight,
            w_group,
            w_personal,
            w_collision,
        )
        self.sigma_group, self.sigma_personal, self.standing_weight = (
            sigma_group,
            sigma_personal,
            standing_weight,
        )
        self.w_wall, self.sigma_wall, self.w_wall_sight = w_wall, sigma_wall, w_wall_sight
        self.w_wall_collision = w_wall_collision

    def candidates(self, v_max: float) -> np.ndarray:
        """(K, 2) candidate actions (the discrete table when discrete)."""
        if self.discrete:
            return discrete_actions(self.robot, v_max, self.w_max)
        speeds = v_max * np.arange(1, self.n_speeds + 1) / self.n_speeds
        if self.robot == "holonomic":
            a = 2 * np.pi * np.arange(self.n_headings) / self.n_headings
            lattice = np.concatenate(
                [
                    np.zeros((1, 2)),
                    (speeds[:, None, None] * np.stack([np.cos(a), np.sin(a)], -1)[None]).reshape(
                        -1, 2
                    ),
                ]
            )
            r = v_max * np.sqrt(self.rng.random(self.n_random))
            th = self.rng.uniform(-np.pi, np.pi, self.n_random)
            rand = np.stack([r * np.cos(th), r * np.sin(th)], -1)
        else:
            rates = np.linspace(-self.w_max, self.w_max, max(self.n_headings // 2 + 1, 3))
            sp = np.concatenate([[0.0], speeds])
            lattice = np.stack(np.meshgrid(sp, rates, indexing="ij"), -1).reshape(-1, 2)
            rand = np.stack(
                [
                    self.rng.uniform(0, v_max, self.n_random),
                    self.rng.uniform(-self.w_max, self.w_max, self.n_random),
                ],
                -1,
            )
        return np.concatenate([lattice, rand])

    def rollout(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Robot positions (K, T, 2) in m (robot frame of now) at times (T,) s for constant actions."""
        steps = max(1, int(round(self.horizon / self.dt)))
        h = self.dt / self.substeps
        t = h * np.arange(1, steps * self.substeps + 1)
        if self.robot == "holonomic":
            return actions[:, None, :] * t[None, :, None], t
        v, w = actions[:, 0:1], actions[:, 1:2]
        # The heading turns at omega throughout (an arc), sampled at the substeps.
        theta = w * t[None]
        dx = v * np.cos(theta) * h
        dy = v * np.sin(theta) * h
        return np.stack([np.cumsum(dx, 1), np.cumsum(dy, 1)], -1), t

    def costs(self, o: NavObservation, actions: np.ndarray) -> np.ndarray:
        """(K,) cost of each candidate action (see the class docstring)."""
        p, t = self.rollout(actions)  # (K, T, 2)
        cost = np.zeros(len(actions))
        if len(o.human_pos):
            q = o.human_pos[None] + o.human_vel[None] * t[:, None, None]  # (T, M, 2)
            gap = (
                np.linalg.norm(p[:, :, None, :] - q[None], axis=-1)
                - (o.radius + o.human_radius)[None, None]
            )
            cost += self.w_personal * np.exp(np.minimum(-gap / self.sigma_personal, 20.0)).mean(
                axis=1
            ).sum(axis=1)
            cost += self.w_collision * (gap < 0).any(axis=(1, 2))
        if len(o.wall_a):
            cost += self._wall_costs(o, p)
        goal_d = np.linalg.norm(p - o.goal[None, None], axis=-1)  # (K, T)
        cost += self.w_goal * np.minimum(goal_d.min(axis=1), float(np.hypot(*o.goal)))
        if len(o.group_centre):
            keep = np.linalg.norm(o.goal[None] - o.group_centre, axis=1) > o.group_extent
            if keep.any():
                c0, vel, ext = o.group_centre[keep], o.group_vel[keep], o.group_extent[keep]
                weight = o.group_confidence[keep] * np.where(
                    o.group_walking[keep], 1.0, self.standing_weight
                )
                c = c0[None] + vel[None] * t[:, None, None]  # (T, G, 2)
                gap = (
                    np.linalg.norm(p[:, :, None, :] - c[None], axis=-1) - ext[None, None] - o.radius
                )
                cost += self.w_group * (
                    np.exp(np.minimum(-gap / self.sigma_group, 20.0)).mean(axis=1) * weight[None]
                ).sum(axis=1)
                # Cost-to-go: how deep the straight line end -> goal cuts each disc (at the end time).
                a, b = p[:, -1, :], o.goal
                ab = b[None] - a  # (K, 2)
                ce = c[-1]  # (G, 2)
                denom = np.maximum((ab**2).sum(-1), 1e-9)[:, None]
                s = np.clip(
                    ((ce[None] - a[:, None]) * ab[:, None]).sum(-1) / denom, 0.0, 1.0
                )  # (K, G)
                closest = a[:, None] + s[..., None] * ab[:, None]
                depth = np.maximum(
                    ext[None] + o.radius - np.linalg.norm(closest - ce[None], axis=-1), 0.0
                )
                cost += self.w_sight * (depth * weight[None]).sum(axis=1)
        return cost

    def _wall_costs(self, o: NavObservation, p: np.ndarray) -> np.ndarray:
        """(K,) wall proximity, collision and detour costs of rollouts ``p`` (K, T, 2) m."""
        a, b = o.wall_a, o.wall_b
        _, d = closest_points(a, b, p)  # (K, T, W)
        gap = d - o.radius
        cost = self.w_wall * np.exp(np.minimum(-gap / self.sigma_wall, 20.0)).mean(axis=1).sum(
            axis=1
        )
        cost += self.w_wall_collision * (gap < 0).any(axis=(1, 2))
        # detour: the line end -> goal crossing a wall (segment-segment intersection)
        e = p[:, -1, :]  # (K, 2)
        r = o.goal[None] - e  # (K, 2)
        sw = b - a  # (W, 2)
        denom = r[:, None, 0] * sw[None, :, 1] - r[:, None, 1] * sw[None, :, 0]  # (K, W)
        ae = a[None] - e[:, None]  # (K, W, 2)
        safe = np.where(np.abs(denom) > 1e-12, denom, 1.0)
        u = (ae[..., 0] * sw[None, :, 1] - ae[..., 1] * sw[None, :, 0]) / safe  # along end -> goal
        v = (ae[..., 0] * r[:, None, 1] - ae[..., 1] * r[:, None, 0]) / safe  # along the wall
        crosses = (np.abs(denom) > 1e-12) & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
        length = np.linalg.norm(sw, axis=1)[None]  # (1, W)
        detour = np.minimum(v, 1 - v) * length + o.radius
        cost += self.w_wall_sight * np.where(crosses, detour, 0.0).sum(axis=1)
        return cost

    def act(self, obs: Mapping[str, Any]) -> np.ndarray | int:
        o = parse_observation(obs)
        v_max = self._limits(o)
        actions = self.candidates(v_max)
        best = int(np.argmin(self.costs(o, actions)))
        if self.discrete:
            return best
        return self._finish(actions[best], v_max)


POLICIES: dict[str, type[Policy]] = {
    "random": RandomPolicy,
    "straight": StraightToGoal,
    "social-force": SocialForce,
    "group-sf": GroupAwareSocialForce,
    "mpc": SamplingMPC,
}
"""The shipped policies by name (``simcrowd nav-eval --policy NAME``)."""


def make_policy(name: str, env: Any, seed: int | None = None, **kwargs: Any) -> Policy:
    """The shipped policy ``name`` (a key of :data:`POLICIES`) for ``env``.

    Raises:
        PolicyError: an unknown name (the message lists the known ones).
    """
    if name not in POLICIES:
        raise PolicyError(
            f"unknown policy {name!r}; known: {', '.join(POLICIES)} (or MODULE:CLASS, or sb3:PATH.zip)"
        )
    return POLICIES[name].from_env(env, seed=seed, **kwargs)
