"""Perceived observations of ``simcrowd/GroupNav-v0``: the people as a robot-mounted panorama
camera and a tracker see them, grouped by a :class:`groupdet.grouper.Grouper`.

The sensor model (:func:`simcrowd.sensors.pipeline.sense`) turns the last
:data:`WINDOW_STEPS` frames into tracked boxes; each box of the current frame is
back-projected to the ground (from the feet where they are in the picture, else from the
box's width and :data:`PERCEIVED_RADIUS`), velocities come from the same track one step
before, and the grouper labels the window of tracks present now.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..crowd.state import FrameState

__all__ = ["PERCEIVED_RADIUS", "WINDOW_STEPS", "perceive"]

#: The body radius (m) assumed for perceived people.
PERCEIVED_RADIUS = 0.23
#: Frames (one per step) of the track window given to the grouper.
WINDOW_STEPS = 8


def perceive(frames: Sequence[FrameState], sensor, rng: np.random.Generator, dt: float, grouper):
    """The people as perceived at the last of ``frames`` (one per environment step, the
    robot's pose in each).

    Args:
        frames: the last frames, oldest first (at most :data:`WINDOW_STEPS`).
        sensor: the scenario's :class:`~simcrowd.sensors.config.SensorConfig` (a
            robot-mounted panorama camera). rng: the sensor noise's generator.
        dt: s, the environment step. grouper: a :class:`groupdet.grouper.Grouper`.

    Returns:
        ``(pos float[k, 2] m, vel float[k, 2] m/s, radius float[k] m, group int64[k] (-1
        alone), standing bool[k], confidence float[k])`` for the ``k`` tracks seen now,
        world frame.
    """
    from groupdet.tracks import TrackWindow

    from ..sensors.pipeline import sense

    frames = list(frames)
    cfg = sensor
    cam = cfg.camera
    rec = sense(frames, cfg, rng, sequence="nav", fps=1.0 / dt)
    det = rec.detections
    empty = (
        np.zeros((0, 2)),
        np.zeros((0, 2)),
        np.zeros(0),
        np.zeros(0, np.int64),
        np.zeros(0, bool),
        np.zeros(0),
    )
    last = frames[-1].frame
    cur = np.flatnonzero(det.frame == last)
    if not cur.size:
        return empty
    W, H = cam.image_size
    f = W / (2 * math.pi)
    cx = W / 2 if cam.cx is None else cam.cx
    cy = H / 2 if cam.cy is None else cam.cy
    pose_of = {fr.frame: fr.robot for fr in frames}

    def world(rows):
        b = det.boxes[rows]
        xc = 0.5 * (b[:, 0] + b[:, 2])
        phi = (cx - xc) / f
        width = np.maximum(b[:, 2] - b[:, 0], 1e-3)
        rho_w = PERCEIVED_RADIUS / np.maximum(np.sin(np.minimum(width / (2 * f), 1.5)), 1e-6)
        feet = b[:, 3] - cy
        rho_f = f * cam.mount_height / np.maximum(feet, 1e-6)
        rho = np.where((b[:, 3] < H - 1) & (feet > 1.0), rho_f, rho_w)
        poses = np.array(
            [[pose_of[int(k)].x, pose_of[int(k)].y, pose_of[int(k)].yaw] for k in det.frame[rows]]
        )
        az = poses[:, 2] + phi
        return poses[:, :2] + rho[:, None] * np.stack([np.cos(az), np.sin(az)], axis=1)

    tid = det.track_id[cur]
    pos = world(cur)
    vel = np.zeros_like(pos)
    if len(frames) >= 2:
        prev_f = frames[-2].frame
        prev = np.flatnonzero(det.frame == prev_f)
        if prev.size:
            prev_pos = world(prev)
            lookup = {int(t): k for k, t in enumerate(det.track_id[prev])}
            has = np.array([int(t) in lookup for t in tid])
            if has.any():
                rows = np.array([lookup[int(t)] for t in tid[has]])
                vel[has] = (pos[has] - prev_pos[rows]) / dt
    # the grouper on the window of tracks present now
    fr_idx = {fr.frame: i for i, fr in enumerate(frames)}
    T = len(frames)
    keep = np.isin(det.track_id, tid)
    col = np.array([fr_idx[int(k)] for k in det.frame[keep]], np.int64)
    row_of = {int(t): i for i, t in enumerate(tid)}
    row = np.array([row_of[int(t)] for t in det.track_id[keep]], np.int64)
    boxes = np.full((len(tid), T, 4), np.nan, np.float32)
    present = np.zeros((len(tid), T), bool)
    scores = np.full((len(tid), T), np.nan, np.float32)
    boxes[row, col] = det.boxes[keep]
    present[row, col] = True
    scores[row, col] = det.score[keep]
    window = TrackWindow(
        boxes=boxes,
        present=present,
        person_ids=tid.astype(np.int64),
        frames=np.array([fr.frame for fr in frames], np.int64),
        scores=scores,
        image_size=(W, H),
        wrap=True,
        units="pixels",
        fps=1.0 / dt,
        source="simcrowd",
        sequence="nav",
    )
    pred = grouper.predict(window)
    labels = np.asarray(pred.labels, np.int64)
    size = np.bincount(labels)[labels]
    group = np.where(size >= 2, labels, -1)
    standing = np.hypot(*vel.T) < 0.3
    return (
        pos,
        vel,
        np.full(len(tid), PERCEIVED_RADIUS),
        group,
        standing,
        np.asarray(pred.scores, np.float64),
    )
