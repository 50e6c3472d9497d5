"""``python -m benchmarks.nav_env``: its batched rows and ratio table, and its argument checks."""

from __future__ import annotations

import json

import pytest

from benchmarks import nav_env


def test_batched_rows_carry_ratios_to_the_single_env(tmp_path, capsys):
    out = tmp_path / "nav.json"
    argv = ["--json", str(out), "--steps", "8", "--envs", "1,2", "--batch-workers", "0,2"]
    assert nav_env.main([*argv, "--no-peers", "--grouper", "baseline:proximity"]) == 0
    rows = json.loads(out.read_text())
    batched = [r for r in rows if r.get("batched")]
    assert {(r["observation"], r["envs"], r["workers"]) for r in batched} == {
        (o, e, w) for o in ("ground_truth", "perceived") for e in (1, 2) for w in (0, 2) if w <= e
    }
    for r in batched:
        assert r["steps_per_s"] > 0 and r["vs_single"] > 0 and r["cpu_vs_single"] > 0
        assert r["busiest_cpu_steps_per_s"] >= r["cpu_steps_per_s"]
    assert "batched env against the single env" in capsys.readouterr().out


def test_group_batch_adds_the_perceived_batched_rows_with_the_option(tmp_path, capsys):
    out = tmp_path / "nav.json"
    argv = ["--json", str(out), "--steps", "8", "--envs", "3", "--batch-workers", "0"]
    assert (
        nav_env.main([*argv, "--no-peers", "--grouper", "baseline:proximity", "--group-batch"]) == 0
    )
    rows = [r for r in json.loads(out.read_text()) if r.get("batched")]
    assert [(r["observation"], r.get("group_batch", False)) for r in rows] == [
        ("ground_truth", False),
        ("perceived", False),
        ("perceived", True),
    ]
    assert "perceived (gb)" in capsys.readouterr().out


def test_rows_carry_ratios_to_the_crowdnav_peer(tmp_path, capsys):
    pytest.importorskip("pyrvo")
    out = tmp_path / "nav.json"
    argv = ["--json", str(out), "--steps", "8", "--envs", "2", "--batch-workers", "0"]
    assert nav_env.main([*argv, "--grouper", "baseline:proximity"]) == 0
    rows = json.loads(out.read_text())
    peer = [r for r in rows if r.get("peer") == "crowdnav-orca"][0]
    assert peer["steps_per_s"] > 0 and peer["cpu_steps_per_s"] > 0
    ours = [r for r in rows if "peer" not in r and "cpu_steps_per_s" in r]
    assert len(ours) == 4  # the single env and the batched row, both observations
    for r in ours:
        assert r["cpu_vs_crowdnav"] == round(r["cpu_steps_per_s"] / peer["cpu_steps_per_s"], 2)
        assert r["vs_crowdnav"] > 0
    assert "cpu x crowdnav" in capsys.readouterr().out


@pytest.mark.parametrize("flag", ["--envs", "--batch-workers"])
def test_bad_lists_exit_2_writing_nothing(tmp_path, capsys, flag):
    out = tmp_path / "nav.json"
    assert nav_env.main(["--json", str(out), flag, "1,x"]) == 2
    assert flag in capsys.readouterr().err and not out.exists()


def test_bad_repeat_exits_2_writing_nothing(tmp_path, capsys):
    out = tmp_path / "nav.json"
    assert nav_env.main(["--json", str(out), "--repeat", "0"]) == 2
    assert "--repeat" in capsys.readouterr().err and not out.exists()


def test_repeat_keeps_the_run_with_the_most_cpu_steps():
    runs = iter([(5.0, 10.0), (9.0, 30.0), (7.0, 20.0)])
    assert nav_env._best(3, lambda: next(runs)) == (9.0, 30.0)
