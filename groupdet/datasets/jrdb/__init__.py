"""JRDB-Act: label and detection files of the stitched panorama, and detector windows.

The one implementation of the format in the project (``docs/jrdb-act.md`` describes it):
folder names, occlusion tags, the reader, the writer, the ground-truth filter and the
window builder. :func:`load_jrdb` reads a dataset root; the simulator writes its sequences
with :func:`write_jrdb_labels` / :func:`write_jrdb_detections` and builds the same windows
in memory with :func:`window_samples`.

The package, one concept a module (every name below is importable from it):

- :mod:`~groupdet.datasets.jrdb.files`: image and frame constants, the official splits,
  folder names and the discovery of a root's sequences;
- :mod:`~groupdet.datasets.jrdb.labels`: the label and detection records, their reader and
  their column tables;
- :mod:`~groupdet.datasets.jrdb.writer`: the text of label and detection files, written
  atomically;
- :mod:`~groupdet.datasets.jrdb.columns`: the columns files (``columns/<seq>.npz``);
- :mod:`~groupdet.datasets.jrdb.windows`: the ground-truth filter and the window builder;
- :mod:`~groupdet.datasets.jrdb.load`: a dataset root read as windows;
- :mod:`~groupdet.datasets.jrdb.toolkit`: the JRDB toolkit's exchange files
  (``gt_group.txt`` / ``det_group.txt``).

Layout: a dataset root holds ``train_dataset_with_activity/`` (train and val sequences) and
``test_dataset_without_labels/`` (test sequences); each of these holds, per sequence,

- ``labels/labels_2d_activity_social_stitched/<seq>.json`` (newer releases) or
  ``labels/labels_2d_stitched/<seq>.json``: ``{"labels": {"000000.jpg": [person, ...]}}``.
  When both exist, the ``activity_social`` file is read (it carries the group fields).
- ``detections/detections_2d_stitched/<seq>.json``:
  ``{"detections": {"000000.jpg": [{"box", "score", "label_id": "person:<int>"}]}}``
  (looked up in the split folder first, then under the dataset root).

- ``columns/<seq>.npz`` (optional, :func:`write_jrdb_columns`): every frame of the labels and
  detections as compact columns with the exact numbers of the JSON files and their SHA-256;
  read instead of the JSON when the hashes match the JSON files' bytes (a mismatch is an
  error), with the same samples. ``simcrowd generate`` writes it by default, next to JSON
  files of the key frames only (its ``manifest.json`` lists ``jrdb-keyframes``).

A root that directly contains ``labels/`` (and ``detections/``), with any sequence names, is
read too; the simulator writes such roots. Split ``"all"`` means every sequence found; a named
split (``train``, ``val``, ``test``) selects the sequences of :data:`SPLITS` (the official
20 / 7 / 27), which must all be there.

Windows (as in the paper): key frames every :data:`KEY_EVERY` = 15 frames from frame 15 up
to the last frame of the label file; a window has the :data:`WINDOW_FRAMES` = 16 frames
``k - 30, k - 28, ..., k`` (:data:`STRIDE` = 2); frames before 0 are part of ``frames`` but
nobody is present there. The panorama is 3760 x 480 pixels, wraps around in x, 15 fps.

Ground truth of a key frame (:func:`gt_mask`): the people with ``no_eval`` false, a box fully
inside the image (``x >= 0, x + w <= 3760, y >= 0, y + h <= 480, w > 0, h > 0``) and, if
``max_cluster_stat`` is set, ``cluster_stat <= max_cluster_stat`` (the authors' code drops
value 3, i.e. ``max_cluster_stat=2``; the toolkit calls values > 2 difficult; default
``None`` keeps all). Their groups are their ``social_group.cluster_ID`` at the key frame,
renumbered 0, 1, ... in person-id order.

Input boxes:

- ``box_source="gt"``: the nodes are the ground-truth people of the key frame; their tracks are
  all their labelled boxes in the window (by ``label_id``; other frames are not filtered).
- ``box_source="detections"``: the nodes are the detections at the key frame, tracks by the
  detection ``label_id`` (``"person:<int>"``), ``groups`` -1, ``scores`` the detection scores;
  the sample's ``gt`` is the ground truth of the key frame.

Boxes with ``w <= 0`` or ``h <= 0`` are read (they are not a format error) but treated as
absent in tracks. A box across the panorama seam (``x + w > 3760`` or ``x < 0``) is kept in
the input tracks as one unclipped box ``[x, y, x + w, y + h]`` (valid xyxy, x2 > x1): the
window has ``wrap=True`` and the wrap-aware track distance compares circular centres, so the
box keeps its true extent. The toolkit's exchange files need such boxes clipped
(:mod:`groupdet.datasets.jrdb.toolkit`).
"""

from __future__ import annotations

from .columns import (
    COLUMNS_DIR,
    COLUMNS_FORMAT,
    COLUMNS_VERSION,
    JRDBColumns,
    columns_path,
    file_sha256,
    read_jrdb_columns,
    text_sha256,
    write_jrdb_columns,
)
from .files import (
    DETECTION_DIR,
    FPS,
    IMAGE_SIZE,
    KEY_EVERY,
    LABEL_DIRS,
    OCCLUSION_TAGS,
    SPLIT_DIRS,
    SPLITS,
    STRIDE,
    TEST_SEQUENCES,
    TRAIN_SEQUENCES,
    VAL_SEQUENCES,
    WINDOW_FRAMES,
    detection_path,
    frame_name,
    jrdb_sequences,
    label_path,
    missing_sequences,
)
from .labels import (
    DetectionTable,
    JRDBDetection,
    JRDBPerson,
    LabelTable,
    read_jrdb_detections,
    read_jrdb_labels,
)
from .load import load_jrdb
from .windows import BoxRows, gt_mask, inside_image, window_samples
from .writer import (
    jrdb_detections_text,
    jrdb_labels_text,
    write_jrdb_detections,
    write_jrdb_labels,
)

__all__ = [
    "missing_sequences",
    "IMAGE_SIZE",
    "FPS",
    "OCCLUSION_TAGS",
    "KEY_EVERY",
    "WINDOW_FRAMES",
    "STRIDE",
    "TRAIN_SEQUENCES",
    "VAL_SEQUENCES",
    "TEST_SEQUENCES",
    "SPLITS",
    "SPLIT_DIRS",
    "LABEL_DIRS",
    "DETECTION_DIR",
    "JRDBPerson",
    "JRDBDetection",
    "LabelTable",
    "DetectionTable",
    "BoxRows",
    "read_jrdb_labels",
    "read_jrdb_detections",
    "write_jrdb_labels",
    "write_jrdb_detections",
    "jrdb_labels_text",
    "jrdb_detections_text",
    "COLUMNS_DIR",
    "COLUMNS_FORMAT",
    "COLUMNS_VERSION",
    "JRDBColumns",
    "columns_path",
    "write_jrdb_columns",
    "read_jrdb_columns",
    "file_sha256",
    "text_sha256",
    "label_path",
    "detection_path",
    "jrdb_sequences",
    "inside_image",
    "gt_mask",
    "window_samples",
    "load_jrdb",
    "frame_name",
]
