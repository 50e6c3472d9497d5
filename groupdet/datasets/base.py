"""Records shared by every dataset adapter.

An adapter yields :class:`Sample` s: the detector's input (a
:class:`~groupdet.tracks.TrackWindow`) and the ground truth to score it against (a
:class:`KeyFrameBoxes`). With ground-truth boxes as input the two describe the same people;
with detector boxes as input, ``window.groups`` is unknown (-1) and ``gt`` holds the
annotated people of the key frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tracks import TrackWindow

__all__ = ["KeyFrameBoxes", "Sample", "key_frame_boxes"]


@dataclass(frozen=True, eq=False)
class KeyFrameBoxes:
    """The boxes of one key frame with their group ids: a ground truth or a prediction.

    Attributes:
        sequence: sequence (scene) name.
        key_frame: frame index of the key frame.
        boxes: ``float32[m, 4]`` xyxy, in the units of the source (pixels or meters).
        groups: ``int64[m]`` group id per box, non-negative.
        scores: ``float32[m]``: box confidence for predictions, 1 for ground truth.
        person_ids: ``int64[m]`` track ids where known (else -1).
    """

    sequence: str
    key_frame: int
    boxes: np.ndarray
    groups: np.ndarray
    scores: np.ndarray
    person_ids: np.ndarray

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        boxes = np.asarray(self.boxes, np.float32).reshape(-1, 4)
        m = boxes.shape[0]
        groups = np.asarray(self.groups, np.int64).reshape(-1)
        scores = np.asarray(self.scores, np.float32).reshape(-1)
        ids = np.asarray(self.person_ids, np.int64).reshape(-1)
        for name, arr in (("groups", groups), ("scores", scores), ("person_ids", ids)):
            if arr.shape[0] != m:
                raise ValueError(f"KeyFrameBoxes.{name}: expected {m} entries, got {arr.shape[0]}")
        set_(self, "boxes", boxes)
        set_(self, "groups", groups)
        set_(self, "scores", scores)
        set_(self, "person_ids", ids)
        set_(self, "key_frame", int(self.key_frame))

    @property
    def key(self) -> tuple[str, int]:
        return (self.sequence, self.key_frame)

    def __len__(self) -> int:
        return int(self.boxes.shape[0])


def key_frame_boxes(window: TrackWindow, groups: np.ndarray | None = None, scores: np.ndarray | None = None) -> KeyFrameBoxes:
    """The key-frame boxes of ``window`` with ``groups`` (default: the window's labels, with
    unknown labels turned into singletons) and ``scores`` (default: the key-frame box scores)."""
    if groups is None:
        groups = np.asarray(window.groups).copy()
        unknown = groups < 0
        groups[unknown] = groups.max(initial=-1) + 1 + np.arange(int(unknown.sum()))
    return KeyFrameBoxes(
        sequence=window.sequence,
        key_frame=window.key_frame,
        boxes=window.key_boxes,
        groups=groups,
        scores=window.key_scores if scores is None else scores,
        person_ids=window.person_ids,
    )


@dataclass(frozen=True, eq=False)
class Sample:
    """One key frame of a dataset: the detector's input and the ground truth."""

    window: TrackWindow
    gt: KeyFrameBoxes
