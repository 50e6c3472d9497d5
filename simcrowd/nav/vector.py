"""Many ``simcrowd/GroupNav-v0`` episodes stepped together: :class:`GroupNavVectorEnv`.

``gym.make_vec("simcrowd/GroupNav-v0", num_envs=N, **options)`` gives one (the id's
``vector_entry_point``; ``vectorization_mode="vector_entry_point"`` names it, ``"sync"`` and
``"async"`` give gymnasium's own vector envs of single environments). The options are
:class:`~simcrowd.nav.env.GroupNavEnv`'s, plus ``workers``.

- Each of the ``N`` episodes is a :class:`~simcrowd.nav.env.GroupNavEnv` (its own pymunk
  world, people, behaviour and random generators). One step checks every action, drives
  each robot, then runs the ``substeps`` simulation steps of all episodes together
  (:func:`simcrowd.crowd.batch.step_many`: the crowd's forces in one set of array operations
  over every world; events, neighbour search and pymunk's contacts per world), then ends
  the step of every episode at once (:func:`simcrowd.nav.stacked.finish_many`: collisions,
  group spaces, reward, metrics and observation rows over the stacked rows of all episodes;
  perception per episode); with fewer than :data:`~simcrowd.nav.stacked.STACK_MIN` episodes
  stepping, each env's own methods. Every episode's observations, rewards, flags and infos
  are bit for bit those of a single environment reset with the same seed and given the same
  actions.
- ``workers=W`` (0 or 1, the default 0: everything in this process) splits the episodes into
  ``W`` contiguous blocks, each stepped as above: the first in this process while ``W - 1``
  worker processes step the others (they ignore Ctrl-C and exit with this process); the
  results are gathered in episode order. On two cores, ``workers=2`` keeps both busy. With
  perceived observations a worker process runs its grouper's torch on one thread.
- ``group_batch=True`` (off by default; perceived observations): the grouper reads the
  windows of all the episodes a process steps together in one ``predict_many`` call instead
  of one ``predict`` each. Faster with a learned grouper, but not bit for bit: its batched
  forward pass rounds differently (affinities about 1e-6 apart), so a group label or
  confidence of an episode may differ from the single env's.
- Autoreset as gymnasium >= 1.0's ``AutoresetMode.NEXT_STEP`` (the default): the step after
  an episode ended resets it (its action is ignored; reward 0, not terminated, not
  truncated, the reset's observation and info). ``autoreset_mode="SameStep"`` resets in the
  step that ended it (its last observation and info in ``info["final_obs"]`` /
  ``info["final_info"]``, as gymnasium's ``SAME_STEP``);
  :class:`~simcrowd.nav.sb3vec.GroupNavVecEnv` (stable-baselines3's ``VecEnv``) uses that.
- ``reset(seed=s)``: episode ``i`` is reset with seed ``s + i``; a list gives one seed per
  episode (None: unseeded), as gymnasium's vector envs.
- Observations: the single space batched (``Dict`` of arrays with a leading ``N`` axis);
  infos gathered per key with ``_key`` masks (gymnasium's vector infos); ``step_arrays`` /
  ``reset_arrays`` give one info dict per episode instead. A worker process sends its
  block's observations batched.
"""

from __future__ import annotations

import gc
import multiprocessing as mp
import os
import signal
import sys
import time
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space, create_empty_array

from ..crowd.batch import step_many
from . import stacked as _stacked
from .actions import check_box_action, check_discrete_action
from .env import GroupNavEnv
from .stacked import begin_many, finish_many, stackable

__all__ = ["GroupNavVectorEnv", "EpisodeBatch"]


