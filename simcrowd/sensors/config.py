"""Sensor configuration records: camera, visibility, detector and tracker noise.

The bottom of the sensor stack: frozen, validated records and their parsing from a plain
mapping (a scenario's ``sensor:`` section), importing nothing of the pipeline, so that a
scenario can hold a parsed :class:`SensorConfig` without loading the camera models or the
noise model. What the fields mean is documented here; what the models do with them in
:mod:`.cameras`, :mod:`.visibility`, :mod:`.noise` and :mod:`.pipeline`::

    sensor:
      camera: {type: panorama, mount_height: 1.1}    # or pinhole / overhead
      visibility: {max_range: 20}
      noise: jrdb-like                                # or {preset: harsh, detector: {miss_base: 0.1}}

Every check is declared with :mod:`groupdet.params` (``Validated`` records with
``constraints``); an invalid value raises :class:`groupdet.errors.ConfigError` with the
dotted key path (``sensor.noise.detector.miss_bse``) and what was expected (a "did you
mean" hint for a misspelt key). Lengths are meters, angles radians, image sizes pixels. The noise records live in
:mod:`.noise_config` (re-exported here).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

import numpy as np

from groupdet.errors import ConfigError, did_you_mean
from groupdet.params import Interval, Options, Satisfies, Validated, check_keys

from ..crowd.state import RobotPose
from .noise_config import (
    PRESETS,
    DetectorNoise,
    NoiseConfig,
    TrackerNoise,
    noise_from_dict,
    preset,
)

__all__ = [
    "MOUNTS",
    "PanoramaCamera",
    "PinholeCamera",
    "OverheadCamera",
    "Camera",
    "CAMERA_TYPES",
    "VisibilityConfig",
    "DetectorNoise",
    "TrackerNoise",
    "NoiseConfig",
    "PRESETS",
    "preset",
    "noise_from_dict",
    "SensorConfig",
    "sensor_config_from_dict",
]

MOUNTS = ("robot", "world")

_NUMBER = Interval(float, None, None)
_POSE = Satisfies(
    lambda v: isinstance(v, RobotPose), "a pose [x, y, yaw] (meters, meters, radians)"
)


def _is_matrix3(value: Any) -> bool:
    m = np.asarray(value, np.float64)
    return m.shape == (3, 3) and bool(np.all(np.isfinite(m)))


# ----------------------------------------------------------------------------- cameras


@dataclass(frozen=True)
class PanoramaCamera(Validated):
    """A 360-degree cylindrical panorama (JRDB's stitched image); the projection is in
    :mod:`simcrowd.sensors.cameras`.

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

    constraints: ClassVar = {
        "width": [Interval(int, 1, None)],
        "height": [Interval(int, 1, None)],
        "mount_height": [Interval(float, 0, None, finite=True)],
        "cx": [_NUMBER, None],
        "cy": [_NUMBER, None],
        "min_range": [Interval(float, 0, None, closed="neither", finite=True)],
        "mount": [Options(*MOUNTS)],
        "pose": [_POSE, None],
    }

    @property
    def image_size(self) -> tuple[int, int]:
        return (int(self.width), int(self.height))

    @property
    def focal(self) -> float:
        """Pixels per radian, ``W / (2 pi)``."""
        return self.width / (2 * math.pi)

    @property
    def principal_point(self) -> tuple[float, float]:
        """``(cx, cy)`` pixels: as given, else the image's centre."""
        cx = self.width / 2 if self.cx is None else float(self.cx)
        cy = self.height / 2 if self.cy is None else float(self.cy)
        return cx, cy


@dataclass(frozen=True)
class PinholeCamera(Validated):
    """A pinhole camera with intrinsics and a pose (projection: :mod:`simcrowd.sensors.cameras`).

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

    constraints: ClassVar = {
        "width": [Interval(int, 1, None)],
        "height": [Interval(int, 1, None)],
        "fx": [Interval(float, 0, None, closed="neither", finite=True)],
        "fy": [Interval(float, 0, None, closed="neither", finite=True)],
        "cx": [_NUMBER, None],
        "cy": [_NUMBER, None],
        "mount_height": [_NUMBER],
        "pitch": [_NUMBER],
        "yaw_offset": [_NUMBER],
        "near": [Interval(float, 0, None, closed="neither", finite=True)],
        "mount": [Options(*MOUNTS)],
        "pose": [_POSE, None],
    }

    @property
    def image_size(self) -> tuple[int, int]:
        return (int(self.width), int(self.height))

    @property
    def principal_point(self) -> tuple[float, float]:
        """``(cx, cy)`` pixels: as given, else the image's centre."""
        cx = self.width / 2 if self.cx is None else float(self.cx)
        cy = self.height / 2 if self.cy is None else float(self.cy)
        return cx, cy


@dataclass(frozen=True, eq=False)
class OverheadCamera(Validated):
    """A fixed camera given by a ground-plane homography (ETH/UCY-like).

    Args:
        homography: ``float64[3, 3]`` mapping world ``[x, y, 1]`` (meters) to image
            ``[col, row, 1]`` (pixels), up to scale; not singular.
        width, height: image size in pixels.
        samples: points on each footprint circle that are projected.
    """

    homography: np.ndarray
    width: int = 720
    height: int = 576
    samples: int = 16
    wrap: bool = field(default=False, init=False)
    occludes: bool = field(default=False, init=False)

    constraints: ClassVar = {
        "homography": [
            Satisfies(_is_matrix3, "a finite 3 x 3 matrix of numbers [[..], [..], [..]]")
        ],
        "width": [Interval(int, 1, None)],
        "height": [Interval(int, 1, None)],
        "samples": [Interval(int, 4, None)],
    }

    def check(self) -> None:
        super().check()
        object.__setattr__(self, "homography", np.asarray(self.homography, np.float64))
        if abs(np.linalg.det(self.homography)) < 1e-12:
            raise ConfigError("OverheadCamera.homography", "singular matrix")

    @classmethod
    def from_image_to_world(
        cls, H_image_to_world: np.ndarray, width: int, height: int, order: str = "colrow"
    ) -> OverheadCamera:
        """Build from an image -> world homography as ETH/UCY ship it.

        ``order="rowcol"`` for matrices acting on ``[row, col, 1]`` (UCY's ``H.txt``),
        ``"colrow"`` for ``[col, row, 1]``.
        """
        Hinv = np.linalg.inv(np.asarray(H_image_to_world, np.float64))
        if order == "rowcol":
            Hinv = Hinv[[1, 0, 2]]
        elif order != "colrow":
            raise ConfigError("order", f"expected 'colrow' or 'rowcol', got {order!r}")
        return cls(homography=Hinv, width=width, height=height)

    @property
    def image_size(self) -> tuple[int, int]:
        return (int(self.width), int(self.height))


Camera = PanoramaCamera | PinholeCamera | OverheadCamera

CAMERA_TYPES: dict[str, type] = {
    "panorama": PanoramaCamera,
    "pinhole": PinholeCamera,
    "overhead": OverheadCamera,
}


# ----------------------------------------------------------------------------- visibility


@dataclass(frozen=True)
class VisibilityConfig(Validated):
    """Which people a camera reports and how their occlusion is tagged
    (model: :mod:`simcrowd.sensors.visibility`).

    Attributes:
        max_range: meters; farther people are dropped (JRDB annotates to about 25 m).
        min_box_height: pixels; shorter boxes are dropped.
        min_in_image: fraction of the box inside the image below which a person is dropped.
        fully_visible, mostly_visible, severely_occluded: lower bounds of the visible
            fraction for the first three tags (decreasing); below the last: Fully_occluded.
        grid: lattice size per box side for the occlusion estimate (``grid**2`` points).
    """

    max_range: float = 25.0
    min_box_height: float = 10.0
    min_in_image: float = 0.25
    fully_visible: float = 0.9
    mostly_visible: float = 0.5
    severely_occluded: float = 0.1
    grid: int = 8

    constraints: ClassVar = {
        "max_range": [Interval(float, 0, None, closed="neither")],
        "min_box_height": [Interval(float, 0, None)],
        "min_in_image": [Interval(float, 0, 1, closed="right")],
        "fully_visible": [Interval(float, 0, 1, closed="right")],
        "mostly_visible": [Interval(float, 0, 1, closed="right")],
        "severely_occluded": [Interval(float, 0, 1, closed="right")],
        "grid": [Interval(int, 2, 32)],
    }

    def check(self) -> None:
        super().check()
        if not self.fully_visible > self.mostly_visible > self.severely_occluded:
            raise ConfigError(
                "VisibilityConfig.fully_visible",
                "expected fully_visible > mostly_visible > severely_occluded (fractions), got "
                f"{self.fully_visible}, {self.mostly_visible}, {self.severely_occluded}",
            )


# ----------------------------------------------------------------------------- sensor


@dataclass(frozen=True)
class SensorConfig:
    """A camera, its visibility thresholds and its detector/tracker noise."""

    camera: Camera = field(default_factory=PanoramaCamera)
    visibility: VisibilityConfig = field(default_factory=VisibilityConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)

    def with_noise(self, name: str | None) -> SensorConfig:
        """This sensor with the noise preset ``name`` (a command line's ``--noise``) in place
        of its own; the single-parameter overrides still apply. ``None``: unchanged.

        Raises:
            ConfigError: ``name`` is not a preset.
        """
        return self if name is None else replace(self, noise=self.noise.with_preset(name))

    def to_dict(self) -> dict[str, Any]:
        cam = {"type": next(k for k, v in CAMERA_TYPES.items() if isinstance(self.camera, v))}
        for f in fields(self.camera):
            if f.init:
                v = getattr(self.camera, f.name)
                if isinstance(v, RobotPose):
                    v = [v.x, v.y, v.yaw]
                elif isinstance(v, np.ndarray):
                    v = v.tolist()
                cam[f.name] = v
        return {
            "camera": cam,
            "visibility": {
                f.name: getattr(self.visibility, f.name) for f in fields(VisibilityConfig)
            },
            "noise": self.noise.to_dict(),
        }


def _pose(value: Any, where: str) -> Any:
    if isinstance(value, (list, tuple)):
        if len(value) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        ):
            return RobotPose(float(value[0]), float(value[1]), float(value[2]))
        raise ConfigError(where, f"expected [x, y, yaw] (meters, meters, radians), got {value!r}")
    return value


