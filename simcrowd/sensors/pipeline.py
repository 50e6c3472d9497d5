"""The sensor pipeline: world states in, ground-truth boxes and noisy tracks out.

:func:`sense` runs a camera (:mod:`~simcrowd.sensors.cameras`), the visibility model
(:mod:`~simcrowd.sensors.visibility`), the detector and the tracker
(:mod:`~simcrowd.sensors.noise`) over a sequence of :class:`~simcrowd.state.FrameState` s
and returns a :class:`Recording`: two long tables (one row per box) that the writers
(:mod:`simcrowd.dataset`) and the window builder (:mod:`~simcrowd.sensors.windows`) use.

A sensor is configured by a :class:`SensorConfig`, built from a scenario's ``sensor:``
mapping with :func:`sensor_config_from_dict`::

    sensor:
      camera: {type: panorama, mount_height: 1.1}    # or pinhole / overhead
      visibility: {max_range: 20}
      noise: jrdb-like                                # or {preset: harsh, detector: {miss_base: 0.1}}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Iterable, Mapping

import numpy as np

from ..state import FrameState, RobotPose
from .cameras import Camera, OverheadCamera, PanoramaCamera, PinholeCamera
from .noise import (
    ConfigError,
    NoiseConfig,
    Tracker,
    detection_scores,
    jitter_boxes,
    miss_probability,
    noise_from_dict,
)
from .visibility import VisibilityConfig, visibility

__all__ = [
    "SensorConfig",
    "sensor_config_from_dict",
    "GroundTruthBoxes",
    "DetectionBoxes",
    "Recording",
    "sense",
    "sensor_rng",
]

CAMERA_TYPES = {"panorama": PanoramaCamera, "pinhole": PinholeCamera, "overhead": OverheadCamera}

#: Decimals kept for box coordinates (pixels) and scores, so in-process windows equal
#: the ones read back from the written files.
BOX_DECIMALS = 2
SCORE_DECIMALS = 4


@dataclass(frozen=True)
class SensorConfig:
    """A camera, its visibility thresholds and its detector/tracker noise."""

    camera: Camera = field(default_factory=PanoramaCamera)
    visibility: VisibilityConfig = field(default_factory=VisibilityConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)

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
            "visibility": {f.name: getattr(self.visibility, f.name) for f in fields(VisibilityConfig)},
            "noise": self.noise.to_dict(),
        }


def _pose(value: Any, where: str) -> RobotPose:
    if isinstance(value, RobotPose):
        return value
    if isinstance(value, (list, tuple)) and len(value) == 3 and all(isinstance(v, (int, float)) for v in value):
        return RobotPose(float(value[0]), float(value[1]), float(value[2]))
    raise ConfigError(f"{where}: expected [x, y, yaw] (meters, meters, radians), got {value!r}")


def _camera_from_dict(values: Mapping[str, Any], where: str) -> Camera:
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(values).__name__}")
    values = dict(values)
    kind = values.pop("type", "panorama")
    if kind not in CAMERA_TYPES:
        raise ConfigError(f"{where}.type: expected one of {sorted(CAMERA_TYPES)}, got {kind!r}")
    cls = CAMERA_TYPES[kind]
    allowed = {f.name for f in fields(cls) if f.init}
    for key in values:
        if key not in allowed:
            raise ConfigError(f"{where}.{key}: unknown key for a {kind} camera; expected one of {sorted(allowed)}")
    if "pose" in values and values["pose"] is not None:
        values["pose"] = _pose(values["pose"], f"{where}.pose")
    if kind == "overhead" and "homography" not in values:
        raise ConfigError(f"{where}.homography: required for an overhead camera (3x3 world -> image)")
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def sensor_config_from_dict(values: Mapping[str, Any] | None, noise: str | None = None, where: str = "sensor") -> SensorConfig:
    """Validate a scenario's ``sensor:`` mapping into a :class:`SensorConfig`.

    Args:
        values: ``{camera?: {type, ...}, visibility?: {...}, noise?: PRESET | {preset?,
            detector?, tracker?}}`` or None (all defaults: JRDB panorama, clean noise).
        noise: a preset name that replaces the mapping's preset (the command line's
            ``--noise``); the mapping's single-parameter overrides still apply.
        where: prefix of error messages (e.g. ``"campus.yaml: sensor"``).

    Raises:
        ConfigError: naming the key, what was expected and the value received.
    """
    values = {} if values is None else values
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(values).__name__}")
    unknown = set(values) - {"camera", "visibility", "noise"}
    if unknown:
        raise ConfigError(f"{where}.{sorted(unknown)[0]}: unknown key; expected camera, visibility or noise")
    camera = _camera_from_dict(values.get("camera", {}), f"{where}.camera")
    vis_values = values.get("visibility", {})
    if not isinstance(vis_values, Mapping):
        raise ConfigError(f"{where}.visibility: expected a mapping, got {type(vis_values).__name__}")
    allowed = {f.name for f in fields(VisibilityConfig)}
    for key in vis_values:
        if key not in allowed:
            raise ConfigError(f"{where}.visibility.{key}: unknown key; expected one of {sorted(allowed)}")
    try:
        vis = VisibilityConfig(**dict(vis_values))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}.visibility.{exc}") from None
    noise_values = values.get("noise", None)
    if isinstance(noise_values, str):
        noise_values = {"preset": noise_values}
    if noise is not None:
        noise_values = {**(noise_values or {}), "preset": noise}
    cfg = noise_from_dict(noise_values, where=f"{where}.noise")
    return SensorConfig(camera=camera, visibility=vis, noise=cfg)


def sensor_rng(seed: int) -> np.random.Generator:
    """The sensor's random stream for a scenario seed (independent of the world's stream)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), 0x5E4502]))


