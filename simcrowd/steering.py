"""Steering: where everybody wants to go, as accelerations, and where they face.

Usable without a :class:`~simcrowd.simulation.Simulation` (a navigation environment calls
the same functions): everything works on a :class:`~simcrowd.agents.People` store, the
walls as :class:`Walls` and the robot's pose.

- :func:`accelerations`: the social force model of one step, vectorised over everybody
  (:mod:`simcrowd.forces`): desired velocity towards each person's target (slowing down to
  stop on a spot, speed capped by the free space ahead), pedestrian repulsion (weaker among
  friends, none inside a standing group, stronger from the robot), evasion, wall
  repulsion, Moussaid et al. 2010's group forces for walking groups.
- :func:`capped_velocity`: the velocity after one step, capped at a factor of the desired
  speed.
- :func:`update_heading`: walking people face where they (smoothly) go; slow people turn
  towards a fixed direction where they have one (a standing group's centre, a queue's head).

Units: meters, seconds, radians; accelerations in m/s^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Sequence

import numpy as np

from groupdet.params import Interval, Validated

from . import forces
from .agents import APPROACH, STAND, WALK, People
from .state import RobotPose

__all__ = ["SteeringParams", "Walls", "accelerations", "capped_velocity", "update_heading", "wrap_angle"]

_POSITIVE = [Interval(float, 0, None, closed="neither")]

# Heading model: the walking heading follows the velocity smoothed over this time (s) ...
HEADING_SMOOTHING_TIME = 0.3
# ... once the smoothed speed exceeds this (m/s); slower people turn to their fixed direction
# (where they have one) within about this time (s).
HEADING_MIN_SPEED = 0.3
TURN_TIME = 0.5


@dataclass(frozen=True)
class SteeringParams(Validated):
    """Steering model parameters (accelerations in m/s^2, lengths in m, times in s).

    Attributes:
        tau: relaxation time of the driving force.
        headway_time: T of the speed cap ``v <= gap / T`` (free space ahead).
        ped_strength, ped_range, anisotropy: A, B, lambda of the pedestrian repulsion.
        neighbour_cutoff: radius of the neighbour search.
        same_group_weight: factor on the pedestrian repulsion between members of one group.
        evasion_strength, evasion_range: sidestep oncoming or slower people in one's path.
        wall_strength, wall_range, wall_cutoff: wall repulsion.
        gaze, gaze_half_angle: Moussaid's beta1 and the vision field's half width (rad).
        attraction: beta2. attraction_reach: the attraction acts beyond (N - 1) times this
            from the centre of a group of N. member_repulsion, member_margin: beta3 and d0
            (beyond r_i + r_k).
        arrive_time: people slow down to reach a standing spot in about this time.
        max_speed_factor: speeds are capped at this factor times the desired speed.
    """

    tau: float = 0.5
    headway_time: float = 0.35
    ped_strength: float = 1.0
    ped_range: float = 0.15
    anisotropy: float = 0.6
    neighbour_cutoff: float = 2.0
    same_group_weight: float = 0.3
    evasion_strength: float = 1.0
    evasion_range: float = 0.6
    wall_strength: float = 5.0
    wall_range: float = 0.1
    wall_cutoff: float = 1.0
    gaze: float = 4.0
    gaze_half_angle: float = math.pi / 2
    attraction: float = 3.0
    attraction_reach: float = 0.5
    member_repulsion: float = 1.0
    member_margin: float = 0.35
    arrive_time: float = 0.6
    max_speed_factor: float = 1.3

    constraints: ClassVar = {
        "tau": _POSITIVE,
        "headway_time": _POSITIVE,
        "ped_range": _POSITIVE,
        "anisotropy": [Interval(float, 0, 1)],
        "neighbour_cutoff": _POSITIVE,
        "wall_range": _POSITIVE,
        "wall_cutoff": _POSITIVE,
        "arrive_time": _POSITIVE,
        "attraction_reach": _POSITIVE,
        "max_speed_factor": _POSITIVE,
    }


class Walls:
    """Wall and obstacle edges as two arrays of end points.

    Args:
        segments: ``[((x0, y0), (x1, y1)), ...]`` in meters (a scenario's ``wall_segments()``).

    Attributes:
        a, b: ``float64[m, 2]`` first and second end points, meters.
    """

    def __init__(self, segments: Sequence) -> None:
        self.a = np.array([a for a, _ in segments], float).reshape(-1, 2)
        self.b = np.array([b for _, b in segments], float).reshape(-1, 2)

    def __len__(self) -> int:
        return int(self.a.shape[0])

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance ``float64[k, m]`` m from each of ``points`` ``float[k, 2]`` to each segment."""
        return forces.segment_distance(points, self.a, self.b)[1]


def accelerations(people: People, walls: Walls, params: SteeringParams, robot: RobotPose | None = None,
                  robot_radius: float = 0.0) -> np.ndarray:
    """Accelerations ``float64[n, 2]`` m/s^2 of everybody in ``people`` at their current state.

    Args:
        people: positions, velocities, targets, headings, modes, radii, desired speeds, group
            labels (and the walking groups) of everybody.
        walls: the walls to keep clear of.
        params: the model's parameters.
        robot: the robot's pose and velocity, None without a robot (it is one more body to
            keep clear of; people give it a wider berth).
        robot_radius: the robot's radius, meters.
    """
    p = params
    pos, vel = people.position, people.velocity
    mode, radius = people.mode, people.radius
    e, dist = forces.unit(people.target - pos)
    facing = np.stack([np.cos(people.heading), np.sin(people.heading)], axis=1)
    moving = (mode == WALK) | (mode == APPROACH)
    look = np.where(moving[:, None], e, facing)
    # the robot is one more body to keep clear of
    if robot is not None:
        pos_x = np.vstack([pos, [[robot.x, robot.y]]])
        rad_x = np.append(radius, robot_radius)
        look_x = np.vstack([look, [[math.cos(robot.yaw), math.sin(robot.yaw)]]])
    else:
        pos_x, rad_x, look_x = pos, radius, look
    pairs = forces.neighbour_pairs(pos_x, p.neighbour_cutoff)
    n = people.n
    # desired speed: free speed, slowing down to stop on a spot; capped by the space ahead
    v0 = people.v0
    speed = np.where(mode == WALK, v0, np.minimum(v0, np.maximum(dist - 0.03, 0.0) / p.arrive_time))
    vel_x = np.vstack([vel, [[robot.vx, robot.vy]]]) if robot is not None else vel
    gap = forces.headway(pos_x, look_x, rad_x, pairs, vel_x)[:n]
    speed = np.minimum(speed, gap / p.headway_time)
    acc = forces.driving(vel, e * speed[:, None], p.tau)
    # pedestrian repulsion: weaker among friends, none inside a standing group
    group_x = np.append(people.group, -2) if robot is not None else people.group
    gi, gj = group_x[pairs[:, 0]], group_x[pairs[:, 1]]
    weight = np.where((gi >= 0) & (gi == gj), p.same_group_weight, 1.0)
    if robot is not None:
        weight = np.where((pairs[:, 1] == n), 2.0, weight)  # keep a wider berth from the robot
    stand_x = np.append(mode == STAND, False) if robot is not None else mode == STAND
    weight = np.where(stand_x[pairs[:, 0]] & stand_x[pairs[:, 1]] & (gi == gj), 0.0, weight)
    acc += forces.pair_repulsion(pos_x, look_x, rad_x, pairs, p.ped_strength, p.ped_range, p.anisotropy, weight)[:n]
    acc += forces.evasion(pos_x, look_x, vel_x, rad_x, pairs, np.where(moving, v0, 0.0) if robot is None
                          else np.append(np.where(moving, v0, 0.0), 0.0), p.evasion_strength, p.evasion_range)[:n]
    acc += forces.wall_repulsion(pos, radius, walls.a, walls.b, p.wall_strength, p.wall_range, p.wall_cutoff)
    wg = people.walking_groups()
    if (wg >= 0).any():
        acc += forces.group_gaze(pos, vel, e, wg, p.gaze, p.gaze_half_angle)
        acc += forces.group_attraction(pos, wg, p.attraction, p.attraction_reach)
        wg_x = np.append(wg, -1) if robot is not None else wg
        acc += forces.group_repulsion(pos_x, rad_x, wg_x, pairs, p.member_repulsion, p.member_margin)[:n]
    return acc


def capped_velocity(velocity: np.ndarray, v0: np.ndarray, params: SteeringParams) -> np.ndarray:
    """``velocity`` ``float64[n, 2]`` m/s with each speed capped at ``max_speed_factor``
    times the desired speed ``v0`` ``float[n]`` m/s (at least 0.3 m/s); scaled in place and
    returned."""
    cap = params.max_speed_factor * np.maximum(v0, 0.3)
    _, speed = forces.unit(velocity)
    velocity *= np.minimum(1.0, cap / np.maximum(speed, 1e-9))[:, None]
    return velocity


def update_heading(people: People, face: np.ndarray, dt: float) -> None:
    """Advance everybody's ``heading`` by one step of ``dt`` s (in place in ``people``).

    The smoothed velocity ``heading_velocity`` follows ``velocity`` with a time constant of
    0.3 s; above 0.3 m/s the heading is its direction. Slower people with a fixed direction,
    ``face`` ``float64[n]`` rad (NaN for none), turn towards it within about 0.5 s.
    """
    people.heading_velocity += (people.velocity - people.heading_velocity) * min(1.0, dt / HEADING_SMOOTHING_TIME)
    hv = people.heading_velocity
    _, hs = forces.unit(hv)
    walk_h = np.arctan2(hv[:, 1], hv[:, 0])
    h = people.heading
    h = np.where(hs > HEADING_MIN_SPEED, walk_h, h)
    fixed = ~np.isnan(face) & (hs < HEADING_MIN_SPEED)
    h = np.where(fixed, h + wrap_angle(np.nan_to_num(face) - h) * min(1.0, dt / TURN_TIME), h)
    people.heading = wrap_angle(h)


def wrap_angle(a):
    """Angles (rad, float or array) wrapped to ``[-pi, pi)``."""
    return (a + np.pi) % (2 * np.pi) - np.pi