def _as_fields(cls: type, values: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``values`` as ``cls``'s field types: whole numbers given for float fields become
    floats, ``[x, y, yaw]`` lists poses, nested lists arrays; anything else is left for the
    record's own checks."""
    types = {f.name: str(f.type) for f in fields(cls) if f.init}
    out = {}
    for key, value in values.items():
        base = types[key].split("|")[0].strip()
        if base == "float" and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        elif base == "RobotPose":
            value = _pose(value, f"{where}.{key}")
        elif base == "np.ndarray" and isinstance(value, (list, tuple)):
            if not _is_matrix3_like(value):
                raise ConfigError(
                    f"{where}.{key}",
                    f"expected a 3 x 3 matrix of numbers [[..], [..], [..]], got {value!r}",
                )
            value = np.asarray(value, np.float64)
        out[key] = value
    return out


def _is_matrix3_like(value: Any) -> bool:
    def number(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    return len(value) == 3 and all(
        isinstance(row, (list, tuple)) and len(row) == 3 and all(number(v) for v in row)
        for row in value
    )


def _record(cls: type, values: Any, where: str, extra: tuple[str, ...] = ()) -> Any:
    """``cls`` built from the mapping ``values``; errors keyed ``<where>.<field>``."""
    if not isinstance(values, Mapping):
        raise ConfigError(where, f"expected a mapping, got {type(values).__name__}")
    check_keys(values, [*(f.name for f in fields(cls) if f.init), *extra], where)
    values = {k: v for k, v in values.items() if k not in extra}
    try:
        return cls(**_as_fields(cls, values, where))
    except ConfigError as exc:
        key = exc.key.split(".", 1)[1] if exc.key.startswith(cls.__name__ + ".") else exc.key
        raise ConfigError(key, exc.message, exc.unknown_key).within(where) from None


def _camera_from_dict(values: Any, where: str) -> Camera:
    if not isinstance(values, Mapping):
        raise ConfigError(where, f"expected a mapping, got {type(values).__name__}")
    kind = values.get("type", "panorama")
    if not isinstance(kind, str) or kind not in CAMERA_TYPES:
        raise ConfigError(
            f"{where}.type", f"unknown camera type {kind!r}; {did_you_mean(kind, CAMERA_TYPES)}"
        )
    if kind == "overhead" and "homography" not in values:
        check_keys(values, [*(f.name for f in fields(OverheadCamera) if f.init), "type"], where)
        raise ConfigError(
            f"{where}.homography", "required for an overhead camera (3x3 world -> image)"
        )
    return _record(CAMERA_TYPES[kind], values, where, extra=("type",))


def sensor_config_from_dict(
    values: Mapping[str, Any] | None, where: str = "sensor"
) -> SensorConfig:
    """Validate a scenario's ``sensor:`` mapping into a :class:`SensorConfig`.

    Args:
        values: ``{camera?: {type, ...}, visibility?: {...}, noise?: PRESET | {preset?,
            detector?, tracker?}}`` or None (all defaults: JRDB panorama, clean noise).
        where: the key path of ``values`` in error messages (``"sensor"`` in a scenario).

    Raises:
        ConfigError: its ``key`` the dotted path of the offending entry (``sensor.noise.
            detector.miss_bse``), its message what was expected (with a did-you-mean
            suggestion for a misspelt key).
    """
    values = {} if values is None else values
    if not isinstance(values, Mapping):
        raise ConfigError(where, f"expected a mapping, got {type(values).__name__}")
    check_keys(values, ("camera", "visibility", "noise"), where)
    camera = _camera_from_dict(values.get("camera", {}), f"{where}.camera")
    vis = _record(VisibilityConfig, values.get("visibility", {}), f"{where}.visibility")
    noise_values = values.get("noise", None)
    if isinstance(noise_values, str):
        noise_values = {"preset": noise_values}
    noise = noise_from_dict(noise_values, where=f"{where}.noise")
    return SensorConfig(camera=camera, visibility=vis, noise=noise)