@dataclass(frozen=True, eq=False)
class GroundTruthBoxes:
    """Every reported person at every frame: one row per box (m rows, sorted by frame, person).

    Attributes:
        frame: ``int64[m]`` frame index.
        person_id: ``int64[m]`` the simulated person's id.
        boxes: ``float64[m, 4]`` xyxy pixels, clipped to the image (panorama: ``x1`` in
            ``[0, W)``, ``x2`` may exceed ``W`` across the seam).
        group: ``int64[m]`` social group id, -1 for a person alone.
        visible: ``float64[m]`` fraction of the in-image box not occluded.
        in_image: ``float64[m]`` fraction of the full box inside the image.
        occlusion: ``int8[m]`` index into :data:`~simcrowd.sensors.visibility.OCCLUSION_TAGS`.
        truncated: ``bool[m]``.
        range: ``float64[m]`` meters from the camera (0 for an overhead camera).
        speed: ``float64[m]`` m/s.
    """

    frame: np.ndarray
    person_id: np.ndarray
    boxes: np.ndarray
    group: np.ndarray
    visible: np.ndarray
    in_image: np.ndarray
    occlusion: np.ndarray
    truncated: np.ndarray
    range: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return int(self.frame.shape[0])


@dataclass(frozen=True, eq=False)
class DetectionBoxes:
    """The tracker's output: one row per reported box (m rows, sorted by frame).

    Attributes:
        frame: ``int64[m]`` frame index.
        track_id: ``int64[m]`` the tracker's id (>= 1).
        boxes: ``float64[m, 4]`` xyxy pixels (same conventions as the ground truth).
        score: ``float64[m]`` confidence in [0.01, 1].
        person_id: ``int64[m]`` the true person behind the box, -1 for a false positive.
    """

    frame: np.ndarray
    track_id: np.ndarray
    boxes: np.ndarray
    score: np.ndarray
    person_id: np.ndarray

    def __len__(self) -> int:
        return int(self.frame.shape[0])


@dataclass(frozen=True, eq=False)
class Recording:
    """A sensed sequence.

    Attributes:
        sequence: sequence name.
        frames: ``int64[F]`` every frame index of the sequence, increasing.
        fps: output frame rate (frames per second).
        image_size: ``(W, H)`` pixels.
        wrap: whether x wraps around at ``W``.
        gt: ground-truth boxes of the people the camera reports.
        detections: the noisy tracker output.
        config: the sensor configuration that made it.
    """

    sequence: str
    frames: np.ndarray
    fps: float
    image_size: tuple[int, int]
    wrap: bool
    gt: GroundTruthBoxes
    detections: DetectionBoxes
    config: SensorConfig


def _normalize_x(boxes: np.ndarray, width: float, wrap: bool, height: float) -> np.ndarray:
    """Panorama: move ``x1`` into ``[0, W)``; otherwise clip columns. Rows clipped always."""
    out = boxes.copy()
    if wrap:
        shift = np.floor(out[:, 0] / width) * width
        out[:, 0] -= shift
        out[:, 2] -= shift
    else:
        out[:, 0] = np.clip(out[:, 0], 0, width)
        out[:, 2] = np.clip(out[:, 2], 0, width)
    out[:, 1] = np.clip(out[:, 1], 0, height)
    out[:, 3] = np.clip(out[:, 3], 0, height)
    return out


