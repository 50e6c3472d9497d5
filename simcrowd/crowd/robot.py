"""The robot: a kinematic disc in the world, driven along its path or from outside.

:class:`PathFollower` is the scripted controller alone (a pure function of the robot's
position and the step, plus which path point it heads for): it turns a scenario's
``robot.path`` into velocity commands. :class:`Robot` is the robot in a
:class:`~simcrowd.crowd.world.World`: each step, :meth:`Robot.control` applies the follower's
command, until :meth:`Robot.set_velocity` hands control to an outside driver (a navigation
policy) for good.

Units: meters, seconds, radians (yaw counter-clockwise from +x).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from ..scenario import RobotSpec
from .state import RobotPose
from .world import World

__all__ = ["VelocityCommand", "PathFollower", "Robot"]


class VelocityCommand(NamedTuple):
    """A velocity for the robot: ``vx``, ``vy`` m/s, and ``yaw`` rad (None: keep the heading)."""

    vx: float
    vy: float
    yaw: float | None


class PathFollower:
    """Drive along ``path`` (points in meters) at ``speed`` m/s, point by point.

    Starts heading for ``path[1]`` (the robot stands on ``path[0]``). A point counts as
    reached within one step's travel (at least 0.05 m); then the follower heads for the
    next, for ``path[0]`` again after the last when ``loop``, or stops there.

    Attributes:
        leg: index of the path point the robot heads for.
    """

    def __init__(self, path: Sequence[tuple[float, float]], speed: float, loop: bool = False):
        if len(path) < 2:
            raise ValueError(f"PathFollower: a path needs at least 2 points, got {len(path)}")
        self.path = tuple(tuple(p) for p in path)
        self.speed = float(speed)
        self.loop = bool(loop)
        self.leg = 1

    def command(self, x: float, y: float, dt: float) -> VelocityCommand:
        """The velocity for the next step of ``dt`` s from position ``(x, y)`` m.

        At most ``speed``, and no farther than the point it heads for; facing the direction of
        travel (the heading is kept when already on the point). Advances :attr:`leg` when the
        point is reached.
        """
        tx, ty = self.path[self.leg]
        dx, dy = tx - x, ty - y
        dist = math.hypot(dx, dy)
        if dist < max(self.speed * dt, 0.05):
            if self.leg + 1 < len(self.path):
                self.leg += 1
            elif self.loop:
                self.leg = 0
            else:
                return VelocityCommand(0.0, 0.0, None)
            tx, ty = self.path[self.leg]
            dx, dy = tx - x, ty - y
            dist = math.hypot(dx, dy)
        speed = min(self.speed, dist / dt)
        return VelocityCommand(
            speed * dx / max(dist, 1e-9),
            speed * dy / max(dist, 1e-9),
            math.atan2(dy, dx) if dist > 1e-6 else None,
        )


class Robot:
    """The robot of a scenario, placed in ``world`` on the first point of its path, facing the second.

    Args:
        spec: the scenario's robot (path, speed, radius, loop).
        world: the physics world; the robot is added to it.
    """

    def __init__(self, spec: RobotSpec, world: World):
        self.spec = spec
        self.world = world
        (x0, y0), (x1, y1) = spec.path[0], spec.path[1]
        world.add_robot(x0, y0, spec.radius, math.atan2(y1 - y0, x1 - x0))
        self.follower = PathFollower(spec.path, spec.speed, spec.loop)
        self.external = False

    @property
    def radius(self) -> float:
        """Radius of the robot's disc, meters."""
        return self.world.robot_radius

    def pose(self) -> RobotPose:
        """The robot's pose and velocity now."""
        return self.world.robot_pose()

    def set_velocity(self, vx: float, vy: float, yaw: float | None = None) -> None:
        """Drive the robot from outside (m/s, rad; ``yaw`` None keeps the heading). The velocity
        holds for the following steps; the scripted path is abandoned from now on."""
        self.external = True
        self.world.set_robot(vx=vx, vy=vy, yaw=yaw)

    def control(self, dt: float) -> None:
        """Before a step of ``dt`` s: apply the path follower's command (nothing once driven
        from outside)."""
        if self.external:
            return
        pose = self.world.robot_pose()
        cmd = self.follower.command(pose.x, pose.y, dt)
        self.world.set_robot(vx=cmd.vx, vy=cmd.vy, yaw=cmd.yaw)
