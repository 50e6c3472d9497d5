"""An experiment, not a feature: ``mpc`` with the people foreseen by the crowd's own steering
model (:func:`simcrowd.crowd.steering.accelerations`) run forward from the observation
alone, instead of at constant velocity. ``docs/logs/nav-steering-predict.md`` has the
question and the readings.

Two planners, for ``simcrowd nav-eval --policy MODULE:CLASS``:

- ``benchmarks.results.nav_steering:SteeringMPC``: :class:`~simcrowd.nav.mpc.SamplingMPC`
  whose :meth:`predict_people` steps the observed people (walking where they walk at the
  speed they walk, standing where they stand, in their observed groups, round the listed
  walls) with the robot holding its previous action where people see it;
- ``benchmarks.results.nav_steering:SteeringPlanner``: the oracle's scheme
  (:class:`~simcrowd.nav.oracle.OraclePlanner`: a nominal future, then the cheapest
  candidates verified in futures of their own) with those model futures instead of copies
  of the simulation; it reads the observation only.

Units: meters, seconds, the robot frame of the step (x forward, y left).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simcrowd.crowd.agents import STAND, WALK, People
from simcrowd.crowd.state import RobotPose
from simcrowd.crowd.steering import SteeringParams, Walls, accelerations, capped_velocity
from simcrowd.nav.mpc import SamplingMPC
from simcrowd.nav.observation import NavObservation, parse_observation
from simcrowd.nav.oracle import OraclePlanner

#: m/s: an observed person faster than this walks (along their velocity), else stands.
WALK_SPEED = 0.3
#: m/s: the desired speed of a standing person pushed off their spot (they come back).
STAND_V0 = 1.3


def observed_people(o: NavObservation) -> People:
    """The observed people as a steering store: a walker's target 100 m ahead along their
    velocity and their desired speed their speed; a standing person's target their place;
    group labels the observation's; radius the observation's; heading along the velocity,
    or (standing) towards the robot."""
    pos, vel = o.human_pos.astype(float), o.human_vel.astype(float)
    m = len(pos)
    speed = np.linalg.norm(vel, axis=1)
    walking = speed > WALK_SPEED
    ahead = vel / np.maximum(speed, 1e-9)[:, None]
    people = People()
    people.append(
        {
            "pid": np.arange(m),
            "v0": np.where(walking, speed, STAND_V0),
            "radius": o.human_radius.astype(float),
            "height": np.full(m, 1.7),
            "mass": np.full(m, 70.0),
            "unit": np.full(m, -1),
            "group": np.where(o.human_group >= 0, o.human_group, -1),
            "mode": np.where(walking, WALK, STAND),
            "reach": np.full(m, 0.2),
            "heading": np.where(
                walking, np.arctan2(vel[:, 1], vel[:, 0]), np.arctan2(-pos[:, 1], -pos[:, 0])
            ),
            "sink": np.full(m, -1),
            "position": pos,
            "velocity": vel,
            "target": np.where(walking[:, None], pos + 100.0 * ahead, pos),
            "heading_velocity": vel,
        }
    )
    return people


def steer_forward(
    o: NavObservation,
    robot_velocities: list[tuple[float, float, float]],
    times: np.ndarray,
    params: SteeringParams,
    robot_seen: bool,
) -> np.ndarray:
    """The observed people's positions ``float64[T, M, 2]`` m at ``times`` ``(T,)`` s, the
    robot at the origin now moving with ``robot_velocities`` (``(vx, vy, heading)`` per
    point, m/s and rad); it is one more body to keep clear of where ``robot_seen``."""
    people = observed_people(o)
    walls = Walls([(tuple(a), tuple(b)) for a, b in zip(o.wall_a, o.wall_b)])
    out = np.empty((len(times), people.n, 2))
    rx = ry = last = 0.0
    for i, ((vx, vy, heading), t) in enumerate(zip(robot_velocities, times)):
        h = float(t) - last
        robot = RobotPose(rx, ry, heading, vx, vy) if robot_seen else None
        acc = accelerations(people, walls, params, robot, o.radius)
        people.velocity = capped_velocity(people.velocity + acc * h, people.v0, params)
        people.position = people.position + people.velocity * h
        rx, ry, last = rx + vx * h, ry + vy * h, float(t)
        out[i] = people.position
    return out


class SteeringMPC(SamplingMPC):
    """``mpc`` with :func:`steer_forward` as its prediction of the people (module doc)."""

    name = "mpc-steering"

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.params = SteeringParams()
        self.previous = np.zeros(2)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.previous = np.zeros(2)

    def predict_people(self, o: NavObservation, t: np.ndarray) -> np.ndarray:
        if not len(o.human_pos):
            return np.zeros((len(t), 0, 2))
        vels = OraclePlanner._robot_velocities(self, self.previous, 0.0, t)
        return steer_forward(o, vels, t, self.params, self.people_see_robot)

    def act(self, obs: Any) -> np.ndarray | int:
        o = parse_observation(obs)
        v_max = self._limits(o)
        actions = self.candidates(v_max)
        best = int(np.argmin(self.costs(o, actions)))
        self.previous = np.asarray(actions[best], float)
        return self._finish(actions[best], v_max)


class SteeringPlanner(OraclePlanner):
    """The oracle's planning scheme on :func:`steer_forward`'s futures (module doc)."""

    name = "steering-planner"

    def __init__(self, env: Any, *args: Any, **kwargs: Any):
        super().__init__(env, *args, **kwargs)
        self.params = SteeringParams()
        self._obs: NavObservation | None = None

    @classmethod
    def from_env(cls, env: Any, seed: int | None = None, **kwargs: Any) -> SteeringPlanner:
        kwargs.setdefault("people_see_robot", bool(getattr(env.unwrapped, "robot_visible", False)))
        return super().from_env(env, seed=seed, **kwargs)

    def act(self, obs: Any) -> np.ndarray:
        self._obs = parse_observation(obs)
        return super().act(obs)

    def _outside(self, p: np.ndarray, alive: np.ndarray) -> np.ndarray:
        return np.zeros(p.shape[0], bool)  # the bounds are listed walls of the observation

    def future(self, action: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        o = self._obs
        steps = max(1, int(round(self.horizon / self.dt)))
        times = self.dt / self.substeps * np.arange(1, steps * self.substeps + 1)
        if o is None or not len(o.human_pos):
            return [(np.zeros((0, 2)), np.zeros(0)) for _ in times]
        vels = self._robot_velocities(np.asarray(action, float), 0.0, times)
        q = steer_forward(o, vels, times, self.params, self.people_see_robot)
        return [(q[i], o.human_radius.astype(float)) for i in range(len(times))]
