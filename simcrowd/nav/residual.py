"""Residual policy learning for the learned navigation policy (after Silver et al. 2018,
"Residual Policy Learning"; Johannink et al. 2019, "Residual Reinforcement Learning").

A residual network (:class:`~simcrowd.nav.learned.NetConfig` with ``residual`` set) outputs
a correction that is added to a hand-made policy's action (``mpc`` or ``group-sf``, the
*base*); its action head starts at zero, so before any training it is the base policy
exactly, and PPO improves on it from there. The network reads the base action too (the
observation key :data:`~simcrowd.nav.learned.BASE_KEY`).

:func:`residual_vec_env` wraps a stable-baselines3 ``VecEnv`` of GroupNav-v0 environments
for PPO: each environment gets its own base policy (reseeded at every episode from its own
stream), every observation gains the base action, and the action PPO samples is the
residual: the environment is stepped with ``clip(base + residual)`` to the action box.
"""

from __future__ import annotations

import functools

import numpy as np

from .learned import BASE_KEY, action_bounds, base_policy

__all__ = ["residual_vec_env", "base_seed"]


def base_seed(recipe_seed: int, iteration: int, env: int, episode: int) -> int:
    """The seed of the base policy's random generator in ``episode`` of PPO environment
    ``env`` in ``iteration`` (the MPC draws random candidates)."""
    return (recipe_seed * 1_000_003 + iteration * 10_007 + env * 101 + episode) % (2**31)


@functools.cache
def _wrapper_class():
    from gymnasium import spaces
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ResidualVecEnv(VecEnvWrapper):
        """A ``VecEnv`` whose actions are residuals on a base policy's (module doc)."""

        def __init__(self, venv, base: str, recipe_seed: int, iteration: int):
            robot = venv.get_attr("robot_kind")[0]
            v_max, w_max = venv.get_attr("v_max")[0], venv.get_attr("w_max")[0]
            dt = venv.get_attr("dt")[0]
            self.low, self.high = action_bounds(robot, v_max, w_max)
            span = (self.high - self.low).astype(np.float32)
            obs_space = spaces.Dict(
                {
                    **venv.observation_space.spaces,
                    BASE_KEY: spaces.Box(
                        self.low.astype(np.float32), self.high.astype(np.float32), dtype=np.float32
                    ),
                }
            )
            super().__init__(
                venv,
                observation_space=obs_space,
                action_space=spaces.Box(-span, span, dtype=np.float32),
            )
            seen = venv.get_attr("robot_visible")
            self.bases = [
                base_policy(base, robot, v_max, w_max, dt, robot_visible=bool(seen[i]))
                for i in range(venv.num_envs)
            ]
            self.recipe_seed, self.iteration = recipe_seed, iteration
            self.episode = [0] * venv.num_envs
            self.last = np.zeros((venv.num_envs, 2), np.float32)

        def _reseed(self, i: int) -> None:
            self.bases[i].reset(base_seed(self.recipe_seed, self.iteration, i, self.episode[i]))
            self.episode[i] += 1

        def _base(self, i: int, obs: dict) -> np.ndarray:
            return np.asarray(self.bases[i].act(obs), np.float32)

        def _with_base(self, obs: dict) -> dict:
            self.last = np.stack(
                [self._base(i, {k: v[i] for k, v in obs.items()}) for i in range(self.num_envs)]
            )
            return {**obs, BASE_KEY: self.last.copy()}

        def reset(self):
            obs = self.venv.reset()
            for i in range(self.num_envs):
                self._reseed(i)
            return self._with_base(obs)

        def step_async(self, actions: np.ndarray) -> None:
            a = np.clip(self.last + np.asarray(actions, np.float32), self.low, self.high)
            self.venv.step_async(a.astype(np.float32))

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            for i in np.flatnonzero(dones):
                term = infos[i].get("terminal_observation")
                if term is not None:
                    infos[i]["terminal_observation"] = {**term, BASE_KEY: self._base(i, term)}
                self._reseed(i)
            return self._with_base(obs), rewards, dones, infos

    return ResidualVecEnv


def residual_vec_env(venv, base: str, recipe_seed: int = 0, iteration: int = 0):
    """``venv`` (a stable-baselines3 ``VecEnv`` of GroupNav-v0 environments, one robot kind)
    with residual actions on the policy ``base`` (``mpc`` or ``group-sf``); the base
    policies' seeds come from :func:`base_seed`."""
    return _wrapper_class()(venv, base, recipe_seed, iteration)
