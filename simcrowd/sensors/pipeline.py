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
import re
from dataclasses import dataclass, field, fields
from typing import Any, Iterable, Mapping

import numpy as np

from ..state import FrameState, RobotPose
from .cameras import Camera, OverheadCamera, PanoramaCamera, PinholeCamera
from .noise import (
    ConfigError,
    NoiseConfig,
    detection_scores,
    jitter_boxes,
    miss_probability,
    noise_from_dict,
    track_rows,
    unknown_key_error,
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
    if (
        isinstance(value, (list, tuple))
        and len(value) == 3
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    ):
        return RobotPose(float(value[0]), float(value[1]), float(value[2]))
    raise ConfigError(where, f"expected [x, y, yaw] (meters, meters, radians), got {value!r}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_field(annotation: str, value: Any, where: str) -> Any:
    """Type-check one camera field (``annotation`` is the dataclass field's, as text)."""
    optional = annotation.replace(" ", "").endswith("|None")
    base = annotation.split("|")[0].strip()
    if value is None and optional:
        return None
    if base == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(where, f"expected an integer, got {value!r}")
    elif base == "float":
        if not _is_number(value):
            raise ConfigError(where, f"expected a finite number, got {value!r}")
        value = float(value)
    elif base == "str":
        if not isinstance(value, str):
            raise ConfigError(where, f"expected a string, got {value!r}")
    elif base == "RobotPose":
        value = _pose(value, where)
    elif base == "np.ndarray":
        ok = isinstance(value, (list, tuple, np.ndarray)) and len(value) == 3 and all(
            isinstance(row, (list, tuple, np.ndarray)) and len(row) == 3 and all(_is_number(v) for v in row) for row in value
        )
        if not ok:
            raise ConfigError(where, f"expected a 3 x 3 matrix of numbers [[..], [..], [..]], got {value!r}")
        value = np.asarray(value, np.float64)
    return value


def _camera_from_dict(values: Mapping[str, Any], where: str) -> Camera:
    if not isinstance(values, Mapping):
        raise ConfigError(where, f"expected a mapping, got {type(values).__name__}")
    values = dict(values)
    kind = values.pop("type", "panorama")
    if not isinstance(kind, str) or kind not in CAMERA_TYPES:
        raise ConfigError(f"{where}.type", f"expected one of {sorted(CAMERA_TYPES)}, got {kind!r}")
    cls = CAMERA_TYPES[kind]
    init_fields = {f.name: str(f.type) for f in fields(cls) if f.init}
    for key in values:
        if key not in init_fields:
            raise unknown_key_error(where, key, [*init_fields, "type"])
    for key, value in values.items():
        values[key] = _check_field(init_fields[key], value, f"{where}.{key}")
    if kind == "overhead" and "homography" not in values:
        raise ConfigError(f"{where}.homography", "required for an overhead camera (3x3 world -> image)")
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        # The cameras say "PanoramaCamera.mount_height: expected ..." or "PanoramaCamera.mount: ...".
        m = re.match(r"^\w+Camera\.(\w+): (.*)$", str(exc))
        if m is not None and m.group(1) in values:
            raise ConfigError(f"{where}.{m.group(1)}", m.group(2)) from None
        raise ConfigError(where, str(exc)) from None


def sensor_config_from_dict(values: Mapping[str, Any] | None, noise: str | None = None, where: str = "sensor") -> SensorConfig:
    """Validate a scenario's ``sensor:`` mapping into a :class:`SensorConfig`.

    Args:
        values: ``{camera?: {type, ...}, visibility?: {...}, noise?: PRESET | {preset?,
            detector?, tracker?}}`` or None (all defaults: JRDB panorama, clean noise).
        noise: a preset name that replaces the mapping's preset (the command line's
            ``--noise``); the mapping's single-parameter overrides still apply.
        where: the key path of ``values`` in error messages (``"sensor"`` in a scenario).

    Raises:
        ConfigError: its ``key`` the dotted path of the offending entry (``sensor.noise.
            detector.miss_bse``), its message what was expected (with a did-you-mean
            suggestion for a misspelt key).
    """
    values = {} if values is None else values
    if not isinstance(values, Mapping):
        raise ConfigError(where, f"expected a mapping, got {type(values).__name__}")
    for key in values:
        if key not in ("camera", "visibility", "noise"):
            raise unknown_key_error(where, key, ("camera", "visibility", "noise"))
    camera = _camera_from_dict(values.get("camera", {}), f"{where}.camera")
    vis_values = values.get("visibility", {})
    if not isinstance(vis_values, Mapping):
        raise ConfigError(f"{where}.visibility", f"expected a mapping, got {type(vis_values).__name__}")
    vis_fields = {f.name: str(f.type) for f in fields(VisibilityConfig)}
    vis_checked = {}
    for key, value in vis_values.items():
        if key not in vis_fields:
            raise unknown_key_error(f"{where}.visibility", key, vis_fields)
        vis_checked[key] = _check_field(vis_fields[key], value, f"{where}.visibility.{key}")
    try:
        vis = VisibilityConfig(**vis_checked)
    except (TypeError, ValueError) as exc:
        # VisibilityConfig says "max_range: expected ..." (a field name first) or names several.
        head, sep, rest = str(exc).partition(": ")
        if sep and head in vis_checked:
            raise ConfigError(f"{where}.visibility.{head}", rest) from None
        raise ConfigError(f"{where}.visibility", str(exc)) from None
    noise_values = values.get("noise", None)
    if isinstance(noise_values, str):
        noise_values = {"preset": noise_values}
    if noise is not None:
        if isinstance(noise_values, Mapping) or noise_values is None:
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


def _ghost_rows(frames: np.ndarray, poses: np.ndarray, cam: Camera, vcfg: VisibilityConfig, det, rng: np.random.Generator):
    """False-positive phantoms: static person-sized bodies on the ground that live a few frames.

    Ghosts are born at ``det.fp_rate`` per frame (Poisson) within the camera's view and
    range, live ``Geometric(1 / fp_length)`` frames and are projected like people (but
    occlude nothing and are not occluded).

    Returns:
        ``(frame int64[g], ghost int64[g], boxes float64[g, 4])``: one row per ghost and
        frame in which it is in view (boxes clipped and normalized, sorted by frame).
    """
    F = frames.size
    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)))
    if det.fp_rate <= 0 or F == 0:
        return empty
    births = rng.poisson(det.fp_rate, size=F)
    K = int(births.sum())
    if K == 0:
        return empty
    born = np.repeat(np.arange(F), births)  # frame index of birth
    u = rng.random((K, 4))
    life = rng.geometric(1.0 / det.fp_length, size=K)
    if isinstance(cam, OverheadCamera):
        W, H = cam.image_size
        pix = np.stack([u[:, 0] * W, u[:, 1] * H, np.ones(K)], axis=1)
        world = pix @ np.linalg.inv(cam.homography).T
        pos = world[:, :2] / world[:, 2:3]
    else:
        px, py, yaw = poses[born].T
        if isinstance(cam, PinholeCamera):
            half = math.atan2(cam.width / 2, cam.fx)
            az = yaw + cam.yaw_offset + (2 * u[:, 0] - 1) * half
        else:
            az = yaw + (2 * u[:, 0] - 1) * math.pi
        rho = 2.0 + u[:, 1] * max(vcfg.max_range - 2.0, 0.5)
        pos = np.stack([px + rho * np.cos(az), py + rho * np.sin(az)], axis=1)
    radius = 0.2 + 0.1 * u[:, 2]
    height = 1.5 + 0.4 * u[:, 3]
    # Expand to (ghost, frame) rows.
    span = np.minimum(life, F - born)
    ghost = np.repeat(np.arange(K), span)
    fi = born[ghost] + (np.arange(ghost.size) - np.repeat(np.cumsum(span) - span, span))
    order = np.lexsort((ghost, fi))
    ghost, fi = ghost[order], fi[order]
    proj = cam.project_rows(pos[ghost], radius[ghost], height[ghost], *poses[fi].T)
    vis = visibility(proj, cam.image_size, cam.wrap, False, vcfg)
    keep = vis.keep
    if cam.occludes:
        keep &= np.asarray(proj.range) <= vcfg.max_range
    W, H = cam.image_size
    boxes = _normalize_x(np.round(vis.boxes[keep], BOX_DECIMALS), W, cam.wrap, H)
    return frames[fi[keep]], ghost[keep], boxes


