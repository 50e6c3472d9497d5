"""Named records of the simulated world at one output frame.

The world (:mod:`simcrowd.crowd.world`) emits one :class:`FrameState` per output frame; the
writers, the renderer and the sensors (:mod:`simcrowd.sensors`) consume them. All
quantities are SI: meters, seconds, radians, in the world's ground-plane frame (x right,
y up, heading measured counter-clockwise from +x).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FrameState", "RobotPose"]


@dataclass(frozen=True)
class RobotPose:
    """The robot (sensor platform) on the ground plane.

    Attributes:
        x, y: position in meters.
        yaw: heading in radians, counter-clockwise from +x.
        vx, vy: velocity in m/s.
    """

    x: float
    y: float
    yaw: float
    vx: float = 0.0
    vy: float = 0.0


@dataclass(frozen=True, eq=False)
class FrameState:
    """Every pedestrian in the world at one output frame.

    Attributes:
        frame: output frame index (0, 1, ...).
        time: simulation time in seconds.
        ids: ``int64[n]`` person ids, stable over a person's life in the scene.
        position: ``float64[n, 2]`` meters.
        velocity: ``float64[n, 2]`` m/s.
        heading: ``float64[n]`` radians (body orientation; for standing people, where they face).
        radius: ``float64[n]`` body radius in meters (shoulder half-width).
        height: ``float64[n]`` body height in meters.
        group: ``int64[n]`` social group id at this frame, ``-1`` for a person alone.
            Ids are unique over the whole run (a group that dissolves never comes back
            under the same id).
        robot: the robot's pose, or None when the scenario has no robot.
    """

    frame: int
    time: float
    ids: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    radius: np.ndarray
    height: np.ndarray
    group: np.ndarray
    robot: RobotPose | None = None

    def __post_init__(self) -> None:
        n = int(np.asarray(self.ids).shape[0])
        shapes = {
            "position": (n, 2),
            "velocity": (n, 2),
            "heading": (n,),
            "radius": (n,),
            "height": (n,),
            "group": (n,),
        }
        for name, shape in shapes.items():
            got = np.asarray(getattr(self, name)).shape
            if got != shape:
                raise ValueError(f"FrameState.{name}: expected shape {shape}, got {got}")

    @property
    def n(self) -> int:
        return int(self.ids.shape[0])
