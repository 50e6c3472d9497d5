"""The oracle planner (``--policy oracle``): it plans against the simulation's own future."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from simcrowd.cli import main
from simcrowd.nav.env import GroupNavEnv
from simcrowd.nav.evaluate import check_policy_spec, load_policy, run_episodes
from simcrowd.nav.oracle import OraclePlanner, clone_simulation
from simcrowd.nav.policies import PolicyError


def _env(scene="crossing", seed=4, steps=6):
    env = GroupNavEnv(scenario=scene)
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        obs, *_ = env.step(np.array([0.6, 0.0], np.float32))
    return env, obs


def test_a_cloned_simulation_steps_as_the_original():
    env, _ = _env()
    copy = clone_simulation(env.sim)
    for _ in range(12):
        env.sim.step()
        copy.step()
    assert env.sim.n == copy.n
    np.testing.assert_array_equal(env.sim.people.position, copy.people.position)
    np.testing.assert_array_equal(env.sim.people.velocity, copy.people.velocity)


def test_the_future_is_what_happens_when_the_robot_holds_its_action():
    env, _ = _env()
    oracle = OraclePlanner.from_env(env, seed=0, horizon=1.0)
    action = np.array([0.8, 0.0])  # straight ahead: the same world velocity every step
    future = oracle.future(action)
    assert len(future) == 4 * env.substeps
    x0, y0 = env._robot_xy()
    c, s = math.cos(env.yaw), math.sin(env.yaw)
    for k in range(4):
        env.step(action.astype(np.float32))
        local = (env.sim.people.position - [x0, y0]) @ np.array([[c, -s], [s, c]])
        q, r = future[(k + 1) * env.substeps - 1]
        np.testing.assert_allclose(q, local, atol=1e-9)
        np.testing.assert_array_equal(r, env.sim.people.radius)


def test_nav_eval_runs_the_oracle_and_it_is_deterministic(tmp_path):
    check_policy_spec("oracle")
    kwargs = {"scenario": "courtyard", "time_limit": 6.0}
    a = run_episodes("oracle", kwargs, [3, 4])
    assert a == run_episodes("oracle", kwargs, [3, 4])
    js = tmp_path / "eval.json"
    argv = ["nav-eval", "--policy", "oracle", "--scenario", "courtyard", "--episodes", "1"]
    assert main([*argv, "--json", str(js)]) == 0
    assert json.loads(js.read_text())["policies"]["oracle"]["summary"]["episodes"]["n"] == 1


def test_the_oracle_avoids_a_collision_that_mpc_does_not_see_coming():
    # corridor, seed 5119 (the first of 5000 .. on which mpc collides within 12 s): mpc, which
    # takes people at constant velocity, collides; the oracle does not
    kwargs = {"scenario": "corridor", "time_limit": 12.0}
    assert run_episodes("mpc", kwargs, [5119])[0]["collision"]
    assert not run_episodes("oracle", kwargs, [5119])[0]["collision"]


def test_the_oracle_refuses_a_discrete_action_space():
    env = GroupNavEnv(scenario="courtyard", discrete=True)
    with pytest.raises(PolicyError, match="Discrete"):
        load_policy("oracle", env)
    with pytest.raises(PolicyError, match="verify"):
        OraclePlanner(env, verify=0)


def test_nothing_after_a_rollout_reaches_the_goal_costs_as_for_mpc():
    # goal_ends (mpc's, and so the oracle's): a person standing where a rollout passes after
    # the robot reached the goal costs nothing, and the bounds there are no wall
    env, obs = _env()
    oracle = OraclePlanner.from_env(env, seed=0, horizon=1.0)
    p = np.array([[[0.1 * (k + 1), 0.0] for k in range(8)]])  # one rollout, 8 points
    person = [(np.array([[0.8, 0.0]]), np.array([0.25]))] * 8  # on the rollout's 8th point
    alive = np.ones((1, 8))
    assert oracle._people_costs(p, 0.3, person, alive)[0] >= oracle.w_collision
    alive[0, 2:] = 0.0  # arrived at the goal at the 2nd point: the episode ends there
    assert oracle._people_costs(p, 0.3, person, alive)[0] < oracle.w_collision
    far = np.array([[[1e4, 0.0]] * 8])
    assert oracle._outside(far, np.ones((1, 8)))[0]
    assert not oracle._outside(far, np.zeros((1, 8)))[0]
