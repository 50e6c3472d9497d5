"""``python -m benchmarks.faulted_validation``: the three readings of a validation stream, one
small run, bad arguments refused before any work."""

import json

import numpy as np
import pytest

from benchmarks import faulted_validation as fv
from groupdet.nn.synthetic import random_walk_windows


def test_the_readings_cut_and_switch_and_keep_each_key_frame():
    windows = random_walk_windows(np.random.default_rng(2), 12, (3, 9))
    cells = fv.readings(windows, frames=4, switches=3, seed=0)
    assert cells["full"] == windows
    for w, s in zip(windows, cells["short"]):
        assert s.T == min(4, w.T) and s.n == w.n
        np.testing.assert_array_equal(s.boxes, w.boxes[:, -s.T :])
    moved = 0
    for w, s in zip(windows, cells["switched"]):
        np.testing.assert_array_equal(s.boxes[:, -1], w.boxes[:, -1])
        np.testing.assert_array_equal(s.groups, w.groups)
        moved += not np.array_equal(np.nan_to_num(s.boxes), np.nan_to_num(w.boxes))
    assert moved >= len(windows) // 2
    again = fv.readings(windows, frames=4, switches=3, seed=0)["switched"]
    assert all(
        np.array_equal(a.boxes, b.boxes, equal_nan=True) for a, b in zip(again, cells["switched"])
    )


def test_a_small_run_scores_every_model_on_every_reading(tmp_path, capsys):
    out = tmp_path / "f.json"
    data = "sim:shipped,families?view=world&windows=6&workers=1"
    argv = ["--model", "baseline:proximity", "--model", "baseline:threshold", "--data", data]
    assert fv.main(argv + ["--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert list(report) == [data]
    for row in report[data].values():
        assert set(row) == set(fv.READINGS) and all(0 <= v <= 1 for v in row.values())
    assert "switched" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--model", "baseline:proximity", "--frames", "0"], "--frames"),
        (["--model", "baseline:proximity", "--switches", "0"], "--switches"),
        (["--model", "nope"], "nope"),
        (["--model", "baseline:proximity", "--json", "/no/such/dir/f.json"], "--json"),
    ],
)
def test_bad_arguments_exit_2_before_any_work(argv, message, capsys):
    assert fv.main(argv) == 2
    assert message in capsys.readouterr().err
