"""Datasets from sensed sequences: JRDB-Act and MOTChallenge files.

:func:`write_sequence` writes one :class:`~simcrowd.sensors.pipeline.Recording` under a
dataset root, in the layout :func:`groupdet.datasets.jrdb.load_jrdb` reads (a root that
directly contains ``labels/`` and ``detections/``)::

    ROOT/labels/labels_2d_stitched/<seq>.json            ground truth, every frame
    ROOT/detections/detections_2d_stitched/<seq>.json    the tracker's boxes and scores
    ROOT/mot/gt/<seq>.txt                                MOTChallenge rows, ground truth
    ROOT/mot/tracks/<seq>.txt                            MOTChallenge rows, tracker output

``simcrowd generate --formats windows`` also writes, per sequence and kind
(:data:`WINDOWS_KINDS`), the cut windows as one ``.npz``
(:mod:`groupdet.datasets.windows`, read with ``--data windows:ROOT/windows/<kind>``)::

    ROOT/windows/world/<seq>.npz                         ETH/UCY-protocol windows, meters
    ROOT/windows/camera/<seq>.npz                        JRDB-protocol windows, noisy tracks

The JRDB-Act files are written by :func:`groupdet.datasets.jrdb.write_jrdb_labels` and
:func:`~groupdet.datasets.jrdb.write_jrdb_detections` (the format: ``docs/jrdb-act.md``);
this module says what a simulated person's entry holds (:func:`jrdb_label_table`):
``label_id`` ``"pedestrian:<person id>"``, ``box`` ``[x, y, w, h]`` (a box across the
panorama seam keeps ``x + w > W``, as JRDB does), ``attributes.occlusion`` the JRDB tag,
``truncated``, ``no_eval`` true for fully occluded people, ``social_group.cluster_ID`` the
group (people alone get a cluster of their own, see
:func:`simcrowd.sensors.windows.cluster_ids`) with ``cluster_stat`` 0, ``action_label``
``{"walking": 0}`` or ``{"standing": 0}`` (speed above / below :data:`WALKING_SPEED`),
``social_activity`` ``{}``. Every frame of the sequence has a key (``"000000.jpg"``), empty
or not.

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

from groupdet.datasets.jrdb import (
    DetectionTable,
    LabelTable,
    detection_path,
    label_path,
    write_jrdb_detections,
    write_jrdb_labels,
)
from groupdet.fileio import atomic_write_text

from .sensors.records import Recording
from .sensors.windows import cluster_ids, cluster_offset, no_eval

__all__ = ["WALKING_SPEED", "BOX_DECIMALS", "SCORE_DECIMALS", "WINDOWS_KINDS", "windows_path", "sequence_files", "write_sequence", "jrdb_label_table", "jrdb_detection_table", "mot_rows"]

WALKING_SPEED = 0.3
"""m/s above which a person's ``action_label`` is ``walking`` (else ``standing``)."""
BOX_DECIMALS = 2
"""Decimals of box numbers (pixels) in every written file."""
SCORE_DECIMALS = 4
"""Decimals of detection scores in every written file."""


WINDOWS_KINDS = ("world", "camera")
"""Kinds of windows files (``simcrowd generate --formats windows --windows world|camera|both``):
``world``, the ETH/UCY protocol's windows in meters from the simulated ground truth
(:func:`simcrowd.io.world_samples`); ``camera``, the JRDB protocol's windows on the noisy
tracks with the group of the person behind each track
(:func:`simcrowd.sensors.windows.recording_samples` with ``box_source="detections"``,
``label_detections=True``)."""


def windows_path(root: str | Path, kind: str, sequence: str) -> Path:
    """``ROOT/windows/<kind>/<sequence>.npz``, the windows file of one sequence and kind."""
    if kind not in WINDOWS_KINDS:
        raise ValueError(f"windows kind: expected one of {WINDOWS_KINDS}, got {kind!r}")
    return Path(root) / "windows" / kind / f"{sequence}.npz"


