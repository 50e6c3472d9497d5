"""The batched GroupNav (:mod:`simcrowd.nav.vector`): what ``gym.make_vec`` gives, each
episode bit for bit a single environment's with the same seed and actions (across
autoresets, in this process and in worker processes), gymnasium's vector conventions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import simcrowd  # noqa: F401  (registers the id)
from groupdet.errors import ConfigError
from simcrowd.nav.actions import ActionError
from simcrowd.nav.env import GroupNavEnv
from simcrowd.nav.vector import GroupNavVectorEnv

ID = "simcrowd/GroupNav-v0"


def _singles(n, **kw):
    return SyncVectorEnv([lambda: GroupNavEnv(**kw) for _ in range(n)])


def _same(a, b, path="") -> None:
    """Equal bit for bit (NaN equal to NaN), dtypes and keys included; ``path`` names where not."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (path, set(a) ^ set(b))
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{k}]")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and a.shape == b.shape, path
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{k}]")
    else:
        x, y = np.asarray(a), np.asarray(b)
        assert type(a) is type(b) and x.dtype == y.dtype and x.shape == y.shape, (path, a, b)
        assert x.tobytes() == y.tobytes(), (path, a, b)


def _actions(space_like, rng, steps, n):
    if isinstance(space_like, gym.spaces.Discrete):
        return rng.integers(0, space_like.n, (steps, n))
    lo, hi = space_like.low, space_like.high
    return rng.uniform(lo * 1.5, hi * 1.5, (steps, n, 2)).astype(np.float32)


def test_make_vec_gives_the_batched_env_and_gymnasiums_on_request():
    env = gym.make_vec(ID, num_envs=3, scenario="nav-courtyard")
    try:
        assert isinstance(env, GroupNavVectorEnv)
        assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
        assert env.num_envs == 3 and env.observation_space["humans"].shape == (3, 20, 7)
    finally:
        env.close()
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", workers=1)
    assert isinstance(env, GroupNavVectorEnv)
    env.close()
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="sync")
    assert isinstance(env, SyncVectorEnv)
    env.close()


@pytest.mark.parametrize(
    "kw",
    [
        dict(scenario="nav-plaza", time_limit=6.0),
        dict(scenario="nav-corridor", robot="unicycle", robot_visible=False, time_limit=5.0),
        dict(scenario="nav-campus", discrete=True, reward={"progress": 2.0}, time_limit=4.0),
    ],
)
def test_each_episode_is_a_single_env_bit_for_bit_across_autoresets(kw):
    n, steps = 5, 70
    batched, singles = GroupNavVectorEnv(n, **kw), _singles(n, **kw)
    rng = np.random.default_rng(1)
    acts = _actions(batched.single_action_space, rng, steps, n)
    _same(batched.reset(seed=11), singles.reset(seed=11))
    ends = 0
    for a in acts:
        got, want = batched.step(a), singles.step(a)
        _same(got, want)
        assert batched.observation_space.contains(got[0])
        ends += int((got[2] | got[3]).sum())
    assert ends >= n  # every episode ended at least once (time limits): autoresets exercised
    batched.close()
    singles.close()


@pytest.mark.parametrize("workers", [2, 3])
def test_worker_processes_give_the_same_episodes(workers):
    kw = dict(scenario="nav-crossing", time_limit=4.0)
    here = GroupNavVectorEnv(5, **kw)
    there = GroupNavVectorEnv(5, workers=workers, **kw)
    try:
        rng = np.random.default_rng(2)
        o1, i1 = here.reset(seed=[3, 4, 5, 8, 13])
        o2, i2 = there.reset(seed=[3, 4, 5, 8, 13])
        _same((o1, i1), (o2, i2))
        for a in _actions(here.single_action_space, rng, 30, 5):
            _same(here.step(a), there.step(a))
        assert there.call("steps") == here.call("steps")
        assert there.call_at([4, 0], "steps") == here.call_at([4, 0], "steps")
    finally:
        here.close()
        there.close()


def test_perceived_episodes_equal_single_envs():
    kw = dict(scenario="nav-courtyard", observation="perceived", grouper="baseline:proximity")
    batched, singles = GroupNavVectorEnv(3, **kw), _singles(3, **kw)
    rng = np.random.default_rng(4)
    _same(batched.reset(seed=0), singles.reset(seed=0))
    for a in _actions(batched.single_action_space, rng, 6, 3):
        _same(batched.step(a), singles.step(a))
    batched.close()


class _CountingGrouper:
    """A grouper (the proximity baseline) that counts its calls and their windows."""

    def __init__(self):
        from groupdet.registry import load_grouper

        self.inner = load_grouper("baseline:proximity")
        self.name = "counting"
        self.calls: list[tuple[str, int]] = []

    def predict(self, window):
        self.calls.append(("predict", 1))
        return self.inner.predict(window)

    def predict_many(self, windows):
        windows = list(windows)
        self.calls.append(("predict_many", len(windows)))
        return [self.inner.predict(w) for w in windows]


