"""A sampling model-predictive navigation policy after G-MPC: :class:`SamplingMPC`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .actions import discrete_actions
from .detour import path_lengths
from .observation import NavObservation, PolicyError, closest_points, parse_observation
from .policy import Policy

__all__ = ["SamplingMPC"]


class SamplingMPC(Policy):
    """A sampling model-predictive controller with a group-space cost (after G-MPC).

    Candidates: constant actions held over ``horizon`` s (a lattice of speeds x headings,
    or of speeds x turn rates for a unicycle, plus ``n_random`` drawn uniformly from the
    action space with the policy's seeded generator; the 81 discrete actions when the
    action space is discrete). Each is rolled out with the robot's kinematics at
    ``substeps`` points per dt (holonomic: ``p += v dt``; unicycle: heading then position),
    people and groups moving at constant velocity, except that people who do not see the
    robot are foreseen pushed apart by each other (``predict``, :meth:`predict_people`).
    Cost, per candidate:

    * ``w_group * sum_g weight_g * mean_t exp(-gap_g(t) / sigma_group)``: ``gap_g`` the
      distance in m from the robot's body to group ``g``'s disc (negative inside);
      ``weight_g`` = confidence, times ``standing_weight`` for a standing group; a group
      whose disc holds the goal is left out;
    * ``w_personal * sum_j mean_t exp(-gap_j(t) / sigma_personal)`` (distance between bodies;
      ``w_personal_unseen`` instead where people do not see the robot, ``people_see_robot``
      false: they will not widen a near pass; 2.0 by default, None takes ``w_personal``;
      ``docs/logs/nav-unseen-personal-rule.md``);
    * ``w_collision`` if the bodies touch at a point of the rollout, counting as touching
      within ``uncertainty * t`` m of a walking person at look-ahead ``t`` s (0.3 m/s: a
      walker's predicted place is less sure the further ahead; scaled by ``|v_j| / 0.3``
      below 0.3 m/s, down to ``standing_margin`` of it (0 by default: a standing person's
      place stays sure; ``docs/logs/nav-standing-margin-rule.md``); none with
      ``people_see_robot``, the environment's ``robot_visible`` under :meth:`from_env`:
      people who see the robot step aside, and a margin round them made the robot wait in
      the corridor until the time ran out), times ``1 - i / T`` for the first such point ``i`` of
      ``T`` with ``graded`` (a later contact costs less, so that when every candidate meets
      somebody the one that meets them last is taken), else times 1;
    * ``w_goal * min_t |goal - p(t)|`` plus a cost-to-go that makes the robot start going
      around a group before it is near it: with ``cost_to_go="path"`` (the default)
      ``w_detour`` times the detour (m) of the shortest path from the rollout's end to the
      goal round the group discs of confidence >= 0.5 (at the end time, grown by the robot's
      radius; :func:`~simcrowd.nav.detour.path_lengths`) over the straight line; with
      ``"depth"`` ``w_sight`` times, for every group disc that the straight line crosses,
      how deep it crosses (m), which leaves a local minimum in front of a group whose gaps
      lie to the side (the robot stops there until the time limit);
    * walls (the observation's segments): ``w_wall * sum_w mean_t exp(-gap_w(t) / sigma_wall)``
      with ``gap_w`` the distance in m from the robot's body to segment ``w``,
      ``w_wall_collision`` if a rollout point touches a wall (``gap_w < 0``; larger than
      ``w_collision``: when every candidate meets someone, hitting a wall is not the way
      out, and stopping never hits one), and
      ``w_wall_sight`` times, for each wall the line from the rollout's end to the goal
      crosses, the shorter way (m) from the crossing to an end of the listed segment plus
      the robot's radius (a detour cost-to-go: a wall across the way is gone round).

    With ``goal_ends`` (the default) a rollout ends where the episode would: the points after
    the end of the first step within the robot's radius of the goal cost nothing (personal
    space, collision, group space, walls), and such a rollout has no cost-to-go, so that the
    robot drives onto a goal that people are about to walk across instead of turning away
    from what it would meet after arriving (``docs/logs/nav-goal-ends-rule.md``).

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
        cost_to_go: str = "path",
        uncertainty: float = 0.3,
        graded: bool = True,
        people_see_robot: bool = False,
        w_detour: float = 1.0,
        detour_clearance: float = 0.3,
        goal_ends: bool = True,
        standing_margin: float = 0.0,
        predict: str = "social",
        push_strength: float = 2.0,
        push_range: float = 0.15,
        w_personal_unseen: float | None = 2.0,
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
        if cost_to_go not in ("path", "depth"):
            raise PolicyError(
                f"SamplingMPC: cost_to_go must be 'path' or 'depth', not {cost_to_go!r}"
            )
        self.cost_to_go, self.w_detour = cost_to_go, float(w_detour)
        self.detour_clearance = float(detour_clearance)
        if not uncertainty >= 0:
            raise PolicyError(f"SamplingMPC: uncertainty must be >= 0 m/s, not {uncertainty!r}")
        self.uncertainty, self.graded = float(uncertainty), bool(graded)
        self.people_see_robot = bool(people_see_robot)
        self.goal_ends = bool(goal_ends)
        if not 0.0 <= standing_margin <= 1.0:
            raise PolicyError(
                f"SamplingMPC: standing_margin must be in [0, 1], not {standing_margin!r}"
            )
        self.standing_margin = float(standing_margin)
        if predict not in ("constant", "social"):
            raise PolicyError(
                f"SamplingMPC: predict must be 'constant' or 'social', not {predict!r}"
            )
        if not (push_strength >= 0 and push_range > 0):
            raise PolicyError(
                "SamplingMPC: expected push_strength >= 0 m/s^2 and push_range > 0 m, "
                f"not {push_strength!r} and {push_range!r}"
            )
        self.predict = predict
        self.push_strength, self.push_range = float(push_strength), float(push_range)
        if w_personal_unseen is not None and not w_personal_unseen >= 0:
            raise PolicyError(
                f"SamplingMPC: w_personal_unseen must be >= 0 or None, not {w_personal_unseen!r}"
            )
        self.w_personal_unseen = (
            float(w_personal) if w_personal_unseen is None else float(w_personal_unseen)
        )

    @classmethod
    def from_env(cls, env: Any, seed: int | None = None, **kwargs: Any) -> SamplingMPC:
        """:meth:`Policy.from_env`, with ``people_see_robot`` from the environment's
        ``robot_visible`` unless given."""
        kwargs.setdefault("people_see_robot", bool(getattr(env.unwrapped, "robot_visible", False)))
        return super().from_env(env, seed=seed, **kwargs)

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
        goal_d = np.linalg.norm(p - o.goal[None, None], axis=-1)  # (K, T)
        alive, arrived = self._until_arrival(goal_d, o.radius)
        if len(o.human_pos):
            q = self.predict_people(o, t)  # (T, M, 2)
            gap = (
                np.linalg.norm(p[:, :, None, :] - q[None], axis=-1)
                - (o.radius + o.human_radius)[None, None]
            )
            near = np.exp(np.minimum(-gap / self.sigma_personal, 20.0)) * alive[:, :, None]
            w_personal = self.w_personal if self.people_see_robot else self.w_personal_unseen
            cost += w_personal * near.mean(axis=1).sum(axis=1)
            # a walker's predicted place is less sure the further ahead: the bodies count as
            # touching within uncertainty * t m at look-ahead t s (scaled down below 0.3 m/s)
            moving = np.minimum(np.linalg.norm(o.human_vel, axis=1) / 0.3, 1.0)  # (M,)
            moving = np.maximum(moving, self.standing_margin)
            rate = 0.0 if self.people_see_robot else self.uncertainty
            hit = (gap < rate * t[None, :, None] * moving[None, None]).any(axis=2) & (alive > 0)
            if self.graded:  # a later contact costs less: 1 at the first point, 1/T at the last
                first = np.where(hit.any(axis=1), hit.argmax(axis=1), hit.shape[1])
                cost += self.w_collision * (1.0 - first / hit.shape[1])
            else:
                cost += self.w_collision * hit.any(axis=1)
        if len(o.wall_a):
            sight = self.cost_to_go == "depth"
            cost += self._wall_costs(o, p, sight=sight, alive=alive, arrived=arrived)
        cost += self.w_goal * np.minimum(goal_d.min(axis=1), float(np.hypot(*o.goal)))
        discs = (np.zeros((0, 2)), np.zeros(0))  # the path cost-to-go's group discs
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
                inside = np.exp(np.minimum(-gap / self.sigma_group, 20.0)) * alive[:, :, None]
                cost += self.w_group * (inside.mean(axis=1) * weight[None]).sum(axis=1)
                if self.cost_to_go == "path":
                    sure = o.group_confidence[keep] >= 0.5
                    discs = (c[-1][sure], ext[sure] + o.radius + self.detour_clearance)
                else:
                    # Cost-to-go: how deep the straight line end -> goal cuts each disc (at
                    # the end time).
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
                    cost += self.w_sight * (depth * weight[None]).sum(axis=1) * ~arrived
        if self.cost_to_go == "path" and (len(discs[1]) or len(o.wall_a)):
            cost += self._detour_cost(o, p[:, -1, :], discs) * ~arrived
        return cost

    def predict_people(self, o: NavObservation, t: np.ndarray) -> np.ndarray:
        """People's positions ``(T, M, 2)`` m (robot frame) at the rollout times ``t``
        ``(T,)`` s. ``predict="constant"``, or people who see the robot
        (``people_see_robot``): at their present velocity. ``"social"`` (the default) for
        people who do not see the robot: they also push each other apart (a social-force
        repulsion of ``push_strength * exp(-gap / push_range)`` m/s^2 between two people
        ``gap`` m apart, none between members of one group, relaxing to their present
        velocity in 0.5 s; semi-implicit Euler steps at the rollout points), so that people
        jammed where they cross are foreseen pushed out of the jam, into a robot they do not
        see (``docs/logs/nav-social-predict-rule.md``). People who see the robot step aside
        for it, which a push among themselves does not foresee: applied to them too, it cost
        the corridor 7 of 60 validation episodes."""
        pos, vel = o.human_pos, o.human_vel
        if (
            self.predict == "constant"
            or self.people_see_robot
            or len(pos) < 2
            or self.push_strength == 0
        ):
            return pos[None] + vel[None] * t[:, None, None]
        r = o.human_radius[:, None] + o.human_radius[None]
        g = o.human_group
        other = ~np.eye(len(pos), dtype=bool) & ~((g[:, None] == g[None]) & (g[:, None] >= 0))
        x, v, out, last = pos.copy(), vel.copy(), np.empty((len(t), *pos.shape)), 0.0
        for i, ti in enumerate(t):
            h = ti - last
            d = x[:, None] - x[None]  # (M, M, 2) from k to j
            dist = np.maximum(np.linalg.norm(d, axis=-1), 1e-6)
            push = self.push_strength * np.exp(np.minimum(-(dist - r) / self.push_range, 20.0))
            a = ((push * other / dist)[..., None] * d).sum(axis=1) + (vel - v) / 0.5
            v = v + a * h
            x = x + v * h
            out[i], last = x, ti
        return out

    def _until_arrival(self, goal_d: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """``(alive float[K, T], arrived bool[K])``: with ``goal_ends``, 1 at the rollout
        points up to the end of the first step whose end lies within ``radius`` m of the goal
        (where the environment ends the episode as a success: nothing after it can cost),
        0 after; without it, 1 everywhere and nobody arrives."""
        K, T = goal_d.shape
        if not self.goal_ends:
            return np.ones((K, T)), np.zeros(K, bool)
        ends = goal_d[:, self.substeps - 1 :: self.substeps] < radius  # (K, steps)
        arrived = ends.any(axis=1)
        last = np.where(arrived, (ends.argmax(axis=1) + 1) * self.substeps, T)
        return (np.arange(T)[None] < last[:, None]).astype(float), arrived

    def _detour_cost(self, o: NavObservation, end: np.ndarray, discs: tuple) -> np.ndarray:
        """(K,) ``w_detour`` times the detour (m) of the shortest path from each rollout's
        end ``end`` (K, 2) to the goal round ``discs`` (centres (D, 2), radii (D,), m) and the
        walls (turning round a wall's end ``radius + detour_clearance`` m from it) over the
        straight line."""
        length = path_lengths(
            end, o.goal, *discs, o.wall_a, o.wall_b, o.radius + self.detour_clearance
        )
        return self.w_detour * (length - np.linalg.norm(end - o.goal, axis=1))

    def _wall_costs(
        self, o: NavObservation, p: np.ndarray, sight: bool, alive: np.ndarray, arrived: np.ndarray
    ) -> np.ndarray:
        """(K,) wall proximity, collision and (with ``sight``) detour costs of rollouts
        ``p`` (K, T, 2) m, counting the points where ``alive`` (K, T) is 1, and no detour for
        the rollouts that ``arrived`` (K,) at the goal (:meth:`_until_arrival`)."""
        a, b = o.wall_a, o.wall_b
        _, d = closest_points(a, b, p)  # (K, T, W)
        gap = d - o.radius
        near = np.exp(np.minimum(-gap / self.sigma_wall, 20.0)) * alive[:, :, None]
        cost = self.w_wall * near.mean(axis=1).sum(axis=1)
        cost += self.w_wall_collision * ((gap < 0) & (alive[:, :, None] > 0)).any(axis=(1, 2))
        if not sight:
            return cost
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
        sight_cost = self.w_wall_sight * np.where(crosses, detour, 0.0).sum(axis=1)
        return cost + sight_cost * ~arrived

    def act(self, obs: Mapping[str, Any]) -> np.ndarray | int:
        o = parse_observation(obs)
        v_max = self._limits(o)
        actions = self.candidates(v_max)
        best = int(np.argmin(self.costs(o, actions)))
        if self.discrete:
            return best
        return self._finish(actions[best], v_max)
