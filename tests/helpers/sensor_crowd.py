"""A small kinematic crowd (no physics) for the sensor and dataset tests.

People walk in straight lines around a robot at the origin: pairs and trios side by side,
plus people alone; frames at 15 fps. Deterministic for a given seed.
"""

from __future__ import annotations

import numpy as np

from simcrowd.crowd.state import FrameState, RobotPose


def walking_crowd(
    n_frames: int = 61, seed: int = 0, units: int = 6, robot_speed: float = 0.3
) -> list[FrameState]:
    rng = np.random.default_rng(seed)
    ids, start, vel, group, radius, height = [], [], [], [], [], []
    pid = 0
    for g in range(units):
        size = int(rng.choice([1, 2, 3]))
        angle = rng.uniform(-np.pi, np.pi)
        dist = rng.uniform(3.0, 12.0)
        center = dist * np.array([np.cos(angle), np.sin(angle)])
        heading = rng.uniform(-np.pi, np.pi)
        speed = rng.uniform(0.6, 1.4)
        v = speed * np.array([np.cos(heading), np.sin(heading)])
        side = np.array([-np.sin(heading), np.cos(heading)])
        for k in range(size):
            ids.append(pid)
            pid += 1
            start.append(center + (k - (size - 1) / 2) * 0.7 * side)
            vel.append(v)
            group.append(g if size > 1 else -1)
            radius.append(rng.uniform(0.2, 0.28))
            height.append(rng.uniform(1.55, 1.9))
    ids = np.array(ids, np.int64)
    start, vel = np.array(start), np.array(vel)
    group, radius, height = np.array(group, np.int64), np.array(radius), np.array(height)
    states = []
    for f in range(n_frames):
        t = f / 15.0
        pos = start + t * vel
        heading = np.arctan2(vel[:, 1], vel[:, 0])
        robot = RobotPose(x=robot_speed * t, y=0.0, yaw=0.0, vx=robot_speed, vy=0.0)
        states.append(FrameState(f, t, ids, pos, vel, heading, radius, height, group, robot))
    return states
