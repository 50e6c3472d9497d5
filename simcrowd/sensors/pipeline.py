"""The sensor pipeline: world states in, ground-truth boxes and noisy tracks out.

:func:`sense` runs a camera (:mod:`~simcrowd.sensors.cameras`), the visibility model
(:mod:`~simcrowd.sensors.visibility`), the detector and the tracker
(:mod:`~simcrowd.sensors.noise`) over a sequence of :class:`~simcrowd.crowd.state.FrameState` s
and returns a :class:`~simcrowd.sensors.records.Recording`: two long tables (one row per
box) that the writers (:mod:`simcrowd.datasets.dataset`) and the window builder
(:mod:`~simcrowd.sensors.windows`) use. The sensor is configured by a
:class:`~simcrowd.sensors.config.SensorConfig` (a scenario's ``sensor:`` section).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ..crowd.state import FrameState
from .cameras import camera_pose, project_rows
from .config import Camera, OverheadCamera, PinholeCamera, SensorConfig, VisibilityConfig
from .noise import detection_scores, jitter_boxes, miss_probability, track_rows
from .records import DetectionBoxes, GroundTruthBoxes, Recording
from .visibility import visibility

__all__ = ["sense", "detect_frame", "sensor_rng", "BOX_DECIMALS", "SCORE_DECIMALS"]

#: Decimals kept for box coordinates (pixels) and scores, so in-process windows equal
#: the ones read back from the written files.
BOX_DECIMALS = 2
SCORE_DECIMALS = 4


def sensor_rng(seed: int) -> np.random.Generator:
    """The sensor's random stream for a scenario seed (independent of the world's stream)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), 0x5E4502]))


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


def _ghost_rows(
    frames: np.ndarray,
    poses: np.ndarray,
    cam: Camera,
    vcfg: VisibilityConfig,
    det,
    rng: np.random.Generator,
):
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
    proj = project_rows(cam, pos[ghost], radius[ghost], height[ghost], *poses[fi].T)
    vis = visibility(proj, cam.image_size, cam.wrap, False, vcfg)
    keep = vis.keep
    if cam.occludes:
        keep &= np.asarray(proj.range) <= vcfg.max_range
    W, H = cam.image_size
    boxes = _normalize_x(np.round(vis.boxes[keep], BOX_DECIMALS), W, cam.wrap, H)
    return frames[fi[keep]], ghost[keep], boxes


def sense(
    states: Iterable[FrameState],
    config: SensorConfig,
    rng: np.random.Generator,
    sequence: str = "",
    fps: float | None = None,
) -> Recording:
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
    poses = np.array([camera_pose(cam, st.robot) for st in states], np.float64).reshape(-1, 3)
    counts = np.array([st.n for st in states], np.int64)
    fi = np.repeat(np.arange(frames.size), counts)  # frame index per row

    def cat(name: str, shape=()) -> np.ndarray:
        parts = [np.asarray(getattr(st, name)) for st in states]
        return np.concatenate(parts).reshape(-1, *shape) if parts else np.zeros((0, *shape))

    ids = cat("ids").astype(np.int64)
    order = np.lexsort((ids, fi))
    fi, ids = fi[order], ids[order]
    pos, vel = cat("position", (2,))[order], cat("velocity", (2,))[order]
    radius, height, group = (
        cat("radius")[order],
        cat("height")[order],
        cat("group").astype(np.int64)[order],
    )

    # Camera and visibility: every person of every frame at once.
    proj = project_rows(cam, pos, radius, height, *poses[fi].T)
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


def detect_frame(
    state: FrameState, config: SensorConfig, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The detections of one frame: :func:`sense` of ``[state]`` less what one frame does
    not need (the ground-truth table, the tracker, the recording), for a sensor whose
    detector makes no false positives and whose tracker makes no errors (the robot's
    perception, :mod:`simcrowd.nav.perception`, which adds both itself).

    The same draws from ``rng`` as :func:`sense` and the same detections bit for bit.

    Returns:
        ``(boxes float64[m, 4] px, score float64[m], person_id int64[m])``, the rows of
        ``sense([state], config, rng).detections`` (people in increasing id order).

    Raises:
        ValueError: if the detector has ``fp_rate > 0`` or the tracker any error.
    """
    det = config.noise.detector
    trk = config.noise.tracker
    if det.fp_rate > 0 or trk.switch_prob > 0 or trk.max_gap is not None or trk.birth_delay:
        raise ValueError(
            "detect_frame: needs a detector without false positives and an error-free "
            "tracker (use sense)"
        )
    cam, vcfg = config.camera, config.visibility
    W, H = cam.image_size
    ids = np.asarray(state.ids).astype(np.int64).reshape(-1)
    order = np.argsort(ids, kind="stable")
    ids = ids[order]
    pos = np.asarray(state.position).reshape(-1, 2)[order]
    radius = np.asarray(state.radius).reshape(-1)[order]
    height = np.asarray(state.height).reshape(-1)[order]
    px, py, yaw = np.asarray(camera_pose(cam, state.robot), np.float64).reshape(3)
    n = ids.size
    proj = project_rows(cam, pos, radius, height, np.full(n, px), np.full(n, py), np.full(n, yaw))
    vis = visibility(
        proj, cam.image_size, cam.wrap, cam.occludes, vcfg, frame=np.zeros(n, np.int64)
    )
    k = np.flatnonzero(vis.keep)
    boxes = _normalize_x(np.round(vis.boxes[k], BOX_DECIMALS), W, cam.wrap, H)
    visible = vis.visible[k]
    p_miss = miss_probability(visible, vis.in_image[k], np.asarray(proj.range)[k], det)
    hit = np.flatnonzero(rng.random(k.size) >= p_miss)
    true = boxes[hit]
    noisy = jitter_boxes(true, det, rng)
    score = detection_scores(noisy, true, visible[hit], det, rng)
    noisy = _normalize_x(np.round(noisy, BOX_DECIMALS), W, cam.wrap, H)
    ok = (noisy[:, 2] - noisy[:, 0] > 1.0) & (noisy[:, 3] - noisy[:, 1] > 1.0)
    return noisy[ok], np.round(score[ok], SCORE_DECIMALS), ids[k[hit[ok]]]