class _Ghosts:
    """False-positive phantoms: static person-sized bodies that live a few frames."""

    def __init__(self) -> None:
        self.position = np.zeros((0, 2))
        self.radius = np.zeros(0)
        self.height = np.zeros(0)
        self.until = np.zeros(0, np.int64)
        self.key = np.zeros(0, np.int64)
        self.count = 0

    def spawn(self, frame: int, camera: Camera, robot: RobotPose | None, max_range: float, cfg, rng: np.random.Generator) -> None:
        k = int(rng.poisson(cfg.fp_rate)) if cfg.fp_rate > 0 else 0
        if k == 0:
            return
        u = rng.random((k, 2))
        if isinstance(camera, OverheadCamera):
            W, H = camera.image_size
            pix = np.stack([u[:, 0] * W, u[:, 1] * H, np.ones(k)], axis=1)
            world = pix @ np.linalg.inv(camera.homography).T
            pos = world[:, :2] / world[:, 2:3]
        else:
            pose = robot if (camera.mount == "robot" and robot is not None) else camera.pose
            if pose is None:
                raise ValueError("sensor: camera has neither a robot nor a pose to place false positives around")
            if isinstance(camera, PinholeCamera):
                half = math.atan2(camera.width / 2, camera.fx)
                az = pose.yaw + camera.yaw_offset + (2 * u[:, 0] - 1) * half
            else:
                az = pose.yaw + (2 * u[:, 0] - 1) * math.pi
            rho = 2.0 + u[:, 1] * max(max_range - 2.0, 0.5)
            pos = np.stack([pose.x + rho * np.cos(az), pose.y + rho * np.sin(az)], axis=1)
        size = rng.random((k, 3))
        life = rng.geometric(1.0 / cfg.fp_length, size=k)
        self.position = np.concatenate([self.position, pos])
        self.radius = np.concatenate([self.radius, 0.2 + 0.1 * size[:, 0]])
        self.height = np.concatenate([self.height, 1.5 + 0.4 * size[:, 1]])
        self.until = np.concatenate([self.until, frame + life - 1])
        self.key = np.concatenate([self.key, 2 * (self.count + np.arange(k)) + 1])
        self.count += k

    def expire(self, frame: int) -> None:
        live = self.until >= frame
        if not live.all():
            self.position, self.radius, self.height = self.position[live], self.radius[live], self.height[live]
            self.until, self.key = self.until[live], self.key[live]


