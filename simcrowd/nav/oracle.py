"""An oracle planner that knows the crowd's future: :class:`OraclePlanner` (``--policy oracle``).

For evaluation only: it reads the environment's simulation, not the observation alone, so it
shows what a planner could reach on a scene if it knew exactly what the people will do (the
bar a learned policy is held to where no policy reaches 95 %).

It is :class:`~simcrowd.nav.mpc.SamplingMPC` with the constant-velocity prediction of the
people replaced by the simulator's own future: at every step the simulation is copied
(``copy.deepcopy``: pymunk space, people, behaviour and its random generator, so arrivals,
route choices and every force come out exactly as they will) and stepped ``horizon`` s
ahead with the robot driving a plan. People react to the robot, so the future depends on
the plan. The approximation made: one *nominal* copy is rolled out with the robot holding
the action chosen at the previous step, every candidate is costed against the people of
that future (the held action's cost is then exact); then the cheapest candidate not yet
verified is rolled out in a copy of its own (the people reacting to that very candidate) and
costed against it, again while an unverified candidate's nominal cost is below the best
verified one, at most ``verify`` times; the cheapest verified candidate is taken. So the
chosen action's personal-space and collision terms are exact over the horizon (as long as
the robot held it); the unverified candidates' are those of the nominal future. Group, wall and goal terms are the MPC's (groups move at their observed velocity).
The world's bounds are known too: a rollout point outside them costs as a wall hit. With
``goal_ends`` (the MPC's default) the people and bounds terms, as the MPC's own terms, count
only the rollout points before the goal is reached, where the episode would end.

When every verified candidate meets somebody, up to ``verify_collision`` candidates are
verified before giving up (people who cannot avoid the robot in time remain collisions).

Cost per step: ``1 + verify`` copies of the simulation (about 4 ms each on the shipped
scenes) and ``(1 + verify) * horizon / dt * substeps`` simulation steps (about 0.5 ms each):
20-70 ms a step measured on the project's shared 2-core machine, 10-30 times ``mpc``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from .mpc import SamplingMPC
from .observation import PolicyError, parse_observation
from .policy import env_settings

__all__ = ["OraclePlanner", "clone_simulation"]


def clone_simulation(sim: Any) -> Any:
    """A deep copy of a :class:`~simcrowd.crowd.simulation.Simulation` that steps exactly as
    the original would (same people, forces, behaviour and random generator state)."""
    import pymunk.batch as pb

    world = sim.world
    # pymunk.batch's buffers are C objects that cannot be copied; the copy gets a fresh one
    # (and its velocity buffer anew when it maps its rows)
    memo = {id(world._buf): pb.Buffer(), id(world._vel_buf): None}
    out = copy.deepcopy(sim, memo)
    out.world._dirty = True  # body ids differ in the copy: map rows again
    return out


class OraclePlanner(SamplingMPC):
    """:class:`SamplingMPC` planning against the simulation's true future (module doc).

    Args:
        env: the GroupNav-v0 environment it drives (wrapped or not); read at every step.
        verify: how many of the cheapest candidates get a rollout of their own (>= 1), at
            most; ``verify_collision`` while every one verified so far meets somebody.
        horizon: s looked ahead (default 1.5).
        **kwargs: :class:`SamplingMPC`'s and :class:`~simcrowd.nav.policy.Policy`'s.

    Raises:
        PolicyError: a discrete action space, or ``verify`` < 1.
    """

    name = "oracle"

    def __init__(
        self,
        env: Any,
        *args: Any,
        verify: int = 3,
        verify_collision: int = 24,
        horizon: float = 1.5,
        **kwargs: Any,
    ):
        self.base = getattr(env, "unwrapped", env)
        super().__init__(*args, horizon=horizon, **kwargs)
        if self.discrete:
            raise PolicyError("--policy oracle: plans in a Box, not Discrete(81)")
        if int(verify) < 1 or int(verify_collision) < int(verify):
            raise PolicyError(
                f"OraclePlanner: expected 1 <= verify <= verify_collision, got {verify}, "
                f"{verify_collision}"
            )
        self.verify, self.verify_collision = int(verify), int(verify_collision)

    @classmethod
    def from_env(cls, env: Any, seed: int | None = None, **kwargs: Any) -> OraclePlanner:
        """:meth:`Policy.from_env` that also hands the planner ``env`` and its substeps."""
        settings = env_settings(env)
        return cls(env, **settings, seed=seed, substeps=int(env.unwrapped.substeps), **kwargs)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.previous = np.zeros(2)

    # ------------------------------------------------------------------ futures
    def _robot_velocities(self, action: np.ndarray, yaw: float, times: np.ndarray):
        """World velocity (m/s) and heading (rad) of the robot at each rollout point for a
        constant action, as :meth:`rollout` moves it (holonomic: a constant velocity in the
        robot frame of now; unicycle: an arc, the heading turned at omega)."""
        c, s = math.cos(yaw), math.sin(yaw)
        if self.robot == "holonomic":
            vx, vy = c * action[0] - s * action[1], s * action[0] + c * action[1]
            heading = math.atan2(vy, vx) if math.hypot(vx, vy) > 1e-6 else yaw
            return [(vx, vy, heading)] * len(times)
        out = []
        for t in times:
            h = yaw + action[1] * t
            out.append((action[0] * math.cos(h), action[0] * math.sin(h), h))
        return out

    def future(self, action: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """The people at each rollout point when the robot holds ``action`` from now: a list
        over the points (``horizon / dt * substeps`` of them, one per simulation step) of
        ``(positions (n_t, 2) m in the robot frame of now, radii (n_t,) m)``."""
        env = self.base
        if env.sim is None:
            raise PolicyError("--policy oracle: the environment has not been reset")
        sim = clone_simulation(env.sim)
        steps = max(1, int(round(self.horizon / self.dt)))
        h = self.dt / self.substeps
        times = h * np.arange(1, steps * self.substeps + 1)
        x0, y0 = sim.world._robot.position
        c, s = math.cos(env.yaw), math.sin(env.yaw)
        rot = np.array([[c, -s], [s, c]])  # robot frame -> world; rows @ rot = world -> robot
        out = []
        for vx, vy, heading in self._robot_velocities(np.asarray(action, float), env.yaw, times):
            sim.set_robot_velocity(vx, vy, heading)
            sim.step()
            p = sim.people
            local = (p.position - np.array([x0, y0])) @ rot
            out.append((local, p.radius.copy()))
        return out

    def _people_costs(self, p: np.ndarray, radius: float, future, alive: np.ndarray) -> np.ndarray:
        """(K,) personal-space and collision costs of rollouts ``p`` (K, T, 2) against a
        future of :meth:`future` (the MPC's terms, the people where they will be), counting
        the points where ``alive`` (K, T) is 1 (with ``goal_ends``, none after a rollout
        reaches the goal, as the MPC's)."""
        k = p.shape[0]
        personal = np.zeros(k)
        hit = np.zeros(k, bool)
        for i, (q, r) in enumerate(future):
            if not len(q):
                continue
            gap = np.linalg.norm(p[:, i, None, :] - q[None], axis=-1) - (radius + r)[None]
            near = np.exp(np.minimum(-gap / self.sigma_personal, 20.0)).sum(axis=1)
            personal += near * alive[:, i]
            hit |= (gap < 0).any(axis=1) & (alive[:, i] > 0)
        return self.w_personal * personal / max(len(future), 1) + self.w_collision * hit

    def _outside(self, p: np.ndarray, alive: np.ndarray) -> np.ndarray:
        """(K,) whether a rollout point where ``alive`` (K, T) is 1 leaves the world's bounds."""
        env = self.base
        x, y = env.sim.world._robot.position
        c, s = math.cos(env.yaw), math.sin(env.yaw)
        wx = x + c * p[..., 0] - s * p[..., 1]
        wy = y + s * p[..., 0] + c * p[..., 1]
        x0, y0, x1, y1 = env._bounds
        out = (wx < x0) | (wx > x1) | (wy < y0) | (wy > y1)
        return (out & (alive > 0)).any(axis=1)

    # ------------------------------------------------------------------ acting
    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        o = parse_observation(obs)
        v_max = self._limits(o)
        actions = self.candidates(v_max)
        actions = np.concatenate([actions, self.previous[None]])  # holding on is a candidate
        # the MPC's group, wall and goal terms; the people come from the simulation
        empty = np.zeros((0, 2))
        blind = replace(
            o,
            human_pos=empty,
            human_vel=empty,
            human_radius=np.zeros(0),
            human_group=np.zeros(0, np.int64),
        )
        base = self.costs(blind, actions)
        p, _ = self.rollout(actions)
        alive, _ = self._until_arrival(np.linalg.norm(p - o.goal[None, None], axis=-1), o.radius)
        base = base + self.w_wall_collision * self._outside(p, alive)
        total = base + self._people_costs(p, o.radius, self.future(self.previous), alive)
        # verify the cheapest unverified candidate while it may beat the best verified one:
        # at most `verify` rollouts, or `verify_collision` while every verified one meets someone
        verified = np.zeros(len(actions), bool)
        verified[-1] = True  # the nominal future is the held action's own
        for n in range(self.verify_collision):
            best_verified = np.where(verified, total, np.inf).min()
            safe = best_verified < self.w_collision
            rest = np.where(verified, np.inf, total)
            i = int(np.argmin(rest))
            if not np.isfinite(rest[i]) or (
                safe and (n >= self.verify or rest[i] >= best_verified)
            ):
                break
            future = self.future(actions[i])
            total[i] = (
                base[i] + self._people_costs(p[i : i + 1], o.radius, future, alive[i : i + 1])[0]
            )
            verified[i] = True
        best = int(np.argmin(np.where(verified, total, np.inf)))
        self.previous = np.asarray(actions[best], float)
        return self._finish(actions[best], v_max)
