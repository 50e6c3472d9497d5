"""``simcrowd nav-eval``: aggregation and table as pure functions on hand-made metric records,
argument checks, and (with the environment) a short end-to-end run."""

from __future__ import annotations

import json
import math

import pytest
from interruptible import SIGINT_DEFAULT

from simcrowd.cli import main
from simcrowd.nav.evaluate import _chunks, aggregate, check_policy_spec, summary_table, to_jsonable
from simcrowd.nav.policies import PolicyError


def rec(success, collision, ttg, cut, **kw):
    return {
        "success": success,
        "collision": collision,
        "timeout": not (success or collision),
        "time_to_goal": ttg,
        "cut_throughs": cut,
        "path_length": 8.0,
        **kw,
    }


RECORDS = [
    rec(True, False, 10.0, 0),
    rec(True, False, 12.0, 2),
    rec(False, True, math.nan, 1),
    rec(False, False, None, 1),
]


def test_aggregate_gives_rates_for_outcomes_and_mean_std_for_the_rest():
    s = aggregate(RECORDS)
    assert s["episodes"] == {"n": 4}
    assert s["success"] == {"rate": 0.5, "count": 2, "n": 4}
    assert s["collision"] == {"rate": 0.25, "count": 1, "n": 4}
    assert s["timeout"]["count"] == 1
    # time to goal only where defined (NaN and None left out)
    assert s["time_to_goal"] == {"mean": 11.0, "std": 1.0, "n": 2}
    assert s["cut_throughs"]["mean"] == 1.0 and s["cut_throughs"]["std"] == pytest.approx(
        math.sqrt(0.5)
    )
    assert "jerk" not in s  # absent from every record


def test_aggregate_of_nothing_defined_is_nan_with_n_0():
    s = aggregate([{"time_to_goal": None, "success": False}])
    assert s["time_to_goal"]["n"] == 0 and math.isnan(s["time_to_goal"]["mean"])


def test_the_table_has_a_row_per_metric_and_a_column_per_policy():
    t = summary_table({"straight": aggregate(RECORDS), "mpc": aggregate(RECORDS[:2])})
    lines = t.splitlines()
    assert lines[0] == "| metric | straight | mpc |"
    row = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[2:-1]] for ln in lines[2:]}
    assert row["success"] == ["50% (2/4)", "100% (2/2)"]
    assert row["time_to_goal (s)"] == ["11 ± 1 (n=2)", "11 ± 1"]
    assert row["episodes"] == ["4", "2"]
    assert list(row)[:3] == ["success", "collision", "timeout"]


def test_json_has_no_nan():
    assert json.dumps(to_jsonable(aggregate(RECORDS)), allow_nan=False)


def test_seed_chunks_cover_every_seed_once_in_order():
    assert _chunks(list(range(7)), 3) == [[0, 1, 2], [3, 4, 5], [6]]
    assert _chunks([0, 1], 8) == [[0], [1]]


def test_policy_specs_are_checked():
    for good in (
        "random",
        "straight",
        "social-force",
        "group-sf",
        "mpc",
        "simcrowd.nav.policies:SamplingMPC",
    ):
        check_policy_spec(good)
    with pytest.raises(PolicyError, match="unknown policy; expected one of random, straight"):
        check_policy_spec("greedy")
    with pytest.raises(PolicyError, match="cannot import Nope"):
        check_policy_spec("simcrowd.nav.policies:Nope")
    with pytest.raises(PolicyError, match="has no act"):
        check_policy_spec("simcrowd.nav.policies:NavObservation")
    with pytest.raises(PolicyError, match="no model file"):
        check_policy_spec("sb3:/nonexistent/model.zip")


def test_policy_specs_take_constructor_parameters():
    from simcrowd.nav.env import GroupNavEnv
    from simcrowd.nav.evaluate import load_policy, split_policy_params

    assert split_policy_params("mpc?goal_ends=false&horizon=1.5&cost_to_go=depth") == (
        "mpc",
        {"goal_ends": False, "horizon": 1.5, "cost_to_go": "depth"},
    )
    env = GroupNavEnv(scenario="circle-crossing")
    p = load_policy("mpc?goal_ends=false&horizon=1.5", env, seed=0)
    assert (p.goal_ends, p.horizon, p.people_see_robot) == (False, 1.5, False)  # env still read
    q = load_policy("simcrowd.nav.policies:SamplingMPC?standing_margin=0.5", env, seed=0)
    assert q.standing_margin == 0.5 and load_policy("mpc", env, seed=0).goal_ends
    with pytest.raises(PolicyError, match="unknown parameter 'goal_end'; did you mean 'goal_ends'"):
        check_policy_spec("mpc?goal_end=false")
    with pytest.raises(PolicyError, match="standing_margin must be in"):
        check_policy_spec("mpc?standing_margin=2")
    with pytest.raises(PolicyError, match="expected KEY=VALUE"):
        check_policy_spec("mpc?horizon")
    with pytest.raises(PolicyError, match="given twice"):
        check_policy_spec("mpc?horizon=1&horizon=2")
    with pytest.raises(PolicyError, match="not a trained model"):
        check_policy_spec("learned?seed=1")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--policy", "greedy"], "unknown policy"),
        (["--policy", "mpc?horizn=2"], "unknown parameter 'horizn'; did you mean 'horizon'"),
        (["--policy", "mpc", "--policy", "mpc"], "--policy mpc given twice"),
        (["--policy", "mpc", "--episodes", "0"], "--episodes: expected an integer >= 1"),
        (["--policy", "mpc", "--workers", "0"], "--workers: expected an integer >= 1"),
        (["--policy", "mpc", "--seed", "-1"], "--seed: expected an integer >= 0"),
        (
            ["--policy", "mpc", "--json", "/nonexistent/x.json"],
            "folder /nonexistent does not exist",
        ),
    ],
)
def test_bad_arguments_exit_2_before_any_work(argv, message, tmp_path, capsys):
    base = {"--scenario": "nav-plaza", "--episodes": "1", "--json": str(tmp_path / "r.json")}
    for i in range(0, len(argv), 2):
        base.pop(argv[i], None) if argv[i] != "--policy" else None
    args = ["nav-eval", *argv] + [x for k, v in base.items() for x in (k, v)]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


