"""Cameras: people on the ground plane projected to image boxes.

Each person is an upright body standing on the ground: a vertical cylinder of radius
``r`` (shoulder half-width) and height ``h`` at ground position ``(x, y)``. A camera turns
the bodies of a :class:`~simcrowd.state.FrameState` into axis-aligned image boxes, one
per person, with a depth for the occlusion order (:mod:`simcrowd.sensors.visibility`).
Everything here is a pure, vectorized function of arrays; nothing is clipped yet.

Three models:

* :class:`PanoramaCamera`: a 360-degree cylindrical panorama like JRDB's stitched image
  (3760 x 480 px by default, forward direction at x = 1880). With the focal length
  ``f = W / (2 pi)`` pixels per radian (square pixels on the cylinder), a point at
  azimuth ``phi`` (counter-clockwise from the camera's forward axis, wrapped to
  ``(-pi, pi]``), horizontal range ``rho`` and height ``Z`` above the ground maps to::

      x = cx - f * phi                       (left of forward -> smaller x)
      y = cy - f * (Z - h_cam) / rho          (cylinder of radius f around the camera)

  A body at range ``rho`` spans ``x = xc -+ f * asin(r / rho)`` and
  ``y = cy - f * (h - h_cam) / rho`` (head) to ``cy + f * h_cam / rho`` (feet). Boxes
  across the seam follow the JRDB label files: ``x1`` lies in ``[0, W)`` and ``x2`` may
  exceed ``W`` (the box continues at the left edge). Depth is ``rho``.
* :class:`PinholeCamera`: intrinsics ``fx, fy, cx, cy`` and a pose (position, yaw,
  downward pitch). A body is the camera-facing rectangle of width ``2 r`` and height ``h``
  through its axis; the box bounds its four projected corners. Depth is the distance along
  the optical axis. Bodies with a corner closer than ``near`` are invalid.
* :class:`OverheadCamera`: a fixed camera given by a ground-plane homography (ETH/UCY
  style). A homography knows only the ground plane, so a person is seen as their
  footprint disc of radius ``r`` (16 boundary points projected); no occlusion order.

Cameras are mounted on the robot (``mount="robot"``: they move and turn with
``state.robot``) or fixed in the world (``mount="world"`` with a ``pose``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..state import FrameState, RobotPose

__all__ = [
    "Projection",
    "PanoramaCamera",
    "PinholeCamera",
    "OverheadCamera",
    "Camera",
    "wrap_angle",
]

MOUNTS = ("robot", "world")


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to ``(-pi, pi]`` (radians, any shape)."""
    a = np.asarray(a, np.float64)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


@dataclass(frozen=True, eq=False)
class Projection:
    """People projected into one camera image at one frame.

    Attributes:
        boxes: ``float64[n, 4]`` xyxy pixels, not clipped to the image. On a panorama
            ``x1`` is in ``[0, W)`` and ``x2`` may exceed ``W`` (a box across the seam).
        depth: ``float64[n]`` meters, the occlusion order (smaller = nearer); NaN for a
            camera without occlusion order.
        range: ``float64[n]`` meters, ground distance from the camera to the person.
        valid: ``bool[n]``, whether the person projects to a box at all (in front of the
            camera, outside the body, a finite box).
    """

    boxes: np.ndarray
    depth: np.ndarray
    range: np.ndarray
    valid: np.ndarray


def _camera_pose(mount: str, pose: RobotPose | None, robot: RobotPose | None, who: str) -> tuple[float, float, float]:
    if mount == "robot":
        if robot is None:
            if pose is None:
                raise ValueError(f"{who}: mounted on the robot but the frame has no robot and no fallback pose is set")
            return pose.x, pose.y, pose.yaw
        return robot.x, robot.y, robot.yaw
    if pose is None:
        raise ValueError(f"{who}: mount='world' needs a pose")
    return pose.x, pose.y, pose.yaw


def _check_mount(mount: str, who: str) -> None:
    if mount not in MOUNTS:
        raise ValueError(f"{who}.mount: expected one of {MOUNTS}, got {mount!r}")


