"""groupdet.blend.Blend: members' affinities averaged and grouped by average linkage; the
``blend:`` model spec."""

import numpy as np
import pytest

from groupdet.blend import Blend
from groupdet.clustering import average_linkage
from groupdet.errors import ConfigError, SpecError
from groupdet.grouper import GroupPrediction, person_confidence
from groupdet.registry import load_grouper
from groupdet.tracks import TrackWindow


class Fixed:
    """A grouper that returns one fixed affinity for any window of its size."""

    def __init__(self, name, affinity):
        self.name, self.affinity = name, np.asarray(affinity, np.float32)

    def predict(self, window):
        n = window.n
        return GroupPrediction(np.arange(n), np.ones(n, np.float32), self.affinity[:n, :n])

    def predict_many(self, windows):
        return [self.predict(w) for w in windows]


def _window(n=3):
    boxes = np.zeros((n, 2, 4), np.float32)
    boxes[:, :, 2:] = 0.6
    boxes[:, :, 0] += np.arange(n)[:, None] * 2.0
    boxes[:, :, 2] += np.arange(n)[:, None] * 2.0
    return TrackWindow(
        boxes, np.ones((n, 2), bool), np.arange(n), np.array([0, 10]), units="meters", fps=2.5
    )


A = [[1.0, 0.8, 0.1], [0.8, 1.0, 0.3], [0.1, 0.3, 1.0]]  # 0 and 1 together, 2 alone
B = [[1.0, 0.3, 0.1], [0.3, 1.0, 0.9], [0.1, 0.9, 1.0]]  # 1 and 2 together, 0 alone


def test_the_blend_is_the_weighted_mean_grouped_at_the_cut():
    w = _window()
    equal = Blend([Fixed("a", A), Fixed("b", B)]).predict(w)
    mean = (np.array(A) + np.array(B)) / 2  # 0-1 .55, 1-2 .60, 0-2 .10
    assert np.allclose(equal.affinity, mean)
    assert equal.labels.tolist() == average_linkage(mean, 0.5).tolist() == [0, 1, 1]
    assert np.allclose(equal.scores, person_confidence(mean, equal.labels))
    # Weights move the answer toward the heavier member, the cut toward fewer merges.
    assert Blend([Fixed("a", A), Fixed("b", B)], weights=[3, 1]).predict(w).labels.tolist() == [
        0,
        0,
        1,
    ]
    assert Blend([Fixed("a", A), Fixed("b", B)], cut=0.7).predict(w).labels.tolist() == [0, 1, 2]
    # predict_many gives what predict gives.
    many = Blend([Fixed("a", A), Fixed("b", B)]).predict_many([w, _window(2)])
    assert many[0].labels.tolist() == equal.labels.tolist() and many[1].labels.tolist() == [0, 0]


def test_bad_blends_are_clear_errors():
    with pytest.raises(ConfigError, match="two or more members"):
        Blend([Fixed("a", A)])
    with pytest.raises(ConfigError, match="one positive weight per member"):
        Blend([Fixed("a", A), Fixed("b", B)], weights=[1, 0])
    with pytest.raises(ConfigError, match=r"cut: expected a number in \(0, 1\)"):
        Blend([Fixed("a", A), Fixed("b", B)], cut=1.0)

    class NoAffinity(Fixed):
        def predict(self, window):
            return GroupPrediction(np.arange(window.n), np.ones(window.n, np.float32), None)

    with pytest.raises(ConfigError, match="member none returns no affinity"):
        Blend([Fixed("a", A), NoAffinity("none", A)]).predict(_window())


def test_blend_spec_builds_its_members():
    g = load_grouper("blend:baseline:proximity?threshold=2.5; baseline:threshold")
    assert isinstance(g, Blend) and [m.name for m in g.members] == [
        "baseline:proximity",
        "baseline:threshold",
    ]
    assert g.members[0].threshold == 2.5 and np.allclose(g.weights, [0.5, 0.5]) and g.cut == 0.5
    w = _window()
    expected = (g.members[0].predict(w).affinity + g.members[1].predict(w).affinity) / 2
    assert np.allclose(g.predict(w).affinity, expected)
    for bad in (
        "blend:baseline:proximity",
        "blend:baseline:proximity;",
        "blend:baseline:giou;blend:x;y",
    ):
        with pytest.raises(SpecError, match="blend"):
            load_grouper(bad)
    with pytest.raises(SpecError, match="unknown baseline|nope"):
        load_grouper("blend:baseline:nope;baseline:giou")
