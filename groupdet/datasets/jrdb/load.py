"""Loading a JRDB-Act root (or one in its format) as detector windows (:func:`load_jrdb`),
from its columns files where they match its JSON files, else from the JSON files."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ...errors import DataError
from ...tracks import BOX_SOURCES, Sample
from .columns import _columns_reader, _read_columns_rows, columns_path, file_sha256
from .files import KEY_EVERY, STRIDE, WINDOW_FRAMES, detection_path, jrdb_sequences
from .labels import read_jrdb_detections, read_jrdb_labels
from .windows import BoxRows, _check_window_params, _detection_rows, _label_rows, window_samples


def _keyframe_json_root(root: Path) -> bool:
    """Whether ``root/manifest.json`` (``simcrowd generate``'s) lists the ``jrdb-keyframes``
    format: its JSON files hold the key frames only, every frame is in the columns files."""
    path = root / "manifest.json"
    if not path.is_file():
        return False
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"{path}: not valid JSON ({exc})") from None
    formats = manifest.get("formats") if isinstance(manifest, dict) else None
    return isinstance(formats, list) and "jrdb-keyframes" in formats


@dataclass(frozen=True)
class _SequenceSource:
    """Where one sequence's boxes come from: its columns file (checked to match its JSON
    files) or its JSON files."""

    name: str
    label_json: Path
    columns: Path | None
    detection_json: Path | None
    columns_have_detections: bool = False  # the columns file's 'has_detections'

    def read(self, box_source: str) -> tuple[BoxRows, BoxRows | None, int]:
        """``(label rows, detection rows or None, last frame)``."""
        want_det = box_source == "detections"
        if self.columns is not None:
            has_det = self.columns_have_detections
            labels, detections, last = _read_columns_rows(self.columns, want_det and has_det)
            if want_det and not has_det:
                detections = _detection_rows(read_jrdb_detections(self.detection_json))
            return labels, detections, last
        labels = read_jrdb_labels(self.label_json)
        detections = (
            _detection_rows(read_jrdb_detections(self.detection_json)) if want_det else None
        )
        return _label_rows(labels), detections, max(labels, default=-1)


def _sources(
    root: str | Path, sequences: list[tuple[str, Path, Path]], box_source: str
) -> list[_SequenceSource]:
    """Each sequence's :class:`_SequenceSource`. A columns file next to the JSON files
    (``<split folder>/columns/<seq>.npz``) is read instead of them when the SHA-256 it
    stores of the label file (and, for ``box_source="detections"``, of the detection file)
    matches the file's bytes; a mismatch is an error, as are a missing detection file that
    is needed and a missing columns file where the root's ``manifest.json`` lists the
    ``jrdb-keyframes`` format (JSON of the key frames only)."""
    out = []
    keyframes_only = _keyframe_json_root(Path(root))
    for name, lpath, d in sequences:
        cpath = columns_path(d, name)
        det_candidates = [detection_path(d, name), detection_path(root, name)]
        det_hits = [c for c in det_candidates if c.is_file()]
        det_json = det_hits[0] if det_hits else None
        if not cpath.is_file():
            if keyframes_only:
                raise DataError(
                    f"{cpath}: columns file not found: {Path(root) / 'manifest.json'} says the JSON files hold the key frames "
                    f"only (--formats jrdb-keyframes), and the windows need every frame, which {cpath.name} holds; "
                    "regenerate the sequence (simcrowd generate resumes an interrupted run)"
                )
            if box_source == "detections" and det_json is None:
                raise DataError(
                    f"{det_candidates[0]}: detection file not found (needed for box_source='detections')"
                )
            out.append(_SequenceSource(name, lpath, None, det_json))
            continue
        head = _columns_reader(cpath, header_only=True)
        checks = [("label_sha256", lpath)]
        has_det = bool(head.scalar("has_detections", "b"))
        if box_source == "detections":
            if not has_det and det_json is None:
                raise DataError(
                    f"{det_candidates[0]}: detection file not found (needed for box_source='detections'; "
                    f"the columns file {cpath} holds no detections)"
                )
            if det_json is not None:
                checks.append(("detection_sha256", det_json))
        for key, json_path in checks:
            stored = str(head.scalar(key, "U"))
            if stored != file_sha256(json_path):
                raise DataError(
                    f"{cpath}: does not match {json_path} (the SHA-256 of that file differs from the one the columns file "
                    f"was written with{'' if stored else ' (none)'}: one of them was changed or replaced); regenerate the "
                    "sequence, or, if the JSON file holds every frame, delete the columns file to read the JSON"
                )
        out.append(_SequenceSource(name, lpath, cpath, det_json, has_det))
    return out


def load_jrdb(
    root: str | Path,
    split: str = "all",
    box_source: str = "gt",
    max_cluster_stat: int | None = None,
    window_frames: int = WINDOW_FRAMES,
    stride: int = STRIDE,
    key_every: int = KEY_EVERY,
    progress: bool = False,
) -> list[Sample]:
    """Load JRDB-Act (or a root in its format) as detector windows; see the module doc.

    Args:
        root: a JRDB-Act root or a folder that directly contains ``labels/``.
        split: ``"all"``, ``"train"``, ``"val"`` or ``"test"``.
        box_source: ``"gt"`` (labelled boxes as input) or ``"detections"`` (the detection files).
        max_cluster_stat: keep GT people with ``cluster_stat <= max_cluster_stat``; None
            keeps all (the authors' code uses 2).
        window_frames: frames per window, key frame included (16).
        stride: frames between window frames (2).
        key_every: frames between key frames; the first key frame is ``key_every`` (15).
        progress: show a tqdm progress bar over sequences.

    Returns:
        Samples sorted by (sequence, key frame) (:func:`window_samples`): ``window``
        ``pixels`` on the 3760 x 480 panorama with ``wrap=True``, ``fps`` 15,
        ``source="jrdb"``; ``gt`` the filtered ground-truth boxes of the key frame (xyxy
        pixels, groups from ``cluster_ID``, scores 1).
    """
    if box_source not in BOX_SOURCES:
        raise ValueError(f"box_source: expected one of {BOX_SOURCES}, got {box_source!r}")
    _check_window_params(window_frames=window_frames, stride=stride, key_every=key_every)
    if max_cluster_stat is not None and (
        isinstance(max_cluster_stat, bool) or not isinstance(max_cluster_stat, int)
    ):
        raise ValueError(f"max_cluster_stat: expected an int or None, got {max_cluster_stat!r}")
    sources = _sources(
        root, jrdb_sequences(root, split), box_source
    )  # every file checked before any is read
    iterator = sources
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(sources, desc="jrdb", unit="seq", disable=None)
    samples: list[Sample] = []
    for src in iterator:
        labels, detections, last_frame = src.read(box_source)
        try:
            samples += window_samples(
                src.name,
                labels,
                detections,
                last_frame=last_frame,
                box_source=box_source,
                max_cluster_stat=max_cluster_stat,
                window_frames=window_frames,
                stride=stride,
                key_every=key_every,
            )
        except (
            ValueError
        ) as exc:  # rows a columns file should not have (the JSON reader catches them itself)
            raise DataError(f"{src.columns or src.label_json}: {exc}") from None
    return samples