def test_group_batch_groups_every_episode_in_one_call_and_is_off_by_default():
    kw = dict(scenario="nav-plaza", observation="perceived", time_limit=3.0)
    runs = {}
    for batch in (False, True):
        grouper = _CountingGrouper()
        env = GroupNavVectorEnv(4, group_batch=batch, grouper=grouper, **kw)
        rng = np.random.default_rng(5)
        out = [env.reset(seed=3)]
        grouper.calls.clear()
        for a in _actions(env.single_action_space, rng, 14, 4):  # (an autoreset in it)
            out.append(env.step(a))
        env.close()
        runs[batch] = out
        kinds = {k for k, _ in grouper.calls}
        if batch:  # one call a step for the episodes with people reported
            assert kinds == {"predict_many"} and len(grouper.calls) <= 14
            assert max(n for _, n in grouper.calls) == 4
        else:
            assert kinds == {"predict"}
    # a grouper whose batched call is its per-window one: the same episodes either way
    _same(runs[True], runs[False])


def test_a_grouper_named_by_its_spec_is_loaded_once_for_all_episodes():
    env = GroupNavVectorEnv(
        3, scenario="nav-courtyard", observation="perceived", grouper="baseline:proximity"
    )
    first = env._batch.envs[0]._grouper
    assert all(e._grouper is first for e in env._batch.envs)
    assert all(e._perception.grouper is first for e in env._batch.envs)
    env.close()


def test_group_batch_must_be_a_boolean():
    with pytest.raises(ConfigError, match="group_batch"):
        GroupNavVectorEnv(2, scenario="nav-courtyard", group_batch="yes")


def test_same_step_autoreset_keeps_the_last_observation_and_info():
    kw = dict(scenario="nav-courtyard", time_limit=1.0)  # 4 steps an episode
    env = GroupNavVectorEnv(2, autoreset_mode="SameStep", **kw)
    single = GroupNavEnv(**kw)
    obs, _ = env.reset(seed=[7, 8])
    single.reset(seed=7)
    a = np.zeros((2, 2), np.float32)
    for _ in range(3):
        env.step(a)
        single.step(a[0])
    obs, rew, term, trunc, info = env.step(a)
    want_obs, want_rew, _, want_trunc, want_info = single.step(a[0])
    assert trunc.all() and rew[0] == want_rew and want_trunc
    _same(info["final_obs"][0], want_obs)
    assert info["final_info"]["episode_metrics"]["timeout"][0]
    # the returned observation is the next episode's first
    assert obs["robot"][0].tobytes() != want_obs["robot"].tobytes()
    assert info["time"][0] == 0.0
    env.close()


def test_seeds_per_env_and_reproducible():
    env = GroupNavVectorEnv(3, scenario="nav-plaza")
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=[5, 6, 7])
    _same(a, b)
    with pytest.raises(ValueError, match="expected 3 seeds"):
        env.reset(seed=[1, 2])
    env.close()


def test_bad_arguments_and_actions_are_refused_before_anything_moves():
    with pytest.raises(ConfigError, match="num_envs"):
        GroupNavVectorEnv(0)
    with pytest.raises(ConfigError, match="workers"):
        GroupNavVectorEnv(2, workers=3)
    with pytest.raises(ConfigError, match="autoreset_mode"):
        GroupNavVectorEnv(2, autoreset_mode="Disabled")
    with pytest.raises(ConfigError, match="max_humans"):
        GroupNavVectorEnv(2, max_humans=0)
    env = GroupNavVectorEnv(2, scenario="nav-plaza")
    ref = GroupNavVectorEnv(2, scenario="nav-plaza")
    env.reset(seed=0)
    ref.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(np.array([[0.5, 0.0], [np.nan, 0.0]], np.float32))
    a = np.array([[0.5, 0.1], [0.2, 0.3]], np.float32)
    _same(env.step(a), ref.step(a))  # the refused step changed nothing
    with pytest.raises(ValueError, match="expected 2 actions"):
        env.step(a[:1])
    env.close()
    ref.close()


def test_gymnasium_vector_wrappers_run_on_it():
    env = gym.wrappers.vector.RecordEpisodeStatistics(
        GroupNavVectorEnv(2, scenario="nav-courtyard", time_limit=1.0)
    )
    env = gym.wrappers.vector.DictInfoToList(env)
    env.reset(seed=0)
    seen = []
    for _ in range(5):
        _, _, term, trunc, infos = env.step(env.action_space.sample())
        seen += [i for i in infos if "episode" in i]
    assert len(seen) == 2 and seen[0]["episode"]["l"] == 4
    env.close()


def test_a_step_holds_the_cyclic_collector_off_and_gives_it_back(monkeypatch):
    import gc

    import simcrowd.nav.vector as vector

    during = []
    real = vector.step_many

    def spy(sims):
        during.append(gc.isenabled())
        return real(sims)

    monkeypatch.setattr(vector, "step_many", spy)
    env = GroupNavVectorEnv(3, scenario="nav-plaza")
    env.reset(seed=0)
    a = np.zeros((3, 2), np.float32)
    assert gc.isenabled()
    env.step(a)
    assert during and not any(during)  # off while the episodes step
    assert gc.isenabled()  # and back on after
    with pytest.raises(ActionError):
        env.step(np.array([[0.5, 0.0], [np.nan, 0.0], [0.0, 0.0]], np.float32))
    assert gc.isenabled()  # also after a refused step
    gc.disable()
    try:
        env.step(a)
        assert not gc.isenabled()  # a collector the caller turned off stays off
    finally:
        gc.enable()
    env.close()
