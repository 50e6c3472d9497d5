"""Small groupers of a user's own, for the ``MODULE:CLASS`` model spec and the scenario checks'
tests (``toy_groupers:KeyFrameNeighbours?reach=2``).

None of them is a good detector: :class:`KeyFrameNeighbours` links people whose key-frame
boxes are close (relative to their heights), :class:`EveryoneAlone` and
:class:`EveryoneTogether` are the two obviously broken answers.
"""

from __future__ import annotations

import numpy as np

from groupdet.grouper import GroupPrediction
from groupdet.tracks import TrackWindow


def _prediction(labels: np.ndarray) -> GroupPrediction:
    """Labels renumbered 0..k-1 in order of first appearance, scores 1, no affinity."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return GroupPrediction(
        labels=order[inverse].astype(np.int64), scores=np.ones(len(labels), np.float32)
    )


class EveryoneAlone:
    """Every person a group of one (no ``predict_many``: the registry supplies it)."""

    name = "everyone-alone"

    def predict(self, window: TrackWindow) -> GroupPrediction:
        return _prediction(np.arange(window.n))


class EveryoneTogether:
    """Everyone in the window in one group."""

    name = "everyone-together"

    def predict(self, window: TrackWindow) -> GroupPrediction:
        return _prediction(np.zeros(window.n, np.int64))

    def predict_many(self, windows):
        return [self.predict(w) for w in windows]


class KeyFrameNeighbours:
    """People whose key-frame box centres are within ``reach`` box heights (horizontally,
    the panorama seam ignored), linked transitively.

    Args:
        reach: in units of the mean of the two boxes' heights (> 0).
        label: a name suffix (a text parameter, to test reading strings).
    """

    def __init__(self, reach: float = 1.0, label: str = "", strict: bool = False):
        if not reach > 0:
            raise ValueError(f"reach: expected a number > 0, got {reach}")
        self.reach, self.label, self.strict = reach, label, strict
        self.name = f"key-frame-neighbours{'-' + label if label else ''}"

    def predict(self, window: TrackWindow) -> GroupPrediction:
        b = window.key_boxes.astype(np.float64)
        n = len(b)
        cx, h = (b[:, 0] + b[:, 2]) / 2, b[:, 3] - b[:, 1]
        near = np.abs(cx[:, None] - cx[None, :]) <= self.reach * (h[:, None] + h[None, :]) / 2
        labels = np.arange(n)
        for _ in range(n):  # propagate the smallest label through the links
            labels = np.where(near, labels[None, :], n).min(1)
        return _prediction(labels)

    def predict_many(self, windows):
        return [self.predict(w) for w in windows]


class NoName:
    """Not a Grouper: it can predict but has no name."""

    def predict(self, window: TrackWindow) -> GroupPrediction:
        return _prediction(np.arange(window.n))


class NoPredict:
    """Not a Grouper: a name and nothing else."""

    name = "no-predict"


def not_a_class():
    """A function, not a class."""
    return EveryoneAlone()


class Exploding:
    """A constructor that fails."""

    name = "exploding"

    def __init__(self):
        raise RuntimeError("no weights here")
