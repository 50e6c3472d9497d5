"""Datasets from sensed sequences: JRDB-Act, columns and MOTChallenge files.

:func:`write_sequence` writes one :class:`~simcrowd.sensors.pipeline.Recording` under a
dataset root, in the layout :func:`groupdet.datasets.jrdb.load_jrdb` reads (a root that
directly contains ``labels/`` and ``detections/``), in the formats of :data:`FORMATS`::

    ROOT/labels/labels_2d_stitched/<seq>.json            ground truth (jrdb: every frame;
                                                         jrdb-keyframes: the key frames)
    ROOT/detections/detections_2d_stitched/<seq>.json    the tracker's boxes and scores (same frames)
    ROOT/columns/<seq>.npz                               columns: every frame of both, compact
    ROOT/mot/gt/<seq>.txt                                MOTChallenge rows, ground truth
    ROOT/mot/tracks/<seq>.txt                            MOTChallenge rows, tracker output

A 120 s, 15 fps campus sequence (seed 0, 96,862 labelled boxes) takes 26.0 MB of label
JSON and 3.4 MB of detection JSON for every frame (``jrdb``), 6.9 MB of MOT rows, and
1.7 MB + 0.2 MB of JSON for the key frames plus a 1.5 MB columns file
(``jrdb-keyframes,columns``, the default of ``simcrowd generate``). The columns file
(:func:`groupdet.datasets.jrdb.write_jrdb_columns`) holds every frame of the labels and
detections with the numbers the JSON files have, and the SHA-256 of the JSON files next to
it; :func:`~groupdet.datasets.jrdb.load_jrdb` reads it instead of the JSON, with the same
samples.

``simcrowd generate --formats windows`` also writes, per sequence and kind
(:data:`WINDOWS_KINDS`), the cut windows as one ``.npz``
(:mod:`groupdet.datasets.windows`, read with ``--data windows:ROOT/windows/<kind>``)::

    ROOT/windows/world/<seq>.npz                         ETH/UCY-protocol windows, meters
    ROOT/windows/camera/<seq>.npz                        JRDB-protocol windows, noisy tracks

The JRDB-Act files hold the text of :func:`groupdet.datasets.jrdb.jrdb_labels_text` and
:func:`~groupdet.datasets.jrdb.jrdb_detections_text` (what ``write_jrdb_labels`` /
``write_jrdb_detections`` write; the format: ``docs/jrdb-act.md``);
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
    KEY_EVERY,
    DetectionTable,
    LabelTable,
    columns_path,
    detection_path,
    jrdb_detections_text,
    jrdb_labels_text,
    label_path,
    text_sha256,
    write_jrdb_columns,
)
from groupdet.fileio import atomic_write_text

from ..sensors.records import Recording
from ..sensors.windows import cluster_ids, cluster_offset, no_eval

__all__ = [
    "WALKING_SPEED",
    "BOX_DECIMALS",
    "SCORE_DECIMALS",
    "FORMATS",
    "WINDOWS_KINDS",
    "windows_path",
    "sequence_files",
    "check_formats",
    "key_frames",
    "write_sequence",
    "jrdb_label_table",
    "jrdb_detection_table",
    "mot_rows",
]

WALKING_SPEED = 0.3
"""m/s above which a person's ``action_label`` is ``walking`` (else ``standing``)."""
BOX_DECIMALS = 2
"""Decimals of box numbers (pixels) in every written file."""
SCORE_DECIMALS = 4
"""Decimals of detection scores in every written file."""


FORMATS = ("jrdb", "jrdb-keyframes", "columns", "mot")
"""The file formats :func:`write_sequence` writes: ``jrdb`` the JRDB-Act label and
detection JSON of every frame; ``jrdb-keyframes`` the same files with the key frames only
(every :data:`~groupdet.datasets.jrdb.KEY_EVERY` frames from 15: what the JRDB-Act
grouping evaluation reads), which needs ``columns``; ``columns`` the compact columns file of
every frame, next to ``jrdb`` or ``jrdb-keyframes``; ``mot`` the MOTChallenge rows."""


def check_formats(formats: tuple[str, ...]) -> str | None:
    """Why ``formats`` (some of :data:`FORMATS`) cannot be written together, or None."""
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        return f"expected some of {FORMATS}, got {tuple(formats)!r}"
    if "jrdb" in formats and "jrdb-keyframes" in formats:
        return "jrdb and jrdb-keyframes write the same files (every frame or the key frames): choose one"
    if "jrdb-keyframes" in formats and "columns" not in formats:
        return "jrdb-keyframes needs columns (windows cannot be cut from the key frames alone): add columns"
    if "columns" in formats and not {"jrdb", "jrdb-keyframes"} & set(formats):
        return "columns are written next to the JRDB files: add jrdb-keyframes (or jrdb)"
    return None


def key_frames(frames: np.ndarray) -> np.ndarray:
    """``int64[K]``: the key frames among ``frames`` (multiples of
    :data:`~groupdet.datasets.jrdb.KEY_EVERY` from 15 on), the frames a ``jrdb-keyframes``
    file keeps."""
    f = np.asarray(frames, np.int64)
    return f[(f >= KEY_EVERY) & (f % KEY_EVERY == 0)]


