"""The physical world: a pymunk space with pedestrians, walls and an optional robot.

The only module that imports pymunk. Pedestrians are dynamic discs (radius and mass per
person, no rotation: headings are kept by the simulation), walls and obstacle edges are
static segments, the robot is a kinematic disc driven by a pose/velocity setter. Steering
is computed elsewhere, vectorised (:mod:`simcrowd.crowd.forces`); the world takes everybody's new
velocity as one array, lets pymunk integrate and resolve contacts (so bodies do not
interpenetrate and nobody walks through a wall), and hands back all positions and
velocities as arrays. Both directions go through ``pymunk.batch`` in one call each: no
per-body Python loop in a step.

Units: meters, seconds, kilograms.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch as pb

from .state import RobotPose

__all__ = ["World"]

_PV = pb.BodyFields.POSITION | pb.BodyFields.VELOCITY


class World:
    """A pymunk space of pedestrians (in a stable index order), walls and a robot.

    Args:
        segments: wall and obstacle edges ``[((x0, y0), (x1, y1)), ...]`` in meters.
        wall_thickness: segment radius in meters.
        iterations: pymunk solver iterations (contact accuracy in dense crowds).

    Person ``k`` is row ``k`` of every array the world returns; :meth:`add` appends rows,
    :meth:`remove` deletes rows (later rows move up, order kept).
    """

    def __init__(self, segments, wall_thickness: float = 0.05, iterations: int = 12):
        self.space = pymunk.Space()
        self.space.iterations = iterations
        # Allowed penetration before the solver pushes back (pymunk's default 0.1 is in
        # pixels' scale; ours is meters) and how fast overlap is corrected.
        self.space.collision_slop = 0.005
        self.space.collision_bias = pow(1.0 - 0.3, 60.0)
        static = self.space.static_body
        for a, b in segments:
            seg = pymunk.Segment(static, tuple(a), tuple(b), wall_thickness)
            seg.friction = 0.0
            seg.elasticity = 0.0
            self.space.add(seg)
        self._bodies: list[pymunk.Body] = []
        self._robot: pymunk.Body | None = None
        self._robot_yaw = 0.0
        self._buf = pb.Buffer()
        self._slots = np.zeros(0, np.int64)
        self._robot_slot = -1
        self._n_batch = 0
        self._in_order = False
        # the velocities pymunk takes, one row per body in its order (kept while the bodies
        # stay: rows nobody writes stay 0), and the batch buffer that exports them
        self._vel = np.zeros((0, 2))
        self._vel_buf: pb.Buffer | None = None
        self._dirty = True

    # ------------------------------------------------------------------ people
    @property
    def n(self) -> int:
        """Number of pedestrians."""
        return len(self._bodies)

    def add(self, position: np.ndarray, radius: np.ndarray, mass: np.ndarray) -> None:
        """Append pedestrians: ``position`` ``float[k, 2]`` m, ``radius`` ``float[k]`` m, ``mass`` ``float[k]`` kg."""
        for (x, y), r, m in zip(
            np.asarray(position, float), np.asarray(radius, float), np.asarray(mass, float)
        ):
            body = pymunk.Body(float(m), float("inf"))
            body.position = (float(x), float(y))
            shape = pymunk.Circle(body, float(r))
            shape.friction = 0.0
            shape.elasticity = 0.0
            self.space.add(body, shape)
            self._bodies.append(body)
        self._dirty = True

    def remove(self, index) -> None:
        """Remove the pedestrians at rows ``index`` (``int[k]``)."""
        drop = set(int(i) for i in np.atleast_1d(index))
        for i in sorted(drop):
            body = self._bodies[i]
            self.space.remove(body, *body.shapes)
        self._bodies = [b for k, b in enumerate(self._bodies) if k not in drop]
        self._dirty = True

    def _sync_slots(self) -> None:
        """Map our rows to pymunk's body order (it changes when bodies are removed)."""
        self._buf.clear()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, self._buf)
        ids = np.frombuffer(self._buf.int_buf(), dtype=np.uintp).copy()
        self._n_batch = ids.shape[0]
        self._vel = np.zeros((self._n_batch, 2))
        self._vel_buf = pb.Buffer()
        self._vel_buf.set_float_buf(self._vel.reshape(-1))
        row_of = {int(b): k for k, b in enumerate(ids)}
        self._slots = np.array([row_of[b.id] for b in self._bodies], np.int64)
        self._robot_slot = row_of[self._robot.id] if self._robot is not None else -1
        # pymunk's first bodies are ours in our order (no robot): slices, no reordering
        self._in_order = self._robot is None and bool(
            (self._slots == np.arange(self._slots.shape[0])).all()
        )
        self._dirty = False

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions ``float64[n, 2]`` m and velocities ``float64[n, 2]`` m/s of all pedestrians."""
        if self._dirty:
            self._sync_slots()
        self._buf.clear()
        pb.get_space_bodies(self.space, _PV, self._buf)
        data = np.frombuffer(self._buf.float_buf(), dtype=np.float64).reshape(-1, 4)
        data = data[: self._slots.shape[0]] if self._in_order else data[self._slots]
        return data[:, 0:2].copy(), data[:, 2:4].copy()

    def step(self, velocity: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Give every pedestrian its new velocity (``float[n, 2]`` m/s), advance ``dt`` s.

        pymunk moves the bodies and resolves contacts with walls, each other and the robot.
        Returns the new positions and velocities like :meth:`state`.
        """
        if self._dirty:
            self._sync_slots()
        full = self._vel
        if self._in_order:
            full[: self._slots.shape[0]] = velocity
        else:
            full[self._slots] = velocity
        if self._robot is not None:
            full[self._robot_slot] = tuple(self._robot.velocity)
        pb.set_space_bodies(self.space, pb.BodyFields.VELOCITY, self._vel_buf)
        self.space.step(dt)
        return self.state()

    # ------------------------------------------------------------------ robot
    def add_robot(self, x: float, y: float, radius: float, yaw: float = 0.0) -> None:
        """Add the robot: a kinematic disc (moves as told, pushes people, is never pushed)."""
        if self._robot is not None:
            raise ValueError("the world already has a robot")
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        body.position = (float(x), float(y))
        shape = pymunk.Circle(body, float(radius))
        shape.friction = 0.0
        self.space.add(body, shape)
        self._robot = body
        self._robot_shape = shape
        self._robot_yaw = float(yaw)
        self._robot_radius = float(radius)
        self._dirty = True

    def set_robot_solid(self, solid: bool) -> None:
        """Whether the robot's disc collides with people (True, the default) or passes
        through them (a pymunk sensor shape: contacts are detected, never resolved)."""
        if self._robot is None:
            raise ValueError("the world has no robot (add_robot first)")
        self._robot_shape.sensor = not solid

    @property
    def has_robot(self) -> bool:
        return self._robot is not None

    @property
    def robot_radius(self) -> float:
        return self._robot_radius

    def set_robot(
        self,
        x: float | None = None,
        y: float | None = None,
        yaw: float | None = None,
        vx: float | None = None,
        vy: float | None = None,
    ) -> None:
        """Set any of the robot's pose (m, rad) and velocity (m/s); unset values are kept.

        A velocity moves the robot during the following steps; a position teleports it.
        """
        if self._robot is None:
            raise ValueError("the world has no robot (add_robot first)")
        if x is not None or y is not None:
            px, py = self._robot.position
            self._robot.position = (px if x is None else float(x), py if y is None else float(y))
        if vx is not None or vy is not None:
            cvx, cvy = self._robot.velocity
            self._robot.velocity = (
                cvx if vx is None else float(vx),
                cvy if vy is None else float(vy),
            )
        if yaw is not None:
            self._robot_yaw = float(yaw)
        self.space.reindex_shapes_for_body(self._robot)

    def robot_pose(self) -> RobotPose | None:
        """The robot's pose and velocity, or None without a robot."""
        if self._robot is None:
            return None
        (x, y), (vx, vy) = self._robot.position, self._robot.velocity
        return RobotPose(float(x), float(y), self._robot_yaw, float(vx), float(vy))
