"""Cameras: people on the ground plane projected to image boxes.

Each person is an upright body standing on the ground: a vertical cylinder of radius
``r`` (shoulder half-width) and height ``h`` at ground position ``(x, y)``. A camera turns
the bodies of a :class:`~simcrowd.crowd.state.FrameState` into axis-aligned image boxes, one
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

The camera records (fields, defaults, checks) are configuration and live in
:mod:`simcrowd.sensors.config`; this module holds the projections, one function per
question: :func:`camera_pose`, :func:`project`, :func:`project_rows`, :func:`to_image`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..crowd.state import FrameState, RobotPose
from .config import Camera, OverheadCamera, PanoramaCamera, PinholeCamera

__all__ = [
    "Projection",
    "wrap_angle",
    "camera_pose",
    "project",
    "project_rows",
    "project_state",
    "to_image",
]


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


def camera_pose(cam: Camera, robot: RobotPose | None) -> tuple[float, float, float]:
    """The camera's ground pose ``(x, y, yaw)`` (m, m, rad) at a frame with ``robot``
    (a pinhole camera's before its ``yaw_offset``; a fixed overhead camera: zeros).

    Raises:
        ValueError: a robot-mounted camera at a frame without a robot and without a
            fallback ``pose``, or a world-mounted camera without a ``pose``.
    """
    if isinstance(cam, OverheadCamera):
        return (0.0, 0.0, 0.0)
    who = type(cam).__name__
    if cam.mount == "robot":
        if robot is None:
            if cam.pose is None:
                raise ValueError(
                    f"{who}: mounted on the robot but the frame has no robot and no fallback pose is set"
                )
            return cam.pose.x, cam.pose.y, cam.pose.yaw
        return robot.x, robot.y, robot.yaw
    if cam.pose is None:
        raise ValueError(f"{who}: mount='world' needs a pose")
    return cam.pose.x, cam.pose.y, cam.pose.yaw


def project(
    cam: Camera,
    position: np.ndarray,
    radius: np.ndarray,
    height: np.ndarray,
    robot: RobotPose | None = None,
) -> Projection:
    """Project bodies at ``position`` (``float[n, 2]`` m) with ``radius``, ``height``
    (``float[n]`` m) into ``cam``'s image at a frame with ``robot``."""
    return project_rows(cam, position, radius, height, *camera_pose(cam, robot))


def project_state(cam: Camera, state: FrameState) -> Projection:
    """Project every person of ``state``."""
    return project(cam, state.position, state.radius, state.height, state.robot)


def project_rows(cam: Camera, position, radius, height, px=0.0, py=0.0, yaw=0.0) -> Projection:
    """As :func:`project`, with the camera pose per body (``px, py, yaw``: ``float[n]`` or
    scalars, meters and radians; ignored by the fixed overhead camera)."""
    if isinstance(cam, PanoramaCamera):
        return _panorama(cam, position, radius, height, px, py, yaw)
    if isinstance(cam, PinholeCamera):
        return _pinhole(cam, position, radius, height, px, py, yaw)
    if isinstance(cam, OverheadCamera):
        return _overhead(cam, position, radius)
    raise TypeError(f"project_rows: not a camera: {type(cam).__name__}")


def to_image(cam: OverheadCamera, points: np.ndarray) -> np.ndarray:
    """World points ``float[..., 2]`` (m) to image ``float[..., 2]`` (col, row px) through
    an overhead camera's homography; NaN behind the horizon."""
    p = np.asarray(points, np.float64)
    hom = p @ cam.homography[:, :2].T + cam.homography[:, 2]
    w = hom[..., 2:3]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = hom[..., :2] / w
    return np.where(w > 0, out, np.nan)


def _panorama(cam: PanoramaCamera, position, radius, height, px, py, yaw) -> Projection:
    position = np.asarray(position, np.float64).reshape(-1, 2)
    radius = np.asarray(radius, np.float64)
    height = np.asarray(height, np.float64)
    f = cam.focal
    cx, cy = cam.principal_point
    dx = position[:, 0] - px
    dy = position[:, 1] - py
    rho = np.hypot(dx, dy)
    valid = rho > np.maximum(radius, cam.min_range)
    safe = np.where(valid, rho, 1.0)
    phi = wrap_angle(np.arctan2(dy, dx) - yaw)
    xc = cx - f * phi
    half = f * np.arcsin(np.clip(radius / safe, 0.0, 1.0))
    x1 = np.mod(xc - half, cam.width)
    boxes = np.stack(
        [
            x1,
            cy - f * (height - cam.mount_height) / safe,
            x1 + 2 * half,
            cy + f * cam.mount_height / safe,
        ],
        axis=1,
    )
    return Projection(boxes=boxes, depth=rho, range=rho, valid=valid)


def _pinhole(cam: PinholeCamera, position, radius, height, px, py, yaw) -> Projection:
    yaw = np.asarray(yaw, np.float64) + cam.yaw_offset
    position = np.asarray(position, np.float64).reshape(-1, 2)
    radius = np.asarray(radius, np.float64)
    height = np.asarray(height, np.float64)
    cx, cy = cam.principal_point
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
    Z = up * height[:, None] - cam.mount_height
    # World -> camera: forward axis (cos yaw, sin yaw) tilted down by pitch.
    c = np.broadcast_to(np.cos(yaw), rho.shape)[:, None]
    s = np.broadcast_to(np.sin(yaw), rho.shape)[:, None]
    fwd = X * c + Y * s
    left = -X * s + Y * c
    cp, sp = math.cos(cam.pitch), math.sin(cam.pitch)
    zc = fwd * cp - Z * sp  # depth along the optical axis
    yc = -(fwd * sp + Z * cp)  # image down
    xc = -left  # image right
    valid = (rho > radius) & np.all(zc > cam.near, axis=1)
    zs = np.where(zc > cam.near, zc, cam.near)
    u = cx + cam.fx * xc / zs
    v = cy + cam.fy * yc / zs
    boxes = np.stack([u.min(axis=1), v.min(axis=1), u.max(axis=1), v.max(axis=1)], axis=1)
    depth = (dx * c[:, 0] + dy * s[:, 0]) * cp - (0.5 * height - cam.mount_height) * sp
    return Projection(boxes=boxes, depth=depth, range=rho, valid=valid)


def _overhead(cam: OverheadCamera, position, radius) -> Projection:
    position = np.asarray(position, np.float64).reshape(-1, 2)
    radius = np.asarray(radius, np.float64)
    a = np.linspace(0, 2 * np.pi, cam.samples, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)  # [s, 2]
    pts = position[:, None, :] + radius[:, None, None] * ring[None]
    uv = to_image(cam, pts)  # [n, s, 2]
    valid = np.all(np.isfinite(uv), axis=(1, 2))
    uv = np.where(np.isfinite(uv), uv, 0.0)
    boxes = np.concatenate([uv.min(axis=1), uv.max(axis=1)], axis=1)
    n = position.shape[0]
    return Projection(boxes=boxes, depth=np.full(n, np.nan), range=np.zeros(n), valid=valid)
