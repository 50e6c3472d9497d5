"""What a sensor records: ground-truth boxes, the tracker's boxes, and the sequence.

The two long tables (one row per box) that :func:`simcrowd.sensors.pipeline.sense`
returns in a :class:`Recording` and that the writers (:mod:`simcrowd.datasets.dataset`) and the
window builder (:mod:`simcrowd.sensors.windows`) read. Boxes are xyxy pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import SensorConfig

__all__ = ["GroundTruthBoxes", "DetectionBoxes", "Recording"]


@dataclass(frozen=True, eq=False)
class GroundTruthBoxes:
    """Every reported person at every frame: one row per box (m rows, sorted by frame, person).

    Attributes:
        frame: ``int64[m]`` frame index.
        person_id: ``int64[m]`` the simulated person's id.
        boxes: ``float64[m, 4]`` xyxy pixels, clipped to the image (panorama: ``x1`` in
            ``[0, W)``, ``x2`` may exceed ``W`` across the seam).
        group: ``int64[m]`` social group id, -1 for a person alone.
        visible: ``float64[m]`` fraction of the in-image box not occluded.
        in_image: ``float64[m]`` fraction of the full box inside the image.
        occlusion: ``int8[m]`` index into :data:`~simcrowd.sensors.visibility.OCCLUSION_TAGS`.
        truncated: ``bool[m]``.
        range: ``float64[m]`` meters from the camera (0 for an overhead camera).
        speed: ``float64[m]`` m/s.
    """

    frame: np.ndarray
    person_id: np.ndarray
    boxes: np.ndarray
    group: np.ndarray
    visible: np.ndarray
    in_image: np.ndarray
    occlusion: np.ndarray
    truncated: np.ndarray
    range: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return int(self.frame.shape[0])


@dataclass(frozen=True, eq=False)
class DetectionBoxes:
    """The tracker's output: one row per reported box (m rows, sorted by frame).

    Attributes:
        frame: ``int64[m]`` frame index.
        track_id: ``int64[m]`` the tracker's id (>= 1).
        boxes: ``float64[m, 4]`` xyxy pixels (same conventions as the ground truth).
        score: ``float64[m]`` confidence in [0.01, 1].
        person_id: ``int64[m]`` the true person behind the box, -1 for a false positive.
    """

    frame: np.ndarray
    track_id: np.ndarray
    boxes: np.ndarray
    score: np.ndarray
    person_id: np.ndarray

    def __len__(self) -> int:
        return int(self.frame.shape[0])


@dataclass(frozen=True, eq=False)
class Recording:
    """A sensed sequence.

    Attributes:
        sequence: sequence name.
        frames: ``int64[F]`` every frame index of the sequence, increasing.
        fps: output frame rate (frames per second).
        image_size: ``(W, H)`` pixels.
        wrap: whether x wraps around at ``W``.
        gt: ground-truth boxes of the people the camera reports.
        detections: the noisy tracker output.
        config: the sensor configuration that made it.
    """

    sequence: str
    frames: np.ndarray
    fps: float
    image_size: tuple[int, int]
    wrap: bool
    gt: GroundTruthBoxes
    detections: DetectionBoxes
    config: SensorConfig