WINDOWS_KINDS = ("world", "camera")
"""Kinds of windows files (``simcrowd generate --formats windows --windows world|camera|both``):
``world``, the ETH/UCY protocol's windows in meters from the simulated ground truth
(:func:`simcrowd.datasets.io.world_samples`); ``camera``, the JRDB protocol's windows on the noisy
tracks with the group of the person behind each track
(:func:`simcrowd.sensors.windows.recording_samples` with ``box_source="detections"``,
``label_detections=True``)."""


def windows_path(root: str | Path, kind: str, sequence: str) -> Path:
    """``ROOT/windows/<kind>/<sequence>.npz``, the windows file of one sequence and kind."""
    if kind not in WINDOWS_KINDS:
        raise ValueError(f"windows kind: expected one of {WINDOWS_KINDS}, got {kind!r}")
    return Path(root) / "windows" / kind / f"{sequence}.npz"


def sequence_files(
    root: str | Path,
    sequence: str,
    formats: tuple[str, ...] = ("jrdb", "mot"),
    windows: tuple[str, ...] = (),
) -> list[Path]:
    """The files ``simcrowd generate`` writes for ``sequence``, in writing order: the
    windows files of the ``windows`` kinds (with ``"windows"`` in ``formats``), then those
    of :func:`write_sequence` (MOT, detections, columns, the labels file last)."""
    root = Path(root)
    out: list[Path] = []
    if "windows" in formats:
        out += [windows_path(root, kind, sequence) for kind in windows]
    if "mot" in formats:
        out += [
            root / "mot" / "gt" / f"{sequence}.txt",
            root / "mot" / "tracks" / f"{sequence}.txt",
        ]
    json = "jrdb" in formats or "jrdb-keyframes" in formats
    if json:
        out.append(detection_path(root, sequence))
    if "columns" in formats:
        out.append(columns_path(root, sequence))
    if json:
        out.append(label_path(root, sequence))
    return out


def _xywh(boxes: np.ndarray) -> np.ndarray:
    """``float64[m, 4]`` ``(x, y, w, h)`` of xyxy pixel boxes, ``w`` and ``h`` rounded to
    :data:`BOX_DECIMALS`."""
    b = np.asarray(boxes, np.float64).reshape(-1, 4)
    return np.stack(
        [
            b[:, 0],
            b[:, 1],
            np.round(b[:, 2] - b[:, 0], BOX_DECIMALS),
            np.round(b[:, 3] - b[:, 1], BOX_DECIMALS),
        ],
        axis=1,
    )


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
    return DetectionTable(
        frames=rec.frames,
        frame=d.frame,
        track_id=d.track_id,
        box_xywh=_xywh(d.boxes),
        score=d.score,
    )


def mot_rows(frame: np.ndarray, ident: np.ndarray, boxes: np.ndarray, conf: np.ndarray) -> str:
    """MOTChallenge text: ``frame,id,bb_left,bb_top,bb_width,bb_height,conf,-1,-1,-1`` per box,
    frames 1-based (``frame + 1``)."""
    b = _xywh(boxes)
    fmt = f"%d,%d,%.{BOX_DECIMALS}f,%.{BOX_DECIMALS}f,%.{BOX_DECIMALS}f,%.{BOX_DECIMALS}f,%.{SCORE_DECIMALS}f,-1,-1,-1\n"
    rows = zip(
        (np.asarray(frame) + 1).tolist(),
        np.asarray(ident).tolist(),
        *(b[:, j].tolist() for j in range(4)),
        np.asarray(conf).tolist(),
    )
    return "".join(fmt % row for row in rows)


def write_sequence(
    rec: Recording, root: str | Path, formats: tuple[str, ...] = ("jrdb", "mot")
) -> list[Path]:
    """Write ``rec`` under ``root`` in ``formats`` (some of :data:`FORMATS`, as
    :func:`check_formats` allows); returns the paths (:func:`sequence_files`).

    Files are written one by one, atomically, the JRDB label file last: a sequence whose
    label file exists is complete. The columns file stores the SHA-256 of the JSON texts
    written next to it.
    """
    why = check_formats(tuple(formats))
    if why is not None:
        raise ValueError(f"formats: {why}")
    paths = sequence_files(root, rec.sequence, formats)
    writers = []
    if "mot" in formats:
        gt, d = rec.gt, rec.detections
        for text in (
            mot_rows(gt.frame, gt.person_id, gt.boxes, np.ones(len(gt))),
            mot_rows(d.frame, d.track_id, d.boxes, d.score),
        ):
            writers.append(lambda path, text=text: atomic_write_text(path, text))
    if "jrdb" in formats or "jrdb-keyframes" in formats or "columns" in formats:
        dets, labels = jrdb_detection_table(rec), jrdb_label_table(rec)
        frames = key_frames(labels.frames) if "jrdb-keyframes" in formats else None
        det_text = jrdb_detections_text(dets, BOX_DECIMALS, SCORE_DECIMALS, frames)
        label_text = jrdb_labels_text(labels, BOX_DECIMALS, frames)
        writers.append(lambda path: atomic_write_text(path, det_text))
        if "columns" in formats:
            writers.append(
                lambda path: write_jrdb_columns(
                    path,
                    labels,
                    dets,
                    box_decimals=BOX_DECIMALS,
                    score_decimals=SCORE_DECIMALS,
                    label_sha256=text_sha256(label_text),
                    detection_sha256=text_sha256(det_text),
                )
            )
        writers.append(lambda path: atomic_write_text(path, label_text))
    for path, write in zip(paths, writers):
        path.parent.mkdir(parents=True, exist_ok=True)
        write(path)
    return paths
