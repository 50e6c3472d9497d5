"""JRDB-Act's file layout: image and frame constants, the official splits, folder names and
the discovery of a root's sequences."""

from __future__ import annotations

import json
import re
from pathlib import Path

from ...errors import DataError

IMAGE_SIZE = (3760, 480)
"""(width, height) of the stitched 360-degree panorama, pixels."""
FPS = 15.0
"""Frame rate of JRDB sequences, frames per second."""
OCCLUSION_TAGS = ("Fully_visible", "Mostly_visible", "Severely_occluded", "Fully_occluded")
"""The ``attributes.occlusion`` values, least occluded first; an occlusion code is an index
into this tuple."""

KEY_EVERY = 15
"""Frames between key frames; the first key frame is frame 15."""
WINDOW_FRAMES = 16
"""Frames per window, the key frame included (2 s at 15 fps with :data:`STRIDE` 2)."""
STRIDE = 2
"""Frames between consecutive window frames."""

TRAIN_SEQUENCES = (
    "bytes-cafe-2019-02-07_0", "clark-center-2019-02-28_0", "clark-center-intersection-2019-02-28_0",
    "cubberly-auditorium-2019-04-22_0", "forbes-cafe-2019-01-22_0", "gates-159-group-meeting-2019-04-03_0",
    "gates-basement-elevators-2019-01-17_1", "gates-to-clark-2019-02-28_1", "hewlett-packard-intersection-2019-01-24_0",
    "huang-basement-2019-01-25_0", "huang-lane-2019-02-12_0", "jordan-hall-2019-04-22_0", "memorial-court-2019-03-16_0",
    "packard-poster-session-2019-03-20_0", "packard-poster-session-2019-03-20_1", "packard-poster-session-2019-03-20_2",
    "stlc-111-2019-04-19_0", "svl-meeting-gates-2-2019-04-08_0", "svl-meeting-gates-2-2019-04-08_1", "tressider-2019-03-16_0",
)  # fmt: skip
VAL_SEQUENCES = (
    "clark-center-2019-02-28_1", "gates-ai-lab-2019-02-08_0", "huang-2-2019-01-25_0", "meyer-green-2019-03-16_0",
    "nvidia-aud-2019-04-18_0", "tressider-2019-03-16_1", "tressider-2019-04-26_2",
)  # fmt: skip
TEST_SEQUENCES = (
    "cubberly-auditorium-2019-04-22_1", "discovery-walk-2019-02-28_0", "discovery-walk-2019-02-28_1",
    "food-trucks-2019-02-12_0", "gates-ai-lab-2019-04-17_0", "gates-basement-elevators-2019-01-17_0", "gates-foyer-2019-01-17_0",
    "gates-to-clark-2019-02-28_0", "hewlett-class-2019-01-23_0", "hewlett-class-2019-01-23_1", "huang-2-2019-01-25_1",
    "huang-intersection-2019-01-22_0", "indoor-coupa-cafe-2019-02-06_0", "lomita-serra-intersection-2019-01-30_0",
    "meyer-green-2019-03-16_1", "nvidia-aud-2019-01-25_0", "nvidia-aud-2019-04-18_1", "nvidia-aud-2019-04-18_2",
    "outdoor-coupa-cafe-2019-02-06_0", "quarry-road-2019-02-28_0", "serra-street-2019-01-30_0", "stlc-111-2019-04-19_1",
    "stlc-111-2019-04-19_2", "tressider-2019-03-16_2", "tressider-2019-04-26_0", "tressider-2019-04-26_1", "tressider-2019-04-26_3",
)  # fmt: skip
SPLITS: dict[str, tuple[str, ...]] = {
    "train": TRAIN_SEQUENCES,
    "val": VAL_SEQUENCES,
    "test": TEST_SEQUENCES,
}
"""Official sequence names per split; ``"all"`` (every sequence of a root) is also accepted."""
SPLIT_DIRS = {
    "train": "train_dataset_with_activity",
    "val": "train_dataset_with_activity",
    "test": "test_dataset_without_labels",
}
"""The folder of a dataset root that holds each split's sequences."""

LABEL_DIRS = ("labels/labels_2d_activity_social_stitched", "labels/labels_2d_stitched")
"""Label folders under a split folder, in order of preference (the simulator writes the last)."""
DETECTION_DIR = "detections/detections_2d_stitched"
"""The detection folder under a split folder."""

_FRAME_KEY = re.compile(r"^(\d+)\.jpg$")
_LABEL_ID = re.compile(r"^[A-Za-z_]+:(\d+)$")


def frame_name(frame: int) -> str:
    """The key of a frame in JRDB files: ``frame_name(123) == "000123.jpg"``."""
    return f"{int(frame):06d}.jpg"


