"""Scores per person (:mod:`groupdet.scoring`): the group confidence ranks a right group above a
wrong one, the rules that lean on the box score raise the JRDB-Act AP where a false box
outranks a real person under the product rule, and the rule travels through model specs,
checkpoints and recipes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.detector import Detector, checkpoint_for
from groupdet.errors import ConfigError, SpecError
from groupdet.metrics.jrdb import jrdb_group_ap
from groupdet.modelspec import parse_model_spec
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.synthetic import random_walk_windows
from groupdet.recipe import RecipeError, recipe_from_text
from groupdet.scoring import (
    SCORE_RULES,
    group_confidence,
    person_confidence,
    person_scores,
)
from groupdet.tracks import KeyFrameBoxes


def test_group_confidence_ranks_a_right_group_above_a_wrong_one():
    # People 0-1: a tight pair far from everyone (right). People 2-3: as tight, predicted
    # together, but person 3 is as close to person 4 as to 2 (the pair is doubtful).
    a = np.array(
        [
            [1.0, 0.9, 0.1, 0.1, 0.1],
            [0.9, 1.0, 0.1, 0.1, 0.1],
            [0.1, 0.1, 1.0, 0.9, 0.2],
            [0.1, 0.1, 0.9, 1.0, 0.85],
            [0.1, 0.1, 0.2, 0.85, 1.0],
        ]
    )
    labels = np.array([0, 0, 1, 1, 2])
    q = group_confidence(a, labels)
    assert q[0] == q[1] and q[2] == q[3]  # one value per group
    assert q[0] > q[2] + 0.5  # 0.9 x (1 - 0.1) against 0.9 x (1 - 0.85)
    assert q[0] == pytest.approx(0.81) and q[2] == pytest.approx(0.135)
    # The old per-person confidence cannot tell the two pairs apart.
    p = person_confidence(a, labels)
    assert p[0] == pytest.approx(p[2])
    # A person alone is doubted as much as the closest other is likely a mate.
    assert q[4] == pytest.approx(1 - 0.85)
    for rule in ("group", "odds"):
        s = person_scores(rule, a, labels, np.ones(5))
        assert s[0] > s[2], rule


def test_edge_cases_and_ranges():
    assert group_confidence(np.ones((1, 1)), np.array([0])).tolist() == [1.0]
    assert group_confidence(np.zeros((0, 0)), np.zeros(0, np.int64)).shape == (0,)
    rng = np.random.default_rng(0)
    a = rng.random((7, 7))
    labels = np.array([0, 0, 1, 2, 2, 2, 3])
    everyone = np.zeros(7, np.int64)  # nobody outside: the mean pair affinity, symmetrised
    mean_pair = ((a + a.T) / 2)[np.triu_indices(7, 1)].mean()
    assert group_confidence(a, everyone) == pytest.approx(np.full(7, mean_pair))
    for rule in SCORE_RULES:
        s = person_scores(rule, a, labels, rng.random(7))
        assert s.dtype == np.float32 and s.shape == (7,) and (s >= 0).all() and (s <= 1).all()
    box = rng.random(7)
    assert person_scores("box", a, labels, box) == pytest.approx(box)
    assert person_scores("product", a, labels, box) == pytest.approx(
        person_confidence(a, labels) * box
    )
    with pytest.raises(ValueError, match="score rule 'best'"):
        person_scores("best", a, labels, box)


def _frames(rule: str, n: int = 12):
    """``n`` key frames: a walking pair (right, but the model is unsure: affinity 0.55), a
    person alone who stands 0.6-likely with the pair (right to be alone, but doubtful) and a
    false box far from everyone with a low detector score (a ghost); each person's box score
    as a detector gives it."""
    gt, det = [], []
    boxes = np.array([[0, 0, 10, 30], [12, 0, 22, 30], [40, 0, 50, 30], [90, 0, 100, 30]], float)
    for k in range(n):
        gt.append(
            KeyFrameBoxes(
                "seq",
                k,
                boxes[:3].astype(np.float32),
                np.array([0, 0, 1]),
                np.ones(3, np.float32),
                np.arange(3),
            )
        )
        a = np.full((4, 4), 0.02)
        a[0, 1] = a[1, 0] = 0.55
        a[1, 2] = a[2, 1] = 0.6
        np.fill_diagonal(a, 1.0)
        labels = np.array([0, 0, 1, 2])
        box_scores = np.array([0.95, 0.93, 0.95, 0.5])
        det.append(
            KeyFrameBoxes(
                "seq",
                k,
                boxes.astype(np.float32),
                labels,
                person_scores(rule, a, labels, box_scores),
                np.arange(4),
            )
        )
    return gt, det


def test_rules_that_weigh_the_box_raise_the_ap_where_a_ghost_outranks_a_real_person():
    ap = {rule: jrdb_group_ap(*_frames(rule)) for rule in SCORE_RULES}
    # Under the product the ghost (0.98 x 0.5) outranks the real person alone (0.4 x 0.95)
    # in G1: every ghost comes first, G1 precision is 1/2 at every recall.
    assert ap["product"].ap["G1"] == pytest.approx(0.5)
    for rule in ("odds", "box"):
        assert ap[rule].ap["G1"] == pytest.approx(1.0), rule
        assert ap[rule].mAP > ap["product"].mAP + 0.2, rule
    assert ap["odds"].ap["G2"] == ap["product"].ap["G2"] == pytest.approx(1.0)


def test_the_rule_is_a_model_spec_option_a_checkpoint_entry_and_a_recipe_key(tmp_path):
    assert parse_model_spec("pretrained#score=odds").inference().score == "odds"
    assert checkpoint_for("x.pt#linkage#score=box").options.score == "box"
    assert checkpoint_for("x.pt").options.score is None
    for bad, msg in [
        ("x.pt#score=best", "score"),
        ("x.pt#score=box#score=odds", "given twice"),
    ]:
        with pytest.raises(SpecError, match=msg):
            checkpoint_for(bad)
    net = GroupDetectorNet(DetectorConfig())
    old = save_checkpoint(tmp_path / "old.pt", net)
    assert load_checkpoint(old).score == "product"
    new = save_checkpoint(tmp_path / "new.pt", net, score="odds")
    det = Detector.from_checkpoint(load_checkpoint(new))
    assert (
        det.score == "odds"
        and Detector.from_checkpoint(load_checkpoint(new), score="box").score == "box"
    )
    with pytest.raises(ConfigError, match="score"):
        Detector(net, score="best")
    data = "data:\n  train:\n  - ucy:zara01\n  val:\n  - ucy:zara02\n"
    recipe = recipe_from_text(data + "inference:\n  score: box\n")
    assert recipe.inference["score"] == "box" and recipe.checkpoint_entries()["score"] == "box"
    assert recipe_from_text(data).inference["score"] == "product"
    again = recipe_from_text(recipe.to_yaml())
    assert again == recipe
    with pytest.raises(RecipeError, match="inference.score"):
        recipe_from_text(data + "inference:\n  score: best\n", "r.yaml")


def test_detector_scores_follow_the_rule():
    torch.manual_seed(0)
    net = GroupDetectorNet(DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8))
    windows = random_walk_windows(np.random.default_rng(1), 4, (2, 9))
    base = Detector(net).predict_many(windows)
    for rule in SCORE_RULES:
        for w, b, p in zip(windows, base, Detector(net, score=rule).predict_many(windows)):
            np.testing.assert_array_equal(p.labels, b.labels)  # the groups do not change
            expect = person_scores(rule, b.affinity, b.labels, w.key_scores)
            np.testing.assert_allclose(p.scores, expect, rtol=1e-6)