# --- end to end, on the environment (short episodes) --------------------------------------


def test_nav_eval_runs_the_policies_on_the_same_seeds_and_writes_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert (
        main(
            [
                "nav-eval",
                "--policy",
                "straight",
                "--policy",
                "group-sf",
                "--policy",
                "simcrowd.nav.policies:SamplingMPC",
                "--scenario",
                "plaza",
                "--episodes",
                "2",
                "--seed",
                "3",
                "--robot",
                "unicycle",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    assert table.startswith("| metric | straight | group-sf | simcrowd.nav.policies:SamplingMPC |")
    doc = json.loads(out.read_text())
    assert doc["seeds"] == [3, 4] and doc["options"]["robot"] == "unicycle"
    for p in doc["policies"].values():
        assert [e["seed"] for e in p["episodes"]] == [3, 4]
        assert p["summary"]["episodes"]["n"] == 2 and "cut_throughs" in p["summary"]


def test_workers_do_not_change_the_results():
    from simcrowd.nav.evaluate import evaluate

    kw = {
        "scenario": "plaza",
        "observation": "ground_truth",
        "robot": "holonomic",
        "discrete": True,
    }
    one = evaluate(["social-force"], kw, 2, 0, workers=1)
    two = evaluate(["social-force"], kw, 2, 0, workers=2)
    assert one == two


def test_an_unknown_scenario_exits_2(tmp_path, capsys):
    assert (
        main(
            [
                "nav-eval",
                "--policy",
                "straight",
                "--scenario",
                "nowhere",
                "--episodes",
                "1",
                "--json",
                str(tmp_path / "r.json"),
            ]
        )
        == 2
    )
    assert "nowhere" in capsys.readouterr().err


def test_a_config_file_sets_the_environment_and_flags_replace_its_values(tmp_path, capsys):
    cfg = tmp_path / "nav.yaml"
    cfg.write_text("scenario: crossing\nrobot: unicycle\nmax_humans: 6\nreward: {progress: 2.0}\n")
    out = tmp_path / "r.json"
    argv = ["nav-eval", "--policy", "straight", "--episodes", "1", "--config", str(cfg)]
    assert main([*argv, "--observation", "ground_truth", "--json", str(out)]) == 0
    opts = json.loads(out.read_text())["options"]
    assert opts["scenario"] == "crossing" and opts["robot"] == "unicycle"
    assert opts["max_humans"] == 6 and opts["reward"]["progress"] == 2.0
    assert main([*argv, "--robot", "holonomic", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["options"]["robot"] == "holonomic"
    capsys.readouterr()
    cfg.write_text("scenario: crossing\nmax_humas: 6\n")
    out.unlink()
    assert main([*argv, "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1
        and "nav.yaml:2: max_humas: unknown key 'max_humas'; did you mean 'max_humans'?" in err[0]
    )
    assert main([*argv[:-1], str(tmp_path / "none.yaml"), "--json", str(out)]) == 2
    assert "--config " in capsys.readouterr().err and not out.exists()
    assert main(["nav-eval", "--policy", "straight", "--episodes", "1", "--json", str(out)]) == 2
    assert "--scenario: required" in capsys.readouterr().err


def test_ctrl_c_stops_nav_eval_with_two_workers_at_once(tmp_path):
    """SIGINT to the command while two workers run episodes: it returns within seconds
    (the workers are terminated, not waited for), writes no JSON and leaves no process."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "nav.json"
    code = "import sys; from simcrowd.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["nav-eval", "--policy", "mpc", "--scenario", "plaza", "--episodes", "400"]
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *argv, "--workers", "2", "--json", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **SIGINT_DEFAULT,
    )
    time.sleep(6.0)  # the workers are in their episodes
    assert proc.poll() is None, proc.communicate()
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError("still running 30 s after Ctrl-C") from None
    took = time.monotonic() - t0
    assert proc.returncode == 130, err
    assert took < 5.0, f"stopped {took:.1f} s after Ctrl-C"
    assert not out.exists() and not list(tmp_path.glob(".*.tmp"))
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError("processes of the command still running")
