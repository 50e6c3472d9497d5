"""GroupNav-v0: the gymnasium checker on every configuration, determinism, vector envs, cheap import."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import simcrowd  # noqa: F401  (registers the environment)
from simcrowd.nav.env import GroupNavEnv, discrete_actions, load_nav_scenario

ROOT = Path(__file__).resolve().parents[3]
FAST = "baseline:proximity"


def _make(**kw):
    kw.setdefault("scenario", "nav-crossing")
    if kw.get("observation") == "perceived":
        kw.setdefault("grouper", FAST)
    return GroupNavEnv(**kw)


@pytest.mark.parametrize("observation", ["ground_truth", "perceived"])
@pytest.mark.parametrize("robot", ["holonomic", "unicycle"])
@pytest.mark.parametrize("discrete", [False, True])
def test_check_env_passes(observation, robot, discrete):
    env = _make(
        observation=observation, robot=robot, discrete=discrete, max_humans=10, max_groups=4
    )
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for _ in range(3):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert set(info["events"]) == {
            "collision",
            "success",
            "timeout",
            "out_of_bounds",
            "cut_through",
            "intrusion",
        }
        assert abs(sum(info["reward_terms"].values()) - r) < 1e-9
    if observation == "perceived":
        assert "truth" in info


def test_make_by_id_and_render():
    env = gym.make("simcrowd/GroupNav-v0", scenario="plaza", render_mode="rgb_array", max_humans=5)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert env.unwrapped.robot_kind == "holonomic" and env.unwrapped.dt == 0.25
    env.close()


def _rollout(env, seed, actions):
    out = []
    obs, info = env.reset(seed=seed)
    out.append((obs, 0.0, info))
    for a in actions:
        obs, r, te, tr, info = env.step(a)
        out.append((obs, r, info))
        if te or tr:
            obs, info = env.reset()
            out.append((obs, 0.0, info))
    return out


def _same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _same(a[k], b[k])
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b)
    else:
        assert a == b


@pytest.mark.parametrize("observation", ["ground_truth", "perceived"])
def test_same_seed_same_actions_same_episode(observation):
    rng = np.random.default_rng(3)
    env = _make(observation=observation, scenario="nav-corridor", time_limit=5.0)
    actions = [env.action_space.sample() for _ in range(30)]
    actions = [rng.uniform(-1, 1, 2).astype(np.float32) for _ in actions]
    a = _rollout(env, 7, actions)
    b = _rollout(
        _make(observation=observation, scenario="nav-corridor", time_limit=5.0), 7, actions
    )
    assert len(a) == len(b)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b):
        _same(oa, ob)
        assert ra == rb
        _same(ia, ib)
    c = _rollout(env, 8, actions[:3])
    assert not np.array_equal(c[0][0]["robot"], a[0][0]["robot"])


def test_episode_ends_with_metrics():
    env = _make(time_limit=2.0)
    env.reset(seed=0)
    for _ in range(100):
        _, _, te, tr, info = env.step(np.zeros(2, np.float32))
        if te or tr:
            break
    m = info["episode_metrics"]
    assert {"success", "collision", "timeout", "cut_throughs", "people_slowdown", "jerk"} <= set(m)
    assert m["timeout"] or m["collision"]


def test_masks_pad_and_truncate():
    env = _make(max_humans=3, max_groups=1)
    obs, _ = env.reset(seed=0)
    assert obs["humans_mask"].sum() == min(3, env.sim.n)
    d = obs["humans"][:, 5][obs["humans_mask"] == 1]
    assert np.all(np.diff(d) >= 0)
    big = _make(max_humans=60)
    obs, _ = big.reset(seed=0)
    k = int(obs["humans_mask"].sum())
    assert (
        k == big.sim.n and np.all(obs["humans"][k:] == 0) and np.all(obs["human_group"][k:] == -1)
    )


def test_discrete_actions_follow_crowdnav():
    a = discrete_actions("holonomic", 1.0, 1.0)
    assert a.shape == (81, 2) and np.all(a[0] == 0)
    assert np.isclose(np.hypot(*a[-1]), 1.0)
    u = discrete_actions("unicycle", 1.0, 0.5)
    assert u[:, 1].min() == -0.5 and u[:, 1].max() == 0.5


#: The shipped navigation scenarios (simcrowd/scenarios/nav/); courtyard is the learning scenario.
NAV_SCENARIOS = (
    "campus",
    "circle-crossing",
    "circle-crossing-20",
    "circle-crossing-groups",
    "corridor",
    "courtyard",
    "crossing",
    "plaza",
)


def test_the_shipped_nav_scenarios_are_the_listed_ones():
    assert (
        tuple(sorted(p.stem for p in (ROOT / "simcrowd/scenarios/nav").glob("*.yaml")))
        == NAV_SCENARIOS
    )


@pytest.mark.parametrize("name", NAV_SCENARIOS)
def test_check_env_passes_on_every_shipped_nav_scenario(name):
    env = GroupNavEnv(scenario=name, max_humans=10, max_groups=4)
    check_env(env, skip_render_check=True)
    nav = env.nav
    for seed in range(3):
        env.reset(seed=seed)
        assert (
            nav.start.x0 <= env.start[0] <= nav.start.x1
            and nav.start.y0 <= env.start[1] <= nav.start.y1
        )
        assert (
            nav.goal.x0 <= env.goal[0] <= nav.goal.x1 and nav.goal.y0 <= env.goal[1] <= nav.goal.y1
        )
        assert np.hypot(*(env.goal - env.start)) >= nav.min_distance


def test_invisible_robot_is_ignored_by_people():
    env = _make(robot_visible=False)
    env.reset(seed=0)
    assert not env.sim.robot_visible and env.sim.world._robot_shape.sensor


def test_scenario_names_and_strict_nav_section(tmp_path):
    assert load_nav_scenario("plaza").nav is not None
    assert load_nav_scenario("nav-plaza").path == load_nav_scenario("plaza").path
    from simcrowd.errors import ScenarioError
    from simcrowd.scenario import parse_scenario

    text = (
        (ROOT / "simcrowd/scenarios/nav/plaza.yaml")
        .read_text()
        .replace("time_limit: 40", "time_limt: 40")
    )
    with pytest.raises(ScenarioError, match="time_limt"):
        parse_scenario(text)
    text = (
        (ROOT / "simcrowd/scenarios/nav/plaza.yaml")
        .read_text()
        .replace("goal: [17, 2, 18.5, 12]", "goal: [17, 2, 25, 12]")
    )
    with pytest.raises(ScenarioError, match="nav.goal"):
        parse_scenario(text)


def test_async_vector_env_runs():
    envs = gym.vector.AsyncVectorEnv(
        [
            lambda: gym.make("simcrowd/GroupNav-v0", scenario="crossing", max_humans=8)
            for _ in range(2)
        ]
    )
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs["humans"].shape == (2, 8, 7)
        for _ in range(5):
            obs, r, te, tr, info = envs.step(envs.action_space.sample())
        assert r.shape == (2,)
    finally:
        envs.close()


def test_importing_simcrowd_stays_cheap():
    code = (
        "import sys, json, gymnasium, simcrowd\n"
        "print(json.dumps([m for m in sys.modules if m.split('.')[0] in ('pymunk', 'torch')]"
        " + ['registered'] * ('simcrowd/GroupNav-v0' in gymnasium.registry)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == ["registered"]