def sense(states: Iterable[FrameState], config: SensorConfig, rng: np.random.Generator, sequence: str = "", fps: float | None = None) -> Recording:
    """Run the sensor over a sequence of world states.

    All frames are processed at once (vectorized over people and frames). Random draws,
    in order: misses, box noise and scores of the people, false-positive births, sizes and
    lifetimes, their box noise and scores, identity switches.

    Args:
        states: the world's frames in increasing frame order.
        config: camera, visibility and noise.
        rng: the only source of randomness (see :func:`sensor_rng`).
        sequence: name recorded in the output.
        fps: output frame rate; default: from the states' times (15 if only one frame).

    Returns:
        A :class:`Recording` with the ground truth and the tracker output of every frame.
    """
    states = list(states)
    if not states:
        raise ValueError("sense: no frames")
    cam = config.camera
    vcfg = config.visibility
    det = config.noise.detector
    W, H = cam.image_size
    frames = np.array([st.frame for st in states], np.int64)
    if np.any(np.diff(frames) <= 0):
        raise ValueError("sense: frames must be strictly increasing")
    times = np.array([st.time for st in states], np.float64)
    if fps is None:
        fps = 15.0 if len(times) < 2 else round(1.0 / float(np.median(np.diff(times))), 6)
    poses = np.array([cam.pose_of(st.robot) for st in states], np.float64).reshape(-1, 3)
    counts = np.array([st.n for st in states], np.int64)
    fi = np.repeat(np.arange(frames.size), counts)  # frame index per row

    def cat(name: str, shape=()) -> np.ndarray:
        parts = [np.asarray(getattr(st, name)) for st in states]
        return np.concatenate(parts).reshape(-1, *shape) if parts else np.zeros((0, *shape))

    ids = cat("ids").astype(np.int64)
    order = np.lexsort((ids, fi))
    fi, ids = fi[order], ids[order]
    pos, vel = cat("position", (2,))[order], cat("velocity", (2,))[order]
    radius, height, group = cat("radius")[order], cat("height")[order], cat("group").astype(np.int64)[order]

    # Camera and visibility: every person of every frame at once.
    proj = cam.project_rows(pos, radius, height, *poses[fi].T)
    vis = visibility(proj, cam.image_size, cam.wrap, cam.occludes, vcfg, frame=fi)
    k = np.flatnonzero(vis.keep)
    boxes = _normalize_x(np.round(vis.boxes[k], BOX_DECIMALS), W, cam.wrap, H)
    rng_m = np.asarray(proj.range)[k]
    gt = GroundTruthBoxes(
        frame=frames[fi[k]],
        person_id=ids[k],
        boxes=boxes,
        group=group[k],
        visible=vis.visible[k],
        in_image=vis.in_image[k],
        occlusion=vis.occlusion[k],
        truncated=vis.truncated[k],
        range=rng_m,
        speed=np.hypot(vel[k, 0], vel[k, 1]),
    )

    # Detector: misses, then box noise and scores for the hits.
    p_miss = miss_probability(gt.visible, gt.in_image, rng_m, det)
    hit = np.flatnonzero(rng.random(k.size) >= p_miss)
    true = boxes[hit]
    noisy = jitter_boxes(true, det, rng)
    score = detection_scores(noisy, true, gt.visible[hit], det, rng)
    _, person_key = np.unique(gt.person_id, return_inverse=True)
    d_frame, d_key, d_pid = gt.frame[hit], 2 * person_key.reshape(-1)[hit], gt.person_id[hit]
    # False positives.
    g_frame, g_ghost, g_boxes = _ghost_rows(frames, poses, cam, vcfg, det, rng)
    if g_frame.size:
        g_noisy = jitter_boxes(g_boxes, det, rng)
        g_score = 0.05 + (det.fp_score_max - 0.05) * rng.random(g_frame.size)
        d_frame = np.concatenate([d_frame, g_frame])
        d_key = np.concatenate([d_key, 2 * g_ghost + 1])
        d_pid = np.concatenate([d_pid, np.full(g_frame.size, -1, np.int64)])
        noisy = np.concatenate([noisy, g_noisy])
        score = np.concatenate([score, g_score])
    o = np.lexsort((d_key, d_frame))
    d_frame, d_key, d_pid, noisy, score = d_frame[o], d_key[o], d_pid[o], noisy[o], score[o]
    noisy = _normalize_x(np.round(noisy, BOX_DECIMALS), W, cam.wrap, H)
    ok = (noisy[:, 2] - noisy[:, 0] > 1.0) & (noisy[:, 3] - noisy[:, 1] > 1.0)
    d_frame, d_key, d_pid, noisy, score = d_frame[ok], d_key[ok], d_pid[ok], noisy[ok], score[ok]
    # Tracker.
    report, track = track_rows(d_frame, d_key, noisy, config.noise.tracker, rng)
    r = np.flatnonzero(report)
    r = r[np.lexsort((track[r], d_frame[r]))]
    dets = DetectionBoxes(
        frame=d_frame[r],
        track_id=track[r],
        boxes=noisy[r],
        score=np.round(score[r], SCORE_DECIMALS),
        person_id=d_pid[r],
    )
    return Recording(
        sequence=sequence,
        frames=frames,
        fps=float(fps),
        image_size=(int(W), int(H)),
        wrap=bool(cam.wrap),
        gt=gt,
        detections=dets,
        config=config,
    )
