"""What every group detector returns, and the interface it implements.

Baselines (:mod:`groupdet.baselines`) and the learned model both implement
:class:`Grouper`; :func:`groupdet.registry.load_grouper` turns a spec string such as
``baseline:giou`` or ``pretrained`` into one.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .tracks import TrackWindow

__all__ = ["GroupPrediction", "Grouper", "person_confidence"]


@dataclass(frozen=True, eq=False)
class GroupPrediction:
    """Groups predicted for one window.

    Attributes:
        labels: ``int64[n]`` group label per person, 0..k-1 in order of first appearance.
        scores: ``float32[n]`` confidence per person in [0, 1] (written to the JRDB-Act
            toolkit's det file as the box score); each detector documents its definition.
        affinity: ``float32[n, n]`` pairwise same-group affinity in [0, 1], or None.
    """

    labels: np.ndarray
    scores: np.ndarray
    affinity: np.ndarray | None = None

    @property
    def num_groups(self) -> int:
        return int(self.labels.max()) + 1 if self.labels.size else 0


@runtime_checkable
class Grouper(Protocol):
    """A social group detector: track windows in, group predictions out."""

    name: str

    def predict(self, window: TrackWindow) -> GroupPrediction:
        """Groups for one window."""
        ...

    def predict_many(self, windows: Iterable[TrackWindow]) -> list[GroupPrediction]:
        """Groups for many windows (may batch internally); same results as ``predict``."""
        ...


def person_confidence(affinity: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Grouping confidence per person, the score every detector writes to the toolkit files.

    For a member of a predicted group of two or more: the mean affinity to the other members
    of its group; for a person predicted alone: one minus its largest affinity to anyone
    else; 1 in a window of one person. It reads "how sure is the detector that this person
    belongs exactly where it was put".

    Args:
        affinity: ``float[n, n]`` same-group affinity in [0, 1].
        labels: ``int64[n]`` predicted groups.

    Returns:
        ``float32[n]`` in [0, 1].
    """
    n = len(labels)
    if n <= 1:
        return np.ones(n, np.float32)
    a = np.asarray(affinity, np.float64).copy()
    np.fill_diagonal(a, 0.0)
    same = labels[:, None] == labels[None, :]
    np.fill_diagonal(same, False)
    mates = same.sum(1)
    cohesion = (a * same).sum(1) / np.maximum(mates, 1)
    alone = 1.0 - a.max(1)
    return np.clip(np.where(mates > 0, cohesion, alone), 0.0, 1.0).astype(np.float32)
