"""The batched GroupNav as a stable-baselines3 ``VecEnv`` (:mod:`simcrowd.nav.sb3vec`): the
episodes of a ``DummyVecEnv`` of single environments bit for bit, and PPO learns on it."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv

from simcrowd.nav.env import GroupNavEnv
from simcrowd.nav.sb3vec import GroupNavVecEnv

KW = dict(scenario="nav-courtyard", time_limit=2.0)  # 8 steps an episode


def _same(a, b, path=""):
    if isinstance(a, dict):
        assert set(a) == set(b), (path, set(a) ^ set(b))
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{k}]")
    else:
        x, y = np.asarray(a), np.asarray(b)
        assert x.dtype == y.dtype and x.shape == y.shape, (path, a, b)
        assert x.tobytes() == y.tobytes(), (path, a, b)


@pytest.mark.parametrize("workers", [0, 2])
def test_episodes_equal_a_dummy_vec_env_of_single_envs(workers):
    n = 3
    ours = GroupNavVecEnv(n, workers=workers, **KW)
    ref = DummyVecEnv([lambda: GroupNavEnv(**KW) for _ in range(n)])
    try:
        ours.seed(21)
        ref.seed(21)
        _same(ours.reset(), ref.reset())
        _same(ours.reset_infos, ref.reset_infos)
        rng = np.random.default_rng(0)
        dones = 0
        for _ in range(20):
            a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
            got, want = ours.step(a), ref.step(a)
            _same(got, want)
            _same(ours.reset_infos, ref.reset_infos)
            dones += int(got[2].sum())
        assert dones >= 2 * n
        assert ours.get_attr("steps") == ref.get_attr("steps")
        assert ours.get_attr("radius", indices=[1]) == ref.get_attr("radius", indices=[1])
        ours.set_attr("near", 2.5, indices=2)
        assert ours.get_attr("near") == [3.0, 3.0, 2.5]
        assert ours.env_method("_robot_xy", indices=[0])[0].shape == (2,)
        assert ours.env_is_wrapped(object) == [False] * n
    finally:
        ours.close()
        ref.close()


def test_ppo_learns_on_it():
    from stable_baselines3 import PPO

    env = GroupNavVecEnv(2, **KW)
    model = PPO(
        "MultiInputPolicy", env, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu"
    )
    model.learn(32)
    assert model.num_timesteps == 32
    env.close()


def test_sb3_wrappers_run_on_it_and_the_single_env_passes_check_env():
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    check_env(GroupNavEnv(**KW), warn=False)
    keys = ["robot", "humans", "groups", "walls"]
    env = VecMonitor(VecNormalize(GroupNavVecEnv(2, **KW), norm_obs_keys=keys))
    env.seed(0)
    env.reset()
    episodes = []
    for _ in range(9):
        _, _, _, infos = env.step(np.zeros((2, 2), np.float32))
        episodes += [i["episode"] for i in infos if "episode" in i]
    assert len(episodes) == 2 and episodes[0]["l"] == 8
    env.close()