def sense(states: Iterable[FrameState], config: SensorConfig, rng: np.random.Generator, sequence: str = "", fps: float | None = None) -> Recording:
    """Run the sensor over a sequence of world states.

    Args:
        states: the world's frames in increasing frame order.
        config: camera, visibility and noise.
        rng: the only source of randomness (see :func:`sensor_rng`).
        sequence: name recorded in the output.
        fps: output frame rate; default: from the states' times (15 if only one frame).

    Returns:
        A :class:`Recording` with the ground truth and the tracker output of every frame.
    """
    cam = config.camera
    vcfg = config.visibility
    det = config.noise.detector
    W, H = cam.image_size
    tracker = Tracker(config.noise.tracker)
    ghosts = _Ghosts()
    dense: dict[int, int] = {}
    gt_parts: list[tuple] = []
    det_parts: list[tuple] = []
    frames: list[int] = []
    times: list[float] = []
    for st in states:
        frames.append(int(st.frame))
        times.append(float(st.time))
        proj = cam.project_state(st)
        vis = visibility(proj, cam.image_size, cam.wrap, cam.occludes, vcfg)
        keep = np.flatnonzero(vis.keep)
        ids = np.asarray(st.ids, np.int64)[keep]
        order = np.argsort(ids, kind="stable")
        keep, ids = keep[order], ids[order]
        boxes = _normalize_x(np.round(vis.boxes[keep], BOX_DECIMALS), W, cam.wrap, H)
        vel = np.asarray(st.velocity, np.float64)[keep]
        gt_parts.append(
            (
                np.full(keep.size, st.frame, np.int64),
                ids,
                boxes,
                np.asarray(st.group, np.int64)[keep],
                vis.visible[keep],
                vis.in_image[keep],
                vis.occlusion[keep],
                vis.truncated[keep],
                np.asarray(proj.range)[keep],
                np.hypot(vel[:, 0], vel[:, 1]),
            )
        )
        # Detector: misses, then box noise and scores for the hits.
        p_miss = miss_probability(vis.visible[keep], vis.in_image[keep], np.asarray(proj.range)[keep], det)
        hit = rng.random(keep.size) >= p_miss
        true = boxes[hit]
        noisy = jitter_boxes(true, det, rng)
        score = detection_scores(noisy, true, vis.visible[keep][hit], det, rng)
        for pid in ids[hit].tolist():
            if pid not in dense:
                dense[pid] = len(dense)
        keys = np.fromiter((2 * dense[p] for p in ids[hit].tolist()), np.int64, count=int(hit.sum()))
        pids = ids[hit]
        # False positives: ghosts born this frame and still alive.
        ghosts.spawn(int(st.frame), cam, st.robot, vcfg.max_range, det, rng)
        ghosts.expire(int(st.frame))
        if ghosts.key.size:
            gp = cam.project(ghosts.position, ghosts.radius, ghosts.height, st.robot)
            gv = visibility(gp, cam.image_size, cam.wrap, False, vcfg)
            if cam.occludes:
                gv_keep = gv.keep & (np.asarray(gp.range) <= vcfg.max_range)
            else:
                gv_keep = gv.keep
            g = np.flatnonzero(gv_keep)
            gb = _normalize_x(np.round(gv.boxes[g], BOX_DECIMALS), W, cam.wrap, H)
            gnoisy = jitter_boxes(gb, det, rng)
            gscore = 0.05 + (det.fp_score_max - 0.05) * rng.random(g.size)
            noisy = np.concatenate([noisy, gnoisy])
            score = np.concatenate([score, gscore])
            keys = np.concatenate([keys, ghosts.key[g]])
            pids = np.concatenate([pids, np.full(g.size, -1, np.int64)])
        noisy = _normalize_x(np.round(noisy, BOX_DECIMALS), W, cam.wrap, H)
        ok = (noisy[:, 2] - noisy[:, 0] > 1.0) & (noisy[:, 3] - noisy[:, 1] > 1.0)
        noisy, score, keys, pids = noisy[ok], score[ok], keys[ok], pids[ok]
        report, track = tracker.step(int(st.frame), keys, noisy, rng)
        rep = np.flatnonzero(report)
        rep = rep[np.argsort(track[rep], kind="stable")]
        det_parts.append(
            (
                np.full(rep.size, st.frame, np.int64),
                track[rep],
                noisy[rep],
                np.round(score[rep], SCORE_DECIMALS),
                pids[rep],
            )
        )
    if not frames:
        raise ValueError("sense: no frames")
    if fps is None:
        fps = 15.0 if len(times) < 2 else round(1.0 / float(np.median(np.diff(times))), 6)

    def cat(parts: list[tuple], i: int, dtype, shape=()) -> np.ndarray:
        if not parts:
            return np.zeros((0, *shape), dtype)
        return np.concatenate([p[i] for p in parts]).astype(dtype, copy=False).reshape(-1, *shape)

    gt = GroundTruthBoxes(
        frame=cat(gt_parts, 0, np.int64),
        person_id=cat(gt_parts, 1, np.int64),
        boxes=cat(gt_parts, 2, np.float64, (4,)),
        group=cat(gt_parts, 3, np.int64),
        visible=cat(gt_parts, 4, np.float64),
        in_image=cat(gt_parts, 5, np.float64),
        occlusion=cat(gt_parts, 6, np.int8),
        truncated=cat(gt_parts, 7, bool),
        range=cat(gt_parts, 8, np.float64),
        speed=cat(gt_parts, 9, np.float64),
    )
    dets = DetectionBoxes(
        frame=cat(det_parts, 0, np.int64),
        track_id=cat(det_parts, 1, np.int64),
        boxes=cat(det_parts, 2, np.float64, (4,)),
        score=cat(det_parts, 3, np.float64),
        person_id=cat(det_parts, 4, np.int64),
    )
    return Recording(
        sequence=sequence,
        frames=np.asarray(frames, np.int64),
        fps=float(fps),
        image_size=(int(W), int(H)),
        wrap=bool(cam.wrap),
        gt=gt,
        detections=dets,
        config=config,
    )
