"""GroupNav-v0's configuration: NavConfig from keywords, mappings and YAML files (errors with
key paths, lines and "did you mean"), every way of making the environment giving the same
episodes, and actions outside the action space refused with a clear error."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

import simcrowd  # noqa: F401  (registers the environment)
from groupdet.errors import ConfigError
from groupdet.registry import load_grouper
from simcrowd.nav.actions import ActionError
from simcrowd.nav.config import (
    NAV_GROUPER,
    NavConfig,
    NavConfigError,
    load_nav_config,
    parse_nav_config,
)
from simcrowd.nav.env import GroupNavEnv
from simcrowd.nav.rewards import RewardConfig

ID = "simcrowd/GroupNav-v0"


def _episode(env, seed=4, steps=6):
    """Observations and rewards of a few steps with fixed actions."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for k in range(steps):
        a = 7 + k if isinstance(env.action_space, gym.spaces.Discrete) else np.float32([0.6, 0.1])
        obs, r, te, tr, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if te or tr:
            break
    return out, rewards


def _same(a, b):
    (oa, ra), (ob, rb) = a, b
    assert ra == rb and len(oa) == len(ob)
    for x, y in zip(oa, ob):
        assert x.keys() == y.keys()
        for k in x:
            assert np.array_equal(x[k], y[k]), k


# --------------------------------------------------------------------------- NavConfig
def test_keyword_errors_name_the_key_and_the_expectation():
    with pytest.raises(
        ConfigError, match=r"^NavConfig.max_humans: expected an integer >= 1, got 0$"
    ):
        NavConfig(max_humans=0)
    with pytest.raises(ConfigError, match=r"NavConfig.observation: expected one of 'ground_truth'"):
        NavConfig(observation="lidar")
    with pytest.raises(ConfigError, match=r"NavConfig.dt: expected a finite number > 0, got nan"):
        NavConfig(dt=math.nan)
    with pytest.raises(ConfigError, match=r"NavConfig.dt: substeps / dt must be a whole"):
        NavConfig(dt=0.3)
    with pytest.raises(
        ConfigError,
        match=r"NavConfig.reward.progres: unknown key 'progres'; did you mean 'progress'\?",
    ):
        NavConfig(reward={"progres": 2.0})


def test_environment_options_are_checked_with_a_hint():
    with pytest.raises(
        ConfigError,
        match=r"NavConfig.max_human: unknown key 'max_human'; did you mean 'max_humans'\?",
    ):
        GroupNavEnv(scenario="plaza", max_human=5)
    with pytest.raises(
        ConfigError, match=r"NavConfig.wall_range: expected a finite number > 0, got -1"
    ):
        gym.make(ID, scenario="plaza", wall_range=-1)
    with pytest.raises(
        ConfigError, match=r"NavConfig.robot: expected one of 'holonomic', 'unicycle', got 'car'"
    ):
        GroupNavEnv(robot="car")
    with pytest.raises(ConfigError, match=r"NavConfig.discrete: expected true or false, got 1"):
        GroupNavEnv(discrete=1)


def test_infinite_lengths_and_times_are_refused():
    with pytest.raises(
        ConfigError, match=r"NavConfig.time_limit: expected None or a finite number > 0, got inf"
    ):
        NavConfig(time_limit=math.inf)
    with pytest.raises(ConfigError, match=r"NavConfig.near: expected a finite number >= 0, got -1"):
        NavConfig(near=-1)


def test_numbers_of_other_types_become_the_fields_own():
    c = NavConfig(max_humans=np.int64(5), dt=1, v_max=np.float32(1.5))
    assert type(c.max_humans) is int and c.dt == 1.0 and type(c.dt) is float
    assert type(c.v_max) is float and c.v_max == 1.5


def test_mapping_round_trip_is_a_recipe_section():
    c = NavConfig(scenario="courtyard", robot="unicycle", reward=RewardConfig(progress=2.0))
    d = c.to_dict()
    assert d["reward"]["progress"] == 2.0 and isinstance(d["reward"], dict)
    text = yaml.safe_dump({"seed": 0, "nav": d})  # how a training recipe holds it
    assert parse_nav_config(text, section="nav") == c
    assert NavConfig.from_mapping(d) == c
    with pytest.raises(ConfigError, match=r"^nav.max_groups: expected an integer >= 1, got 0$"):
        NavConfig.from_mapping({"max_groups": 0}, "nav")
    with pytest.raises(ConfigError, match=r"^nav.reward: expected a mapping of reward weights"):
        NavConfig.from_mapping({"reward": 3}, "nav")
    with pytest.raises(ConfigError, match=r"^nav: expected a mapping of NavConfig fields"):
        NavConfig.from_mapping([1], "nav")