@contextmanager
def _cyclic_gc_paused():
    """Python's cyclic garbage collector held off for the duration (as :mod:`timeit` does),
    then back as it was. A step of many episodes makes tens of thousands of short-lived
    containers; collected in the middle of the step, they live through two young
    collections and count towards a full collection of every object of the process (torch's
    and scipy's included, some 200,000), several times a second. Held off, they are freed by
    their reference counts before any collection sees them. Cyclic garbage made in a step is
    collected after it."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


class EpisodeBatch:
    """``GroupNavEnv``\\ s stepped together in this process (see the module doc); a worker
    process of :class:`GroupNavVectorEnv` holds one.

    Args:
        n: episodes. config, options: as :class:`GroupNavEnv`'s (``options`` may hold a
            parsed Scenario and a Grouper object). same_step: autoreset in the step that
            ended an episode (else in the next step). render_mode: each env's.
        group_batch: perceived observations: the grouper reads every episode's window in
            one batched call (:func:`~simcrowd.nav.stacked.finish_many`; not bit for bit).
    """

    def __init__(
        self,
        n: int,
        config: Any = None,
        options: Mapping[str, Any] | None = None,
        same_step: bool = False,
        render_mode: str | None = None,
        group_batch: bool = False,
    ):
        options = dict(options or {})
        first = GroupNavEnv(config, render_mode=render_mode, **options)
        if first._grouper is not None and isinstance(options.get("grouper", ""), str):
            # one grouper (loaded once, from the config's or the option's model spec) for all
            options["grouper"] = first._grouper
        self.envs = [first]
        for _ in range(n - 1):
            self.envs.append(GroupNavEnv(config, render_mode=render_mode, **options))
        self.same_step = same_step
        self.group_batch = bool(group_batch)
        self.ended = np.zeros(n, bool)
        self._buf = create_empty_array(first.observation_space, n)
        # the ends of steps run stacked over the episodes (simcrowd.nav.stacked)
        self._stackable = stackable(self.envs)

    def stacked(self, obs: Sequence[dict]) -> dict:
        """The episodes' observations as one batched observation (new arrays)."""
        out = {}
        for key, buf in self._buf.items():  # (row by row: np.stack is slow on small arrays)
            for i, o in enumerate(obs):
                buf[i] = o[key]
            out[key] = buf.copy()
        return out

    def reset_arrays(self, seeds: Sequence[int | None], options: dict | None = None):
        """:meth:`reset` with the observations batched: ``(obs dict, info list)``."""
        obs, infos = self.reset(seeds, options)
        return self.stacked(obs), infos

    def step(self, actions: Sequence[Any]):
        """One step of every episode: ``(obs list, rewards float64[n], terminated bool[n],
        truncated bool[n], info list)``.

        Raises:
            ActionError: a bad action of an episode that steps (before anything moves).
        """
        obs, rew, term, trunc, infos = self.step_arrays(actions)
        rows = [{k: v[i] for k, v in obs.items()} for i in range(len(self.envs))]
        return rows, rew, term, trunc, infos

    def reset(self, seeds: Sequence[int | None], options: dict | None = None):
        """Reset every episode (``seeds[i]`` for episode ``i``): ``(obs list, info list)``."""
        out = [env.reset(seed=s, options=options) for env, s in zip(self.envs, seeds)]
        self.ended[:] = False
        return [o for o, _ in out], [i for _, i in out]

    def step_arrays(self, actions: Sequence[Any]):
        """:meth:`step` with the observations batched: ``(obs dict, rewards float64[n],
        terminated bool[n], truncated bool[n], info list)``.

        Raises:
            ActionError: a bad action of an episode that steps (before anything moves).
        """
        with _cyclic_gc_paused():
            return self._step_arrays(actions)

    def _step_arrays(self, actions: Sequence[Any]):
        envs = self.envs
        n = len(envs)
        live = [i for i in range(n) if not self.ended[i]]
        checked = []
        for i in live:  # every action checked before any robot moves
            env = envs[i]
            if env.discrete:
                checked.append(check_discrete_action(actions[i], env.action_space))
            else:
                checked.append(check_box_action(actions[i], env.action_space))
        together = self._stackable and len(live) >= _stacked.STACK_MIN
        if together:
            begin_many([envs[i] for i in live], checked)
        else:
            for i in live:
                envs[i].begin_step(actions[i])
        sims = [envs[i].sim for i in live]
        for _ in range(envs[0].substeps):
            step_many(sims)
        infos: list = [None] * n
        rewards = np.zeros(n)
        terminated = np.zeros(n, bool)
        truncated = np.zeros(n, bool)
        if together:
            got, rw, te, tr, inf = finish_many([envs[i] for i in live], self.group_batch)
            if len(live) == n:
                obs = got
            else:
                obs = {k: np.zeros_like(v) for k, v in self._buf.items()}
                for k, v in got.items():
                    obs[k][live] = v
            rewards[live], terminated[live], truncated[live] = rw, te, tr
            for j, i in enumerate(live):
                infos[i] = inf[j]
        else:
            obs = {k: np.zeros_like(v) for k, v in self._buf.items()}
            for i in live:
                o, rewards[i], terminated[i], truncated[i], infos[i] = envs[i].finish_step()
                for k, v in o.items():
                    obs[k][i] = v
        for i in range(n):
            if self.ended[i]:
                o, infos[i] = envs[i].reset()
                for k, v in o.items():
                    obs[k][i] = v
        ended = terminated | truncated
        if self.same_step:
            for i in ended.nonzero()[0]:
                last_obs = {k: v[i].copy() for k, v in obs.items()}
                last_info = infos[i]
                o, info = envs[i].reset()
                for k, v in o.items():
                    obs[k][i] = v
                infos[i] = {**info, "final_obs": last_obs, "final_info": last_info}
            self.ended[:] = False
        else:
            self.ended = ended
        return obs, rewards, terminated, truncated, infos

    def call(self, name: str, args: tuple = (), indices: Sequence[int] | None = None) -> list:
        """``getattr(env, name)`` of every episode (or of those ``indices`` name), called
        with ``args`` when callable."""
        out = []
        for env in self.envs if indices is None else [self.envs[i] for i in indices]:
            v = getattr(env, name)
            out.append(v(*args) if callable(v) else v)
        return out

    def cpu_time(self) -> float:
        """This process's CPU time so far, s (``time.process_time``)."""
        return time.process_time()

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _worker(
    conn, parent: int, n: int, config, options, same_step, render_mode, group_batch
) -> None:
    """A worker process: one :class:`EpisodeBatch`, commands from ``conn`` until ``close``."""
    from groupdet.workers import exit_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent)
    try:
        batch = EpisodeBatch(n, config, options, same_step, render_mode, group_batch)
    except Exception as exc:  # reported to the parent, which raises it
        conn.send(("error", exc))
        return
    if batch.envs[0]._grouper is not None and "torch" in sys.modules:
        # the worker processes are the parallelism: one torch thread each (more only wait
        # for each other when every core steps episodes)
        sys.modules["torch"].set_num_threads(1)
    conn.send(("ok", None))
    while True:
        try:
            cmd, args = conn.recv()
        except EOFError:
            return
        if cmd == "close":
            batch.close()
            conn.send(("ok", None))
            return
        try:
            conn.send(("ok", getattr(batch, cmd)(*args)))
        except Exception as exc:
            conn.send(("error", exc))