def sequence_files(root: str | Path, sequence: str, formats: tuple[str, ...] = ("jrdb", "mot"), windows: tuple[str, ...] = ()) -> list[Path]:
    """The files ``simcrowd generate`` writes for ``sequence``: the windows files of the
    ``windows`` kinds (with ``"windows"`` in ``formats``), then those of
    :func:`write_sequence` (the labels file last)."""
    root = Path(root)
    out: list[Path] = []
    if "windows" in formats:
        out += [windows_path(root, kind, sequence) for kind in windows]
    if "mot" in formats:
        out += [root / "mot" / "gt" / f"{sequence}.txt", root / "mot" / "tracks" / f"{sequence}.txt"]
    if "jrdb" in formats:
        out += [detection_path(root, sequence), label_path(root, sequence)]
    return out


def _xywh(boxes: np.ndarray) -> np.ndarray:
    """``float64[m, 4]`` ``(x, y, w, h)`` of xyxy pixel boxes, ``w`` and ``h`` rounded to
    :data:`BOX_DECIMALS`."""
    b = np.asarray(boxes, np.float64).reshape(-1, 4)
    return np.stack([b[:, 0], b[:, 1], np.round(b[:, 2] - b[:, 0], BOX_DECIMALS), np.round(b[:, 3] - b[:, 1], BOX_DECIMALS)], axis=1)


_WALKING, _STANDING = {"walking": 0}, {"standing": 0}


def jrdb_label_table(rec: Recording) -> LabelTable:
    """The JRDB-Act label file of ``rec`` as a table (see the module docstring)."""
    gt = rec.gt
    return LabelTable(
        frames=rec.frames,
        frame=gt.frame,
        person_id=gt.person_id,
        box_xywh=_xywh(gt.boxes),
        occlusion=gt.occlusion,
        truncated=gt.truncated,
        no_eval=no_eval(gt),
        cluster_id=cluster_ids(gt.group, gt.person_id, cluster_offset(gt)),
        cluster_stat=np.zeros(len(gt), np.int64),
        action_label=[_WALKING if s > WALKING_SPEED else _STANDING for s in gt.speed.tolist()],
    )


def jrdb_detection_table(rec: Recording) -> DetectionTable:
    """The JRDB detection file of ``rec`` as a table: the tracker's boxes, scores and track ids."""
    d = rec.detections
    return DetectionTable(frames=rec.frames, frame=d.frame, track_id=d.track_id, box_xywh=_xywh(d.boxes), score=d.score)


def mot_rows(frame: np.ndarray, ident: np.ndarray, boxes: np.ndarray, conf: np.ndarray) -> str:
    """MOTChallenge text: ``frame,id,bb_left,bb_top,bb_width,bb_height,conf,-1,-1,-1`` per box,
    frames 1-based (``frame + 1``)."""
    b = _xywh(boxes)
    fmt = f"%d,%d,%.{BOX_DECIMALS}f,%.{BOX_DECIMALS}f,%.{BOX_DECIMALS}f,%.{BOX_DECIMALS}f,%.{SCORE_DECIMALS}f,-1,-1,-1\n"
    rows = zip((np.asarray(frame) + 1).tolist(), np.asarray(ident).tolist(), *(b[:, j].tolist() for j in range(4)), np.asarray(conf).tolist())
    return "".join(fmt % row for row in rows)


def write_sequence(rec: Recording, root: str | Path, formats: tuple[str, ...] = ("jrdb", "mot")) -> list[Path]:
    """Write ``rec`` under ``root`` (``formats``: ``"jrdb"`` and/or ``"mot"``); returns the paths.

    Files are written one by one, atomically, the JRDB label file last: a sequence whose
    label file exists is complete.
    """
    bad = set(formats) - {"jrdb", "mot"}
    if bad or not formats:
        raise ValueError(f"formats: expected 'jrdb' and/or 'mot', got {formats!r}")
    paths = sequence_files(root, rec.sequence, formats)
    writers = []
    if "mot" in formats:
        gt, d = rec.gt, rec.detections
        for text in (mot_rows(gt.frame, gt.person_id, gt.boxes, np.ones(len(gt))), mot_rows(d.frame, d.track_id, d.boxes, d.score)):
            writers.append(lambda path, text=text: atomic_write_text(path, text))
    if "jrdb" in formats:
        dets, labels = jrdb_detection_table(rec), jrdb_label_table(rec)
        writers.append(lambda path: write_jrdb_detections(path, dets, BOX_DECIMALS, SCORE_DECIMALS))
        writers.append(lambda path: write_jrdb_labels(path, labels, BOX_DECIMALS))
    for path, write in zip(paths, writers):
        path.parent.mkdir(parents=True, exist_ok=True)
        write(path)
    return paths