def label_path(root: str | Path, sequence: str, layout: str = "labels_2d_stitched") -> Path:
    """``root/labels/<layout>/<sequence>.json``; ``layout`` is ``"labels_2d_stitched"`` or
    ``"labels_2d_activity_social_stitched"``."""
    if f"labels/{layout}" not in LABEL_DIRS:
        raise ValueError(
            f"layout: expected one of {[d.split('/')[1] for d in LABEL_DIRS]}, got {layout!r}"
        )
    return Path(root) / "labels" / layout / f"{sequence}.json"


def detection_path(root: str | Path, sequence: str) -> Path:
    """``root/detections/detections_2d_stitched/<sequence>.json``."""
    return Path(root) / DETECTION_DIR / f"{sequence}.json"


# ----------------------------------------------------------------------------- discovery
def _label_files(split_dir: Path) -> dict[str, Path]:
    """Sequence name -> its label file in ``split_dir`` (preferring the activity_social layout)."""
    found: dict[str, Path] = {}
    for sub in reversed(LABEL_DIRS):  # later (preferred) layouts overwrite
        d = split_dir / sub
        if d.is_dir():
            for f in d.glob("*.json"):
                found[f.stem] = f
    return found


def missing_sequences(root: str | Path) -> tuple[list[str], int]:
    """The sequences a dataset's ``manifest.json`` lists (``{"sequences": [{"name": ...}]}``,
    what ``simcrowd generate`` writes before it starts) that have no label file in ``root``:
    an interrupted generation. ``([], 0)`` when there is no such manifest.

    Returns:
        ``(missing names in the manifest's order, number of sequences it lists)``.

    Raises:
        DataError: the manifest is not valid JSON or its ``sequences`` entry is malformed.
    """
    root = Path(root)
    path = root / "manifest.json"
    if not path.is_file():
        return [], 0
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"{path}: not valid JSON ({exc})") from None
    listed = manifest.get("sequences") if isinstance(manifest, dict) else None
    if listed is None:
        return [], 0
    if not isinstance(listed, list) or not all(
        isinstance(e, dict) and isinstance(e.get("name"), str) for e in listed
    ):
        raise DataError(f'{path}: sequences: expected a list of {{"name": ...}} entries')
    have = {
        name
        for d in ([root] if (root / "labels").is_dir() else [root / n for n in SPLIT_DIRS.values()])
        if d.is_dir()
        for name in _label_files(d)
    }
    return [e["name"] for e in listed if e["name"] not in have], len(listed)


def jrdb_sequences(root: str | Path, split: str = "all") -> list[tuple[str, Path, Path]]:
    """The sequences of ``split`` in ``root``: sorted ``(name, label file, split folder)``.

    ``root`` is a JRDB-Act root (with ``train_dataset_with_activity/`` and/or
    ``test_dataset_without_labels/``) or a folder that directly contains ``labels/``.
    Raises :class:`DataError` when the root has no label files or a named split's sequences
    are missing."""
    root = Path(root)
    if split not in ("all", *SPLITS):
        raise ValueError(f"split: expected one of {['all', *SPLITS]}, got {split!r}")
    if not root.is_dir():
        raise DataError(f"{root}: not a folder (expected a JRDB-Act root)")
    if (root / "labels").is_dir():
        dirs = [root]
    else:
        names = sorted({SPLIT_DIRS[split]} if split != "all" else set(SPLIT_DIRS.values()))
        dirs = [root / n for n in names if (root / n).is_dir()]
        if not dirs:
            raise DataError(
                f"{root}: not a JRDB-Act root: expected {' or '.join(names)}/ or a labels/ folder "
                f"({' or '.join(LABEL_DIRS)})"
            )
    found: dict[str, tuple[Path, Path]] = {}
    for d in dirs:
        for name, f in _label_files(d).items():
            found.setdefault(name, (f, d))
    if split != "all":
        wanted = SPLITS[split]
        missing = [s for s in wanted if s not in found]
        if missing:
            where = " or ".join(str(d / sub) for d in dirs for sub in LABEL_DIRS)
            raise DataError(
                f"{root}: split {split!r}: {len(missing)} of {len(wanted)} sequences have no label file "
                f"(looked in {where}), e.g. {missing[0]}.json"
                + ("; JRDB-Act test labels are not public" if split == "test" else "")
            )
        found = {s: found[s] for s in wanted}
    if not found:
        raise DataError(
            f"{root}: no label files (expected <sequence>.json in {' or '.join(LABEL_DIRS)})"
        )
    return [(name, f, d) for name, (f, d) in sorted(found.items())]


# ----------------------------------------------------------------------------- windows
