"""benchmarks/nav_perception.py: its cells, argument checks and one tiny run."""

from __future__ import annotations

import json

import pytest

from benchmarks import nav_perception as bench


def test_cells_swap_one_part_at_a_time():
    names = [n for n, _ in bench.cells("baseline:proximity")]
    assert names[:2] == ["ground_truth", "perceived"]
    assert names[2:] == [f"true {p}" for p in bench.PARTS]
    for name, kw in bench.cells("baseline:proximity")[2:]:
        assert kw["perceived_truth"] == (name[5:],) and kw["observation"] == "perceived"
    assert "circle-crossing" in bench.shipped_scenes() and "plaza" in bench.shipped_scenes()


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--episodes", "0"], "--episodes"),
        (["--scenario", "nowhere"], "--scenario nowhere"),
        (["--policy", "teleport"], "--policy teleport"),
        (["--workers", "0"], "--workers"),
        (["--cell", "true colour"], "--cell true colour"),
    ],
)
def test_bad_arguments_exit_2(argv, msg, capsys):
    assert bench.main(argv) == 2
    assert msg in capsys.readouterr().err


def test_bad_output_path_exits_2_before_any_episode(tmp_path, capsys):
    assert bench.main(["--json", str(tmp_path / "no" / "out.json")]) == 2
    assert "--json" in capsys.readouterr().err


def test_one_episode_per_cell(tmp_path, capsys):
    out = tmp_path / "cost.json"
    argv = ["--episodes", "1", "--scenario", "circle-crossing", "--policy", "group-sf"]
    assert bench.main([*argv, "--grouper", "baseline:proximity", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert [r["cell"] for r in rows] == [n for n, _ in bench.cells("x")]
    assert all(r["episodes"] == 1 and set(bench.OUTCOMES) <= set(r) for r in rows)
    assert "perception costs" in capsys.readouterr().out