@dataclass(frozen=True)
class PanoramaCamera:
    """A 360-degree cylindrical panorama (JRDB's stitched image), see the module docstring.

    Args:
        width, height: image size in pixels (default 3760 x 480, JRDB).
        mount_height: camera height above the ground in meters (default 1.1).
        cx: column of the forward direction in pixels (default ``width / 2`` = 1880).
        cy: row of the horizon in pixels (default ``height / 2``).
        min_range: people nearer than this (meters) are invalid (the camera is inside
            or touching them).
        mount: ``"robot"`` (moves with ``state.robot``; ``pose`` is the fallback for frames
            without a robot) or ``"world"`` (fixed at ``pose``).
        pose: the camera's ground position and yaw when fixed or without a robot.
    """

    width: int = 3760
    height: int = 480
    mount_height: float = 1.1
    cx: float | None = None
    cy: float | None = None
    min_range: float = 0.3
    mount: str = "robot"
    pose: RobotPose | None = None
    wrap: bool = field(default=True, init=False)
    occludes: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        _check_mount(self.mount, "PanoramaCamera")
        if not (self.width > 0 and self.height > 0):
            raise ValueError(f"PanoramaCamera: width and height must be positive, got {self.width}x{self.height}")
        if not self.mount_height >= 0:
            raise ValueError(f"PanoramaCamera.mount_height: expected >= 0 meters, got {self.mount_height}")
        if not self.min_range > 0:
            raise ValueError(f"PanoramaCamera.min_range: expected > 0 meters, got {self.min_range}")

    @property
    def image_size(self) -> tuple[int, int]:
        return (int(self.width), int(self.height))

    @property
    def focal(self) -> float:
        """Pixels per radian, ``W / (2 pi)``."""
        return self.width / (2 * math.pi)

    def pose_of(self, robot: RobotPose | None) -> tuple[float, float, float]:
        """The camera's ground pose ``(x, y, yaw)`` (m, m, rad) at a frame with ``robot``."""
        return _camera_pose(self.mount, self.pose, robot, "PanoramaCamera")

    def project(self, position: np.ndarray, radius: np.ndarray, height: np.ndarray, robot: RobotPose | None = None) -> Projection:
        """Project bodies at ``position`` (``float[n, 2]`` m) with ``radius``, ``height`` (``float[n]`` m)."""
        return self.project_rows(position, radius, height, *self.pose_of(robot))

    def project_rows(self, position, radius, height, px, py, yaw) -> Projection:
        """As :meth:`project`, with the camera pose per body (``px, py, yaw``: ``float[n]`` or scalars)."""
        position = np.asarray(position, np.float64).reshape(-1, 2)
        radius = np.asarray(radius, np.float64)
        height = np.asarray(height, np.float64)
        f = self.focal
        cx = self.width / 2 if self.cx is None else float(self.cx)
        cy = self.height / 2 if self.cy is None else float(self.cy)
        dx = position[:, 0] - px
        dy = position[:, 1] - py
        rho = np.hypot(dx, dy)
        valid = rho > np.maximum(radius, self.min_range)
        safe = np.where(valid, rho, 1.0)
        phi = wrap_angle(np.arctan2(dy, dx) - yaw)
        xc = cx - f * phi
        half = f * np.arcsin(np.clip(radius / safe, 0.0, 1.0))
        x1 = np.mod(xc - half, self.width)
        boxes = np.stack(
            [x1, cy - f * (height - self.mount_height) / safe, x1 + 2 * half, cy + f * self.mount_height / safe],
            axis=1,
        )
        return Projection(boxes=boxes, depth=rho, range=rho, valid=valid)

    def project_state(self, state: FrameState) -> Projection:
        return self.project(state.position, state.radius, state.height, state.robot)


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera with intrinsics and a pose, see the module docstring.

    Args:
        width, height: image size in pixels.
        fx, fy: focal lengths in pixels; cx, cy: principal point in pixels
            (default: the image centre).
        mount_height: camera height above the ground in meters.
        pitch: downward tilt of the optical axis in radians (0 = horizontal).
        yaw_offset: the camera's yaw relative to the robot's (or the pose's) heading, radians.
        near: minimum depth along the optical axis in meters.
        mount, pose: as for :class:`PanoramaCamera`.
    """

    width: int = 1280
    height: int = 720
    fx: float = 900.0
    fy: float = 900.0
    cx: float | None = None
    cy: float | None = None
    mount_height: float = 1.1
    pitch: float = 0.0
    yaw_offset: float = 0.0
    near: float = 0.2
    mount: str = "robot"
    pose: RobotPose | None = None
    wrap: bool = field(default=False, init=False)
    occludes: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        _check_mount(self.mount, "PinholeCamera")
        if not (self.width > 0 and self.height > 0 and self.fx > 0 and self.fy > 0):
            raise ValueError("PinholeCamera: width, height, fx and fy must be positive")
        if not self.near > 0:
            raise ValueError(f"PinholeCamera.near: expected > 0 meters, got {self.near}")

    @property
    def image_size(self) -> tuple[int, int]:
        return (int(self.width), int(self.height))

    def pose_of(self, robot: RobotPose | None) -> tuple[float, float, float]:
        """The camera's ground pose ``(x, y, yaw)`` (m, m, rad) at a frame with ``robot`` (before ``yaw_offset``)."""
        return _camera_pose(self.mount, self.pose, robot, "PinholeCamera")

    def project(self, position: np.ndarray, radius: np.ndarray, height: np.ndarray, robot: RobotPose | None = None) -> Projection:
        """Project bodies at ``position`` (``float[n, 2]`` m) with ``radius``, ``height`` (``float[n]`` m)."""
        return self.project_rows(position, radius, height, *self.pose_of(robot))

    def project_rows(self, position, radius, height, px, py, yaw) -> Projection:
        """As :meth:`project`, with the camera pose per body (``px, py, yaw``: ``float[n]`` or scalars)."""
        yaw = np.asarray(yaw, np.float64) + self.yaw_offset
        position = np.asarray(position, np.float64).reshape(-1, 2)
        radius = np.asarray(radius, np.float64)
        height = np.asarray(height, np.float64)
        cx = self.width / 2 if self.cx is None else float(self.cx)
        cy = self.height / 2 if self.cy is None else float(self.cy)
        dx = position[:, 0] - px
        dy = position[:, 1] - py
        rho = np.hypot(dx, dy)
        safe = np.where(rho > 0, rho, 1.0)
        # Lateral unit vector (perpendicular to the viewing ray on the ground).
        ux, uy = -dy / safe, dx / safe
        side = np.array([-1.0, 1.0, -1.0, 1.0])
        up = np.array([0.0, 0.0, 1.0, 1.0])
        X = dx[:, None] + side * (radius[:, None] * ux[:, None])  # [n, 4] world offsets
        Y = dy[:, None] + side * (radius[:, None] * uy[:, None])
        Z = up * height[:, None] - self.mount_height
        # World -> camera: forward axis (cos yaw, sin yaw) tilted down by pitch.
        c = np.broadcast_to(np.cos(yaw), rho.shape)[:, None]
        s = np.broadcast_to(np.sin(yaw), rho.shape)[:, None]
        fwd = X * c + Y * s
        left = -X * s + Y * c
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        zc = fwd * cp - Z * sp  # depth along the optical axis
        yc = -(fwd * sp + Z * cp)  # image down
        xc = -left  # image right
        valid = (rho > radius) & np.all(zc > self.near, axis=1)
        zs = np.where(zc > self.near, zc, self.near)
        u = cx + self.fx * xc / zs
        v = cy + self.fy * yc / zs
        boxes = np.stack([u.min(axis=1), v.min(axis=1), u.max(axis=1), v.max(axis=1)], axis=1)
        depth = (dx * c[:, 0] + dy * s[:, 0]) * cp - (0.5 * height - self.mount_height) * sp
        return Projection(boxes=boxes, depth=depth, range=rho, valid=valid)

    def project_state(self, state: FrameState) -> Projection:
        return self.project(state.position, state.radius, state.height, state.robot)


@dataclass(frozen=True, eq=False)
class OverheadCamera:
    """A fixed camera given by a ground-plane homography (ETH/UCY-like).

    Args:
        homography: ``float64[3, 3]`` mapping world ``[x, y, 1]`` (meters) to image
            ``[col, row, 1]`` (pixels), up to scale.
        width, height: image size in pixels.
        samples: points on each footprint circle that are projected.
    """

    homography: np.ndarray
    width: int = 720
    height: int = 576
    samples: int = 16
    wrap: bool = field(default=False, init=False)
    occludes: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        H = np.asarray(self.homography, np.float64)
        if H.shape != (3, 3) or not np.all(np.isfinite(H)):
            raise ValueError(f"OverheadCamera.homography: expected a finite 3x3 matrix, got shape {H.shape}")
        if abs(np.linalg.det(H)) < 1e-12:
            raise ValueError("OverheadCamera.homography: singular matrix")
        if self.samples < 4:
            raise ValueError(f"OverheadCamera.samples: expected >= 4, got {self.samples}")
        object.__setattr__(self, "homography", H)

    @classmethod
    def from_image_to_world(cls, H_image_to_world: np.ndarray, width: int, height: int, order: str = "colrow") -> "OverheadCamera":
        """Build from an image -> world homography as ETH/UCY ship it.

        ``order="rowcol"`` for matrices acting on ``[row, col, 1]`` (UCY's ``H.txt``),
        ``"colrow"`` for ``[col, row, 1]``.
        """
        Hinv = np.linalg.inv(np.asarray(H_image_to_world, np.float64))
        if order == "rowcol":
            Hinv = Hinv[[1, 0, 2]]
        elif order != "colrow":
            raise ValueError(f"order: expected 'colrow' or 'rowcol', got {order!r}")
        return cls(homography=Hinv, width=width, height=height)

    @property
    def image_size(self) -> tuple[int, int]:
        return (int(self.width), int(self.height))

    def to_image(self, points: np.ndarray) -> np.ndarray:
        """World points ``float[..., 2]`` (m) to image ``float[..., 2]`` (col, row px); NaN behind the horizon."""
        p = np.asarray(points, np.float64)
        hom = p @ self.homography[:, :2].T + self.homography[:, 2]
        w = hom[..., 2:3]
        with np.errstate(divide="ignore", invalid="ignore"):
            out = hom[..., :2] / w
        return np.where(w > 0, out, np.nan)

    def pose_of(self, robot: RobotPose | None) -> tuple[float, float, float]:
        """A fixed camera: the pose is irrelevant (zeros)."""
        return (0.0, 0.0, 0.0)

    def project(self, position: np.ndarray, radius: np.ndarray, height: np.ndarray, robot: RobotPose | None = None) -> Projection:
        """Project footprints at ``position`` (``float[n, 2]`` m) of ``radius`` (``float[n]`` m)."""
        return self.project_rows(position, radius, height, 0.0, 0.0, 0.0)

    def project_rows(self, position, radius, height, px=0.0, py=0.0, yaw=0.0) -> Projection:
        """As :meth:`project` (the pose arguments are ignored: the camera is fixed)."""
        position = np.asarray(position, np.float64).reshape(-1, 2)
        radius = np.asarray(radius, np.float64)
        a = np.linspace(0, 2 * np.pi, self.samples, endpoint=False)
        ring = np.stack([np.cos(a), np.sin(a)], axis=1)  # [s, 2]
        pts = position[:, None, :] + radius[:, None, None] * ring[None]
        uv = self.to_image(pts)  # [n, s, 2]
        valid = np.all(np.isfinite(uv), axis=(1, 2))
        uv = np.where(np.isfinite(uv), uv, 0.0)
        boxes = np.concatenate([uv.min(axis=1), uv.max(axis=1)], axis=1)
        n = position.shape[0]
        return Projection(boxes=boxes, depth=np.full(n, np.nan), range=np.zeros(n), valid=valid)

    def project_state(self, state: FrameState) -> Projection:
        return self.project(state.position, state.radius, state.height, state.robot)


Camera = PanoramaCamera | PinholeCamera | OverheadCamera
