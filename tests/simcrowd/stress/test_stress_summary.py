"""The summary maths on hand-made rows: curves, AUC, relative drop, the mCE-like score."""

import math

import numpy as np
import pytest

from simcrowd.robustness.plot import bootstrap_band, metric_slug
from simcrowd.robustness.summary import (
    auc,
    curve,
    markdown_tables,
    relative_drop,
    relative_score,
    seed_means,
    summarize,
    summed_error,
)


def _rows(model, axis, per_level, metric="mAP"):
    """per_level: [[value per seed], ...] in level order."""
    return [
        {"model": model, "axis": axis, "level": i, "seed": s, "metric": metric, "value": v}
        for i, vals in enumerate(per_level)
        for s, v in enumerate(vals)
    ]


ROWS = (
    _rows("ref", "a", [[0.8, 0.6], [0.6, 0.4], [0.4, 0.2]])  # curve 0.7, 0.5, 0.3
    + _rows("ref", "b", [[0.9, 0.9], [0.8, 0.8], [0.7, 0.7]])  # curve 0.9, 0.8, 0.7
    + _rows("new", "a", [[0.8, 0.8], [0.7, 0.7], [0.6, 0.6]])  # curve 0.8, 0.7, 0.6
    + _rows(
        "new", "b", [[0.9, None], [0.85, 0.85], [0.8, 0.8]]
    )  # curve 0.9, 0.85, 0.8 (a seed undefined)
)


def test_curve_is_the_mean_over_seeds_per_level_ignoring_undefined_seeds():
    assert curve(ROWS, "ref", "a", "mAP") == pytest.approx([0.7, 0.5, 0.3])
    assert curve(ROWS, "new", "b", "mAP") == pytest.approx([0.9, 0.85, 0.8])
    assert math.isnan(seed_means(_rows("m", "x", [[None, math.nan]]))[("m", "x", "mAP")][0])


def test_auc_drop_and_summed_error_by_hand():
    assert auc([0.7, 0.5, 0.3]) == pytest.approx(0.5)
    assert auc([0.9, math.nan, 0.7]) == pytest.approx(0.8)
    assert relative_drop([0.7, 0.5, 0.3]) == pytest.approx(4 / 7)
    assert relative_drop([0.5, 0.6]) == pytest.approx(-0.2)
    assert math.isnan(relative_drop([0.0, 0.3])) and math.isnan(relative_drop([math.nan, 0.3]))
    assert summed_error([0.7, 0.5, 0.3]) == pytest.approx(0.5 + 0.7)
    assert math.isnan(summed_error([1.0, math.nan]))


def test_relative_score_is_100_for_the_reference_and_averages_error_ratios_over_axes():
    ref = {"a": [0.7, 0.5, 0.3], "b": [0.9, 0.8, 0.7]}
    new = {"a": [0.8, 0.7, 0.6], "b": [0.9, 0.85, 0.8]}
    assert relative_score(ref, ref) == pytest.approx(100.0)
    # a: (0.3 + 0.4) / (0.5 + 0.7) = 0.5833; b: (0.15 + 0.2) / (0.2 + 0.3) = 0.7
    assert relative_score(new, ref) == pytest.approx(100 * (0.7 / 1.2 + 0.35 / 0.5) / 2)
    # An axis the reference makes no error on is left out.
    assert relative_score(
        {"a": [1, 0.5], "c": [1, 0.5]}, {"a": [1, 0.75], "c": [1, 1.0]}
    ) == pytest.approx(200.0)
    assert math.isnan(relative_score({"c": [1, 0.5]}, {"c": [1, 1.0]}))


def test_summarize_and_the_table():
    s = summarize(ROWS, ["ref", "new"], ["a", "b"], ["mAP"])
    assert s["reference"] == "ref"
    new = s["metrics"]["mAP"]["new"]
    assert new["auc"] == pytest.approx({"a": 0.7, "b": 0.85})
    assert new["mean_auc"] == pytest.approx(0.775)
    assert new["drop"]["a"] == pytest.approx(0.25) and new["worst_axis"] == "a"
    assert new["clean"] == pytest.approx(0.85)
    assert s["metrics"]["mAP"]["ref"]["score"] == pytest.approx(100.0)
    assert new["score"] == pytest.approx(100 * (0.7 / 1.2 + 0.35 / 0.5) / 2)
    table = markdown_tables(s, metrics=("mAP",))
    assert "| `new` | 85.0 | 77.5 | 64.2 | a |" in table
    assert "| a | 57.1 | 25.0 |" in table


def test_bootstrap_band_is_seeded_and_brackets_the_mean():
    vals = [0.2, 0.5, 0.6, 0.9]
    a = bootstrap_band(vals, np.random.default_rng(1))
    assert a == bootstrap_band(vals, np.random.default_rng(1))
    assert a[0] < np.mean(vals) < a[1] and 0.2 <= a[0] and a[1] <= 0.9
    assert bootstrap_band([0.4], np.random.default_rng(1)) == (0.4, 0.4)
    assert all(math.isnan(v) for v in bootstrap_band([None], np.random.default_rng(1)))
    assert metric_slug("F1_T2/3") == "F1_T2-3" and metric_slug("AP_G5+") == "AP_G5plus"
