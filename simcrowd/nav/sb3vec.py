"""The batched GroupNav behind stable-baselines3's ``VecEnv`` interface: :class:`GroupNavVecEnv`.

``GroupNavVecEnv(num_envs, config=None, workers=0, **options)`` is a
``stable_baselines3.common.vec_env.VecEnv`` over a
:class:`~simcrowd.nav.vector.GroupNavVectorEnv` in its same-step autoreset mode, with
stable-baselines3's conventions, as its ``DummyVecEnv`` of single environments has them:
``reset()`` returns the observations only (seeds from ``seed(s)``: ``s + i`` for episode
``i``, used once), ``step_wait()`` gives ``(obs, rewards float32[N], dones bool[N], infos
list)``, an episode that ends is reset at once, its last observation in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` true when the
time limit ended it. Each episode's observations, rewards, dones and infos are those of a
``DummyVecEnv`` of single ``GroupNavEnv``\\ s with the same seeds and actions.

Needs stable-baselines3 (the ``rl`` extra: ``pip install .[rl]``)::

    from stable_baselines3 import PPO
    from simcrowd.nav.sb3vec import GroupNavVecEnv

    env = GroupNavVecEnv(8, scenario="courtyard", workers=2)
    PPO("MultiInputPolicy", env).learn(100_000)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .vector import GroupNavVectorEnv

__all__ = ["GroupNavVecEnv"]

_FINAL = ("final_obs", "final_info")


class GroupNavVecEnv(VecEnv):
    """``num_envs`` GroupNav episodes as a stable-baselines3 ``VecEnv`` (see the module doc).

    Args:
        num_envs, config, workers, render_mode, **options: as
            :class:`~simcrowd.nav.vector.GroupNavVectorEnv`'s.
    """

    def __init__(
        self,
        num_envs: int = 1,
        config: Any = None,
        *,
        workers: int = 0,
        render_mode: str | None = None,
        **options: Any,
    ):
        self.venv = GroupNavVectorEnv(
            num_envs,
            config,
            workers=workers,
            autoreset_mode=AutoresetMode.SAME_STEP,
            render_mode=render_mode,
            **options,
        )
        super().__init__(
            self.venv.num_envs, self.venv.single_observation_space, self.venv.single_action_space
        )
        self._actions: Any = None

    def reset(self):
        options = [o or None for o in self._options]
        if any(o != options[0] for o in options):
            raise ValueError("GroupNavVecEnv: one reset option dict for all episodes")
        obs, self.reset_infos = self.venv.reset_arrays(list(self._seeds), options[0])
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step_arrays(self._actions)
        out = []
        for i, info in enumerate(infos):
            if "final_info" in info:  # ended: the episode's last info, the next one's reset
                self.reset_infos[i] = {k: v for k, v in info.items() if k not in _FINAL}
                last = dict(info["final_info"])
                last["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                last["terminal_observation"] = info["final_obs"]
            else:
                last = dict(info)
                last["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            out.append(last)
        dones = terminated | truncated
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices) -> list[int] | None:
        if indices is None:
            return None
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return self.venv.call_at(self._indices(indices), "__getattribute__", (attr_name,))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self.venv.call_at(self._indices(indices), "__setattr__", (attr_name, value))

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        if method_kwargs:
            raise TypeError("GroupNavVecEnv.env_method: positional arguments only")
        return self.venv.call_at(self._indices(indices), method_name, tuple(method_args))

    def env_is_wrapped(self, wrapper_class: type, indices=None) -> list[bool]:
        n = self.num_envs if indices is None else len(self._indices(indices))
        return [False] * n

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.venv.call("render"))
