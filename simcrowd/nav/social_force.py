"""Social-force navigation policies: :class:`SocialForce` (goal attraction and repulsion
from people and walls) and :class:`GroupAwareSocialForce` (plus repulsion from group spaces).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .observation import NavObservation
from .policy import Policy, _goal_velocity, _rot90, _unit

__all__ = ["SocialForce", "GroupAwareSocialForce"]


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
