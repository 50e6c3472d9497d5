"""Running a tiny stress plan end to end: the cache (resume, stale cells, a second model
reusing the simulation, Ctrl-C), the results' order and byte-identical files on 1 or 2 workers."""

import csv
import json

import pytest

from simcrowd.robustness.plan import parse_plan
from simcrowd.robustness.run import CSV_COLUMNS, METRICS, plan_jobs, run_stress, write_results

TINY = """name: tiny
scenario: campus
duration: 4
seeds: [0, 1]
noise: clean
axes:
  - {name: miss, description: Missed detections, unit: probability, parameter: sensor.noise.detector.miss_base, levels: [0, 0.6]}
  - {name: density, description: Crowd density, unit: x, parameter: scenario.density, levels: [1, 2]}
  - {name: window, description: Window length, unit: frames, parameter: windows.length, levels: [16, 4]}
"""
MODELS = ["baseline:giou", "baseline:proximity"]


@pytest.fixture(scope="module")
def plan():
    return parse_plan(TINY, "tiny.yaml")


def _run(plan, out, models=MODELS, **kw):
    res = run_stress(plan, models, out, progress=False, **kw)
    write_results(out, plan, models, res.rows)
    return res


def test_cells_share_worlds(plan):
    jobs = plan_jobs(plan)
    # Per seed: one world for the clean cells and the sensor and window axes, one for density x2.
    assert sorted(len(cells) for _, _, cells in jobs) == [1, 1, 5, 5]


def test_end_to_end_results_and_order(plan, tmp_path):
    res = _run(plan, tmp_path)
    assert res.made == 12 and res.reused == 0
    with open(tmp_path / "results.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) - 1 == len(MODELS) * 12 * len(METRICS)
    keys = [
        (
            MODELS.index(r[0]),
            ["miss", "density", "window"].index(r[1]),
            int(r[2]),
            int(r[4]),
            METRICS.index(r[5]),
        )
        for r in rows[1:]
    ]
    assert keys == sorted(keys)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["models"] == MODELS and doc["plan"]["axes"][0]["levels"] == [0.0, 0.6]
    vals = {
        (r["model"], r["axis"], r["level"], r["seed"]): r["value"]
        for r in doc["rows"]
        if r["metric"] == "mAP"
    }
    assert all(v is None or 0 <= v <= 1 for v in vals.values())
    # Every clean cell is the same cell: equal scores on every axis.
    for m in MODELS:
        for s in (0, 1):
            assert vals[m, "miss", 0, s] == vals[m, "density", 0, s] == vals[m, "window", 0, s]
    # 60 % of the boxes missed costs the JRDB AP.
    for m in MODELS:
        assert sum(vals[m, "miss", 1, s] for s in (0, 1)) < sum(
            vals[m, "miss", 0, s] for s in (0, 1)
        )
    assert (tmp_path / "cells" / "miss" / "1" / "0.npz").is_file()


def test_resume_stale_cells_and_a_second_model_reuse_the_cache(plan, tmp_path):
    first = _run(plan, tmp_path, models=MODELS[:1])
    csv1 = (tmp_path / "results.csv").read_bytes()
    again = _run(plan, tmp_path, models=MODELS[:1])
    assert (again.made, again.reused) == (0, 12) and (tmp_path / "results.csv").read_bytes() == csv1
    assert (
        again.seconds.get("detect:baseline:giou", 0.0) == 0.0 and again.seconds["simulate"] == 0.0
    )
    # A second model: no simulation, the first model's scores read back.
    both = _run(plan, tmp_path)
    assert (
        both.made == 0
        and both.seconds["simulate"] == 0.0
        and both.seconds["detect:baseline:giou"] == 0.0
    )
    assert both.seconds["detect:baseline:proximity"] > 0
    # A cell whose marker is gone (an interrupted write) is redone alone.
    (tmp_path / "cells" / "density" / "1" / "1.json").unlink()
    redo = _run(plan, tmp_path)
    assert redo.made == 1 and redo.seconds["simulate"] > 0
    # A changed level makes its cells stale; the others are reused.
    changed = parse_plan(TINY.replace("levels: [0, 0.6]", "levels: [0, 0.3]"), "tiny.yaml")
    res = _run(changed, tmp_path)
    assert (res.made, res.reused) == (2, 10)
    assert first.rows != res.rows[: len(first.rows)]


def test_interrupted_run_keeps_finished_cells(plan, tmp_path):
    def stop(job):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_stress(plan, MODELS[:1], tmp_path, progress=False, on_job=stop)
    kept = sorted(p for p in (tmp_path / "cells").rglob("*.json"))
    assert len(kept) == 5  # the first (largest) job finished
    assert not list(tmp_path.rglob("*.tmp"))
    res = _run(plan, tmp_path, models=MODELS[:1])
    assert (res.made, res.reused) == (7, 5)


def test_one_or_two_workers_write_byte_identical_results(plan, tmp_path):
    _run(plan, tmp_path / "one", workers=1)
    _run(plan, tmp_path / "two", workers=2)
    for name in ("results.csv", "results.json"):
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()
