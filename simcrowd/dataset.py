"""Datasets from sensed sequences: JRDB-Act and MOTChallenge files.

:func:`write_sequence` writes one :class:`~simcrowd.sensors.pipeline.Recording` under a
dataset root, in the layout :func:`groupdet.datasets.jrdb.load_jrdb` reads (a root that
directly contains ``labels/`` and ``detections/``)::

    ROOT/labels/labels_2d_stitched/<seq>.json            ground truth, every frame
    ROOT/detections/detections_2d_stitched/<seq>.json    the tracker's boxes and scores
    ROOT/mot/gt/<seq>.txt                                MOTChallenge rows, ground truth
    ROOT/mot/tracks/<seq>.txt                            MOTChallenge rows, tracker output

Label entries (``/work/shared/docs/jrdb-act.md``): ``label_id`` ``"pedestrian:<person id>"``,
``box`` ``[x, y, w, h]`` (a box across the panorama seam keeps ``x + w > W``, as JRDB does),
``attributes.occlusion`` the JRDB tag, ``truncated`` ``"true"``/``"false"``, ``no_eval`` true
for fully occluded people, ``social_group.cluster_ID`` the group (people alone get a cluster
of their own, see :func:`simcrowd.sensors.windows.cluster_ids`) with ``cluster_stat`` 0,
``action_label`` ``{"walking": 0}`` or ``{"standing": 0}`` (speed above / below
:data:`WALKING_SPEED`), ``social_activity`` ``{}``. Every frame of the sequence has a key
(``"000000.jpg"``), empty or not.

MOTChallenge rows: ``frame,id,bb_left,bb_top,bb_width,bb_height,conf,-1,-1,-1`` with 1-based
frames (MOT's convention: file frame = sequence frame + 1), conf 1 for the ground truth.

Every file is written to a temporary file in its folder and renamed, so an interrupted
run leaves whole files only. Numbers are written with fixed decimals (boxes 0.01 px,
scores 1e-4), the precision the recording already has, so output is byte-identical
for identical recordings.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from groupdet.fileio import atomic_write_text

from .sensors.pipeline import Recording
from .sensors.visibility import OCCLUSION_TAGS
from .sensors.windows import cluster_ids, cluster_offset, no_eval

__all__ = ["WALKING_SPEED", "sequence_files", "write_sequence", "jrdb_labels_json", "jrdb_detections_json", "mot_rows"]

WALKING_SPEED = 0.3
"""m/s above which a person's ``action_label`` is ``walking`` (else ``standing``)."""

LABEL_DIR = "labels/labels_2d_stitched"
DETECTION_DIR = "detections/detections_2d_stitched"


def sequence_files(root: str | Path, sequence: str, formats: tuple[str, ...] = ("jrdb", "mot")) -> list[Path]:
    """The files :func:`write_sequence` writes for ``sequence`` (the labels file last)."""
    root = Path(root)
    out: list[Path] = []
    if "mot" in formats:
        out += [root / "mot" / "gt" / f"{sequence}.txt", root / "mot" / "tracks" / f"{sequence}.txt"]
    if "jrdb" in formats:
        out += [root / DETECTION_DIR / f"{sequence}.json", root / LABEL_DIR / f"{sequence}.json"]
    return out


def _frames_json(top_key: str, frames: np.ndarray, row_frame: np.ndarray, entries: list[str]) -> str:
    """``{"<top_key>": {"000000.jpg": [entries of that frame], ...}}`` with one frame per line."""
    starts = np.searchsorted(row_frame, frames, side="left").tolist()
    ends = np.searchsorted(row_frame, frames, side="right").tolist()
    parts = []
    for f, a, b in zip(frames.tolist(), starts, ends):
        parts.append(f'"{f:06d}.jpg": [' + ", ".join(entries[a:b]) + "]")
    return '{"' + top_key + '": {\n' + ",\n".join(parts) + "\n}}\n"