def test_yaml_errors_carry_file_line_and_key(tmp_path):
    f = tmp_path / "nav.yaml"
    f.write_text("scenario: plaza\nobservation: perceived\nmax_humans: 0\n")
    with pytest.raises(
        NavConfigError, match=r"nav.yaml:3: max_humans: expected an integer >= 1, got 0$"
    ):
        load_nav_config(f)
    f.write_text("scenario: plaza\nreward:\n  goal: 1\n  progres: 2\n")
    with pytest.raises(
        NavConfigError,
        match=r"nav.yaml:4: reward.progres: unknown key 'progres'; did you mean 'progress'\?",
    ):
        load_nav_config(f)
    f.write_text("scenario: plaza\ndt: 0.3\n")
    with pytest.raises(NavConfigError, match=r"nav.yaml:2: dt: substeps / dt"):
        load_nav_config(f)
    f.write_text("scenario: plaza\nrobto: unicycle\n")
    with pytest.raises(
        NavConfigError, match=r"nav.yaml:2: robto: unknown key 'robto'; did you mean 'robot'\?"
    ):
        load_nav_config(f)
    f.write_text("scenario: [plaza\n")
    with pytest.raises(NavConfigError, match=r"nav.yaml:2: not valid YAML"):
        load_nav_config(f)
    f.write_text("- plaza\n")
    with pytest.raises(
        NavConfigError, match=r"nav.yaml:1: expected a mapping of navigation settings"
    ):
        load_nav_config(f)
    f.write_text("scenario: plaza\nscenario: crossing\n")
    with pytest.raises(NavConfigError, match=r"nav.yaml:2: scenario: duplicate key"):
        load_nav_config(f)
    f.write_text("seed: 1\nnav:\n  scenario: plaza\n  dt: 0\n")
    with pytest.raises(
        NavConfigError, match=r"nav.yaml:4: nav.dt: expected a finite number > 0, got 0"
    ):
        load_nav_config(f, section="nav")
    f.write_text("seed: 1\n")
    with pytest.raises(NavConfigError, match=r"nav.yaml:1: nav: required key missing"):
        load_nav_config(f, section="nav")


def test_a_scenario_path_is_read_beside_the_config_file(tmp_path):
    from pathlib import Path

    import simcrowd.nav.env as env_module

    src = Path(env_module.NAV_SCENARIOS_DIR) / "crossing.yaml"
    (tmp_path / "mine.yaml").write_text(src.read_text())
    (tmp_path / "nav.yaml").write_text("scenario: mine.yaml\nmax_humans: 4\n")
    c = load_nav_config(tmp_path / "nav.yaml")
    assert c.scenario == str(tmp_path / "mine.yaml")
    assert GroupNavEnv(tmp_path / "nav.yaml").base_scenario.name == "nav-crossing"


# --------------------------------------------------------------------------- the environment
def test_every_form_of_the_config_gives_the_same_episode(tmp_path):
    kw = {"scenario": "crossing", "max_humans": 6, "robot": "unicycle", "reward": {"progress": 1.0}}
    want = _episode(GroupNavEnv(**kw))
    f = tmp_path / "nav.yaml"
    f.write_text(yaml.safe_dump(kw))
    forms = [
        GroupNavEnv(NavConfig(**kw)),
        GroupNavEnv(kw),
        GroupNavEnv(f),
        GroupNavEnv(str(f)),
        gym.make(ID, config=str(f)),
        gym.make(
            ID,
            config=NavConfig(scenario="crossing"),
            max_humans=6,
            robot="unicycle",
            reward=RewardConfig(progress=1.0),
        ),
        GroupNavEnv(
            {"scenario": "crossing"}, max_humans=6, robot="unicycle", reward={"progress": 1.0}
        ),
    ]
    for env in forms:
        assert env.unwrapped.config == NavConfig(**kw)
        _same(_episode(env), want)
    # the first argument used to be the scenario: a shipped name or a scenario file
    legacy = GroupNavEnv(
        "crossing", max_humans=6, robot="unicycle", reward=RewardConfig(progress=1.0)
    )
    _same(_episode(legacy), want)


