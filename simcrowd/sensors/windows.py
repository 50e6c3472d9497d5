"""Track windows straight from a :class:`~simcrowd.sensors.pipeline.Recording` (no files).

A thin adapter: the recording's boxes become the per-box arrays
(:class:`groupdet.datasets.jrdb.BoxRows`) from which
:func:`groupdet.datasets.jrdb.window_samples` builds the windows, the same function
:func:`groupdet.datasets.jrdb.load_jrdb` uses after reading the written files, so both give
the same samples (key frames, window frames and the ground-truth filter are described in
``docs/jrdb-act.md``). What is simulator-specific lives here: the JRDB ``cluster_ID`` of a
simulated person (:func:`cluster_ids`) and which boxes are ``no_eval`` (:func:`no_eval`).
"""

from __future__ import annotations

import numpy as np

from groupdet.datasets.jrdb import (
    KEY_EVERY,
    OCCLUSION_TAGS,
    STRIDE,
    WINDOW_FRAMES,
    BoxRows,
    window_samples,
)
from groupdet.tracks import Sample

from .config import PinholeCamera
from .records import GroundTruthBoxes, Recording

__all__ = ["camera_intrinsics", "cluster_ids", "cluster_offset", "no_eval", "recording_samples"]

FULLY_OCCLUDED = OCCLUSION_TAGS.index("Fully_occluded")


def cluster_ids(group: np.ndarray, person_id: np.ndarray, offset: int) -> np.ndarray:
    """JRDB ``cluster_ID`` per box: ``group + 1`` for people in a group, ``offset + person_id``
    for people alone (their own cluster, stable over the sequence). ``offset`` must exceed
    every ``group + 1`` of the sequence (see :func:`cluster_offset`)."""
    group = np.asarray(group, np.int64)
    return np.where(group >= 0, group + 1, offset + np.asarray(person_id, np.int64))


def cluster_offset(gt: GroundTruthBoxes) -> int:
    """The smallest power of ten above every group's cluster id (readable ids: 1000 + person)."""
    top = int(gt.group.max(initial=-1)) + 2
    return int(10 ** max(3, len(str(top))))


def no_eval(gt: GroundTruthBoxes) -> np.ndarray:
    """``bool[m]``: boxes excluded from evaluation (fully occluded people)."""
    return gt.occlusion == FULLY_OCCLUDED


def recording_samples(
    rec: Recording,
    box_source: str = "gt",
    label_detections: bool = False,
    length: int = WINDOW_FRAMES,
    stride: int = STRIDE,
    step: int = KEY_EVERY,
) -> list[Sample]:
    """One :class:`~groupdet.tracks.Sample` per key frame of ``rec``, exactly as
    :func:`groupdet.datasets.jrdb.load_jrdb` reads them back from the written files.

    Args:
        rec: a sensed sequence.
        box_source: ``"gt"`` (true boxes, scores 1, groups known) or ``"detections"`` (the
            tracker's boxes and scores; groups unknown, -1).
        label_detections: with ``box_source="detections"``, label each track with the group of
            the true person behind its key-frame box (false positives and people outside
            the ground truth get their own singleton labels): training data on noisy tracks.
        length, stride, step: window frames and key-frame spacing (JRDB-Act: 16, 2, 15).

    Returns:
        Samples in key-frame order (key frames ``step, 2 step, ...`` up to the last frame,
        empty ones included), as :func:`groupdet.datasets.jrdb.window_samples` describes;
        windows with ``source="simcrowd"`` and the recording's image size, wrap and fps, and
        a level pinhole camera's intrinsics (:func:`camera_intrinsics`).
    """
    gt = rec.gt
    cid = cluster_ids(gt.group, gt.person_id, cluster_offset(gt))
    labels = BoxRows(
        frame=gt.frame, ids=gt.person_id, boxes=gt.boxes, groups=cid, no_eval=no_eval(gt)
    )
    detections = None
    if box_source == "detections":
        det = rec.detections
        det_cid = np.full(len(det), -1, np.int64)  # the cluster of the person behind each box
        if label_detections and len(det):
            real = det.person_id >= 0
            lookup = {
                (f, p): c for f, p, c in zip(gt.frame.tolist(), gt.person_id.tolist(), cid.tolist())
            }
            det_cid[real] = [
                lookup.get((f, p), -1)
                for f, p in zip(det.frame[real].tolist(), det.person_id[real].tolist())
            ]
        detections = BoxRows(
            frame=det.frame, ids=det.track_id, boxes=det.boxes, scores=det.score, groups=det_cid
        )
    return window_samples(
        rec.sequence,
        labels,
        detections,
        last_frame=int(rec.frames.max()),
        box_source=box_source,
        label_detections=label_detections,
        image_size=rec.image_size,
        wrap=rec.wrap,
        fps=rec.fps,
        source="simcrowd",
        window_frames=length,
        stride=stride,
        key_every=step,
        intrinsics=camera_intrinsics(rec.config.camera),
    )


def camera_intrinsics(camera) -> tuple[float, float, float, float] | None:
    """``(fx, fy, cx, cy)`` pixels of a level pinhole camera (the windows' ``intrinsics``, so
    that the detector can read them on the ground plane); None for any other camera
    (panoramas carry their geometry in their width, an overhead camera's windows are not a
    person's view, and a tilted pinhole's boxes do not follow the level camera's rule)."""
    if not isinstance(camera, PinholeCamera) or camera.pitch != 0:
        return None
    return (float(camera.fx), float(camera.fy), *camera.principal_point)