def _xywh(boxes: np.ndarray) -> tuple[list, list, list, list]:
    b = np.asarray(boxes, np.float64)
    return b[:, 0].tolist(), b[:, 1].tolist(), np.round(b[:, 2] - b[:, 0], 2).tolist(), np.round(b[:, 3] - b[:, 1], 2).tolist()


def jrdb_labels_json(rec: Recording) -> str:
    """The JRDB-Act label file of ``rec`` (see the module docstring)."""
    gt = rec.gt
    cid = cluster_ids(gt.group, gt.person_id, cluster_offset(gt)).tolist()
    occ = [OCCLUSION_TAGS[c] for c in gt.occlusion.tolist()]
    trunc = ["true" if t else "false" for t in gt.truncated.tolist()]
    ne = ["true" if t else "false" for t in no_eval(gt).tolist()]
    act = ["walking" if s > WALKING_SPEED else "standing" for s in gt.speed.tolist()]
    x, y, w, h = _xywh(gt.boxes)
    fmt = (
        '{"label_id": "pedestrian:%d", "box": [%.2f, %.2f, %.2f, %.2f], '
        '"attributes": {"occlusion": "%s", "truncated": "%s", "no_eval": %s}, '
        '"social_group": {"cluster_ID": %d, "cluster_stat": 0}, "action_label": {"%s": 0}, "social_activity": {}}'
    )
    entries = [fmt % row for row in zip(gt.person_id.tolist(), x, y, w, h, occ, trunc, ne, cid, act)]
    return _frames_json("labels", rec.frames, gt.frame, entries)


def jrdb_detections_json(rec: Recording) -> str:
    """The JRDB detection file of ``rec``: the tracker's boxes, scores and track ids."""
    d = rec.detections
    x, y, w, h = _xywh(d.boxes)
    fmt = '{"box": [%.2f, %.2f, %.2f, %.2f], "score": %.4f, "label_id": "person:%d"}'
    entries = [fmt % row for row in zip(x, y, w, h, d.score.tolist(), d.track_id.tolist())]
    return _frames_json("detections", rec.frames, d.frame, entries)


def mot_rows(frame: np.ndarray, ident: np.ndarray, boxes: np.ndarray, conf: np.ndarray) -> str:
    """MOTChallenge text: ``frame,id,bb_left,bb_top,bb_width,bb_height,conf,-1,-1,-1`` per box,
    frames 1-based (``frame + 1``)."""
    x, y, w, h = _xywh(boxes)
    fmt = "%d,%d,%.2f,%.2f,%.2f,%.2f,%.4f,-1,-1,-1\n"
    return "".join(fmt % row for row in zip((np.asarray(frame) + 1).tolist(), np.asarray(ident).tolist(), x, y, w, h, np.asarray(conf).tolist()))


def write_sequence(rec: Recording, root: str | Path, formats: tuple[str, ...] = ("jrdb", "mot")) -> list[Path]:
    """Write ``rec`` under ``root`` (``formats``: ``"jrdb"`` and/or ``"mot"``); returns the paths.

    Files are written one by one, atomically, the JRDB label file last: a sequence whose
    label file exists is complete.
    """
    bad = set(formats) - {"jrdb", "mot"}
    if bad or not formats:
        raise ValueError(f"formats: expected 'jrdb' and/or 'mot', got {formats!r}")
    paths = sequence_files(root, rec.sequence, formats)
    texts: list[str] = []
    if "mot" in formats:
        gt, d = rec.gt, rec.detections
        texts += [
            mot_rows(gt.frame, gt.person_id, gt.boxes, np.ones(len(gt))),
            mot_rows(d.frame, d.track_id, d.boxes, d.score),
        ]
    if "jrdb" in formats:
        texts += [jrdb_detections_json(rec), jrdb_labels_json(rec)]
    for path, text in zip(paths, texts):
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, text)
    return paths
