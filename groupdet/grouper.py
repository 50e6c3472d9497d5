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

from .scoring import SCORE_RULES, group_confidence, person_confidence, person_scores
from .tracks import TrackWindow

__all__ = [
    "GroupPrediction",
    "Grouper",
    "SCORE_RULES",
    "person_confidence",
    "group_confidence",
    "person_scores",
]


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