def _joined(blocks: Sequence[dict]) -> dict:
    """Batched observations of consecutive blocks of episodes as one."""
    if len(blocks) == 1:
        return blocks[0]
    return {k: np.concatenate([b[k] for b in blocks]) for k in blocks[0]}


def _vector_infos(infos: Sequence[dict], n: int, where: list[int]) -> dict | None:
    """gymnasium's vector infos (``VectorEnv._add_info`` of each info in turn, info ``k``
    at episode ``where[k]``) built key by key: the same keys in the same order, arrays of
    the same dtypes and values, and masks. None where a key starts with ``_`` or a key's
    values are dicts in some infos only (then ``_add_info`` itself decides)."""
    out: dict = {}
    keys = dict.fromkeys(k for info in infos for k in info)
    every = all(len(info) == len(keys) for info in infos)  # (each info has every key)
    whole = every and len(where) == n  # (and the infos are all the episodes, in order)
    for key in keys:
        if key.startswith("_"):
            return None
        if every:
            at, vals = where, [info[key] for info in infos]
        else:
            at = [w for w, info in zip(where, infos) if key in info]
            vals = [info[key] for info in infos if key in info]
        first = vals[0]
        types = set(map(type, vals))
        if key == "final_obs":
            arr = np.full(n, None, dtype=object)
            for w, v in zip(at, vals):
                arr[w] = v
        elif dict in types or any(issubclass(t, dict) for t in types):
            if not all(isinstance(v, dict) for v in vals):
                return None
            arr = _vector_infos(vals, n, at)
            if arr is None:
                return None
        else:
            t = type(first)
            if t in (int, float, bool) or issubclass(t, np.number):
                arr = np.zeros(n, dtype=t)
            elif isinstance(first, np.ndarray):
                arr = np.zeros((n, *first.shape), dtype=first.dtype)
            else:
                arr = np.full(n, None, dtype=object)
            if t in (int, float, bool) and len(types) == 1:
                arr[at] = vals  # (Python scalars of the array's own type: the same values)
            else:
                for w, v in zip(at, vals):
                    arr[w] = v
        if whole:
            mask = np.ones(n, dtype=np.bool_)
        else:
            mask = np.zeros(n, dtype=np.bool_)
            mask[at] = True
        out[key], out[f"_{key}"] = arr, mask
    return out


class GroupNavVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` GroupNav episodes stepped together (see the module doc).

    Args:
        num_envs: episodes, >= 1.
        config: as :class:`~simcrowd.nav.env.GroupNavEnv`'s (a NavConfig, a mapping, a YAML
            file, None).
        workers: processes that step episodes, this one included (0 or 1: this one alone;
            ``W``: ``W`` blocks of episodes, the first stepped here while ``W - 1`` worker
            processes step the others); at most ``num_envs``.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (or ``"NextStep"``) or ``SAME_STEP``.
        group_batch: perceived observations: each process's grouper reads the windows of
            all its episodes in one ``predict_many`` call (off by default: with a learned
            grouper the batched forward pass is not bit for bit the per-window one, so an
            episode's group labels and confidences may differ from the single env's).
        render_mode: None or ``"rgb_array"`` (:meth:`render` gives one picture per episode).
        **options: :class:`GroupNavEnv`'s options (fields of NavConfig).

    Raises:
        ConfigError: a bad option or ``num_envs`` / ``workers``; the errors of
            :class:`GroupNavEnv`.
    """

    def __init__(
        self,
        num_envs: int = 1,
        config: Any = None,
        *,
        workers: int = 0,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        group_batch: bool = False,
        **options: Any,
    ):
        from groupdet.errors import ConfigError

        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ConfigError("num_envs", f"expected an integer >= 1, got {num_envs!r}")
        if num_envs < 1:
            raise ConfigError("num_envs", f"expected an integer >= 1, got {num_envs}")
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)):
            raise ConfigError("workers", f"expected an integer >= 0, got {workers!r}")
        if not 0 <= workers <= num_envs:
            raise ConfigError(
                "workers", f"expected an integer in [0, num_envs = {num_envs}], got {workers}"
            )
        if not isinstance(group_batch, (bool, np.bool_)):
            raise ConfigError("group_batch", f"expected true or false, got {group_batch!r}")
        self._group_batch = bool(group_batch)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ConfigError(
                "autoreset_mode", f"expected 'NextStep' or 'SameStep', got {autoreset_mode!r}"
            ) from None
        if mode == AutoresetMode.DISABLED:
            raise ConfigError("autoreset_mode", "expected 'NextStep' or 'SameStep', got 'Disabled'")
        self.num_envs = int(num_envs)
        self.workers = max(1, int(workers))
        self._same_step = mode == AutoresetMode.SAME_STEP
        self._sizes = [len(b) for b in np.array_split(np.arange(self.num_envs), self.workers)]
        self._procs: list = []
        self._conns: list = []
        self.closed = False
        # block 0 here (its first env gives the spaces and settings)
        self._batch = EpisodeBatch(
            self._sizes[0], config, options, self._same_step, render_mode, self._group_batch
        )
        probe = self._batch.envs[0]
        self.single_observation_space = probe.observation_space
        self.single_action_space = probe.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.metadata = {**probe.metadata, "autoreset_mode": mode}
        self.config = probe.config
        if self.workers > 1:
            self._start_workers(config, options)

    # ------------------------------------------------------------------ workers
    def _start_workers(self, config, options) -> None:
        ctx = mp.get_context(
            "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        )
        try:
            for size in self._sizes[1:]:
                here, there = ctx.Pipe()
                proc = ctx.Process(
                    target=_worker,
                    args=(
                        there,
                        os.getpid(),
                        size,
                        config,
                        dict(options),
                        self._same_step,
                        self.render_mode,
                        self._group_batch,
                    ),
                    daemon=True,
                )
                proc.start()
                there.close()
                self._procs.append(proc)
                self._conns.append(here)
            self._gather()
        except BaseException:
            self.close()
            raise

    def _gather(self) -> list:
        results, error = [], None
        for conn in self._conns:
            try:
                status, value = conn.recv()
            except EOFError:
                status, value = "error", RuntimeError("a GroupNavVectorEnv worker process died")
            if status == "error" and error is None:
                error = value
            results.append(value)
        if error is not None:
            raise error
        return results

    def _run(self, cmd: str, per_block_args: list) -> list:
        """``cmd`` on every block: sent to the workers, run here on block 0, gathered."""
        for conn, args in zip(self._conns, per_block_args[1:]):
            conn.send((cmd, args))
        try:
            mine = getattr(self._batch, cmd)(*per_block_args[0])
        finally:
            others = self._gather()  # (every worker answers before anything is raised)
        return [mine, *others]

    def _split(self, items: Sequence) -> list:
        out, at = [], 0
        for size in self._sizes:
            out.append(items[at : at + size])
            at += size
        return out

    # ------------------------------------------------------------------ the vector API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=None if seed is None else int(seed))  # the vector's np_random
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"seed: expected {self.num_envs} seeds (one per episode), got {len(seeds)}"
                )
        obs, infos = self.reset_arrays(seeds, options)
        return obs, self._infos(infos)

    def reset_arrays(self, seeds: Sequence[int | None], options: dict | None = None):
        """Reset episode ``i`` with ``seeds[i]``: ``(obs, info list)``, the observation
        batched, one info per episode."""
        parts = self._run("reset_arrays", [(s, options) for s in self._split(list(seeds))])
        return _joined([p[0] for p in parts]), [i for p in parts for i in p[1]]

    def step(self, actions):
        obs, rew, term, trunc, infos = self.step_arrays(actions)
        return obs, rew, term, trunc, self._infos(infos)

    def step_arrays(self, actions):
        """:meth:`step` with one info per episode: ``(obs, rewards float64[N], terminated
        bool[N], truncated bool[N], info list)``.

        Raises:
            ActionError: a bad action (nothing moved in that block of episodes).
        """
        actions = list(actions) if not isinstance(actions, np.ndarray) else actions
        if len(actions) != self.num_envs:
            raise ValueError(f"actions: expected {self.num_envs} actions, got {len(actions)}")
        parts = self._run("step_arrays", [(a,) for a in self._split(actions)])
        if len(parts) == 1:
            return parts[0]
        return (
            _joined([p[0] for p in parts]),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
            np.concatenate([p[3] for p in parts]),
            [i for p in parts for i in p[4]],
        )

    def _infos(self, infos: list) -> dict:
        got = _vector_infos(infos, self.num_envs, list(range(len(infos))))
        if got is not None:
            return got
        out: dict = {}
        for i, info in enumerate(infos):
            out = self._add_info(out, info, i)
        return out

    def call(self, name: str, *args: Any) -> tuple:
        """``getattr(env, name)`` of every episode (called with ``args`` when callable)."""
        return tuple(self.call_at(None, name, args))

    def call_at(self, indices: Sequence[int] | None, name: str, args: tuple = ()) -> list:
        """:meth:`call` for the episodes ``indices`` names (None: all), in that order."""
        if indices is None:
            return [v for part in self._run("call", [(name, args)] * self.workers) for v in part]
        starts = np.cumsum([0, *self._sizes])
        out = []
        for i in indices:
            if not 0 <= i < self.num_envs:
                raise IndexError(f"episode {i}: expected an index in [0, {self.num_envs})")
            w = int(np.searchsorted(starts, i, side="right")) - 1
            local = [int(i - starts[w])]
            if w == 0:
                out += self._batch.call(name, args, local)
                continue
            self._conns[w - 1].send(("call", (name, args, local)))
            status, value = self._conns[w - 1].recv()
            if status == "error":
                raise value
            out += value
        return out

    def process_times(self) -> list[float]:
        """CPU time so far (s) of each process that steps episodes: this one, then the workers."""
        return [float(t) for t in self._run("cpu_time", [()] * self.workers)]

    def render(self):
        """One ``uint8[H, W, 3]`` picture per episode (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        return self.call("render")

    def close_extras(self, **kwargs: Any) -> None:
        self._batch.close()
        for conn in self._conns:
            try:
                conn.send(("close", ()))
                conn.recv()
            except (OSError, EOFError, BrokenPipeError):
                pass
        for proc in self._procs:
            proc.join(timeout=2.0)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=1.0)
        for conn in self._conns:
            conn.close()
        self._procs, self._conns = [], []