def test_a_missing_config_file_is_named():
    with pytest.raises(ConfigError, match=r"config: nope.yaml: no such navigation config file"):
        GroupNavEnv("nope.yaml")


def test_check_env_and_make_vec_with_a_config_file(tmp_path):
    f = tmp_path / "nav.yaml"
    f.write_text("scenario: crossing\nmax_humans: 8\nmax_groups: 4\ndiscrete: true\n")
    env = gym.make(ID, config=str(f)).unwrapped
    check_env(env, skip_render_check=True)
    envs = gym.make_vec(ID, num_envs=2, vectorization_mode="sync", config=str(f), robot="unicycle")
    try:
        obs, _ = envs.reset(seed=3)
        assert obs["humans"].shape == (2, 8, 7)
        obs, *_ = envs.step(np.array([3, 40]))
        assert obs["groups"].shape == (2, 4, 8)
    finally:
        envs.close()


# --------------------------------------------------------------------------- actions
@pytest.mark.parametrize(
    "action",
    [np.array([np.nan, 0.2], np.float32), [0.1, float("nan")], [0.1, 0.2, 0.3], "go", None],
    ids=["nan", "nan-list", "three", "text", "none"],
)
def test_a_continuous_action_outside_the_space_is_named(action):
    env = GroupNavEnv(scenario="plaza")
    env.reset(seed=0)
    with pytest.raises(
        ActionError,
        match=r"action .*: expected 2 numbers \(not NaN\) for Box\(-1.0, 1.0, \(2,\), float32\)",
    ):
        env.step(action)


@pytest.mark.parametrize("action", [-1, 81, 3.5, True, np.float64(2.0), "3", np.array([1, 2])])
def test_a_discrete_action_outside_the_space_is_named(action):
    env = GroupNavEnv(scenario="plaza", discrete=True)
    env.reset(seed=0)
    with pytest.raises(
        ActionError, match=r"action .*: expected an integer in \[0, 81\) \(Discrete\(81\)\)"
    ):
        env.step(action)


def test_actions_in_the_space_and_beyond_the_box_still_step():
    env = GroupNavEnv(scenario="plaza", discrete=True)
    env.reset(seed=0)
    for a in (0, 80, np.int64(5), np.array(7), np.array([9])):
        env.step(a)
    env = GroupNavEnv(scenario="plaza")
    env.reset(seed=0)
    for a in ([0.5, 0.0], np.array([3.0, -3.0]), (np.inf, 0.0), np.float64([[0.2, 0.1]])):
        env.step(a)  # clipped to the box, as before


def test_reward_weights_must_be_finite():
    with pytest.raises(
        ConfigError, match=r"NavConfig.reward.goal: expected a finite number, got nan"
    ):
        NavConfig(reward={"goal": math.nan})
    with pytest.raises(
        ConfigError, match=r"RewardConfig.progress: expected a finite number, got inf"
    ):
        RewardConfig(progress=math.inf)


def test_a_scenario_file_as_the_first_argument_is_the_scenario(tmp_path):
    import simcrowd.nav.env as env_module

    src = env_module.NAV_SCENARIOS_DIR / "crossing.yaml"
    (tmp_path / "mine.yaml").write_text(src.read_text())
    env = GroupNavEnv(str(tmp_path / "mine.yaml"), max_humans=6)
    assert env.config.scenario == str(tmp_path / "mine.yaml") and env.max_humans == 6
    _same(_episode(env), _episode(GroupNavEnv(scenario="crossing", max_humans=6)))


def test_perceived_observations_group_without_the_short_window_rise():
    """The robot's windows start empty at every episode; the navigation's grouper is the
    shipped network without the detector's higher cut for short pixel windows (log E55)."""
    assert NavConfig().grouper == NAV_GROUPER
    nav, shipped = load_grouper(NAV_GROUPER), load_grouper("pretrained")
    assert shipped.config.pixel_cut_per_halving > 0 and nav.config.pixel_cut_per_halving == 0
    assert nav.cut_for("pixels", 1, 0.25) == nav.cut_for("pixels", 8, 0.25) == 0.45
    assert shipped.cut_for("pixels", 1, 0.25) > shipped.cut_for("pixels", 8, 0.25) > 0.45
    assert nav.net is not shipped.net and nav.config.linkage_cut == shipped.config.linkage_cut
    # It reads the robot's panorama in pixels; the shipped detector on the ground (log E58).
    assert (nav.config.panorama_lift, shipped.config.panorama_lift) == ("none", "ground")
