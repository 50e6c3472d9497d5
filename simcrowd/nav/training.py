"""Training the learned navigation policy from a recipe (``simcrowd nav-train``).

Stages (:func:`train_policy`), each ending in a checkpoint in ``OUT/checkpoints/``:

1. Behaviour cloning (``bc``): the expert (``mpc``, ``group-sf`` or the ``oracle``) drives
   ``bc.episodes`` episodes per scene on training seeds (:func:`~simcrowd.nav.recipe.bc_seed`);
   then, for ``bc.dagger_rounds`` rounds, the network drives and the expert labels every step it saw
   (DAgger). After each round the network is fitted to all labels so far: mean squared error
   of the action (divided by the speed and turn-rate limits) plus ``value_weight`` times that
   of the critic against the discounted return of the episode from that step. Checkpoint
   ``bc.pt``.
2. PPO (``ppo``): stable-baselines3's PPO with :class:`TokenExtractor` (the network's
   encoder) as the features extractor, linear action and value heads taken from the warm
   start, on ``n_envs`` environments (``DummyVecEnv`` or ``SubprocVecEnv``) whose episodes
   take seeds of their own stream (:func:`~simcrowd.nav.recipe.ppo_seed`). ``timesteps`` are
   split into ``iterations``; after each, ``ppo-NNN.pt`` (the policy's and the optimiser's
   state, the learning curve so far, read with ``weights_only=True``) and ``policy.pt``.
3. The end: ``OUT/policy.pt`` (the policy: :func:`~simcrowd.nav.learned.load_checkpoint`),
   ``OUT/curve.png`` (the learning curve), ``OUT/eval.json`` (``eval.episodes`` per scene on
   evaluation seeds, below every training seed), ``OUT/log.jsonl`` (one line per BC round and
   PPO iteration).

``resume=True`` continues from the last checkpoint the folder holds (the recipe must be the
one it was started with). An interrupted run keeps its last checkpoint.
"""

from __future__ import annotations

import functools
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from groupdet.fileio import atomic_write_text

from .learned import (
    BASE_KEY,
    OBS_KEYS,
    LearnedPolicy,
    NetConfig,
    TokenEncoder,
    TokenPolicyNet,
    base_policy,
    save_checkpoint,
)
from .recipe import NavRecipe, bc_seed, ppo_seed
from .validation import select_checkpoint, validate_checkpoint

__all__ = [
    "collect",
    "imitation_loss",
    "fit_bc",
    "train_policy",
    "RUN_MARKER",
    "is_run_folder",
]

#: The file that marks a folder as a nav-train run (the recipe it was started with).
RUN_MARKER = "recipe.yaml"


def is_run_folder(path: Path) -> bool:
    """Whether ``path`` is a folder that ``nav-train`` wrote."""
    return (Path(path) / RUN_MARKER).is_file()


def _make_env(cfg: dict, first_seed: int | None = None):
    """A GroupNav-v0 environment of the config mapping; with ``first_seed`` its episodes take
    seeds ``first_seed, first_seed + 1, ...`` whatever ``reset`` is asked."""
    import gymnasium as gym

    from .env import GroupNavEnv

    env = GroupNavEnv(cfg)
    if first_seed is None:
        return env

    class SeededEpisodes(gym.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.next_seed = first_seed

        def reset(self, *, seed=None, options=None):
            self.next_seed += 1
            return self.env.reset(seed=self.next_seed - 1, options=options)

    return SeededEpisodes(env)


def net_config(recipe: NavRecipe) -> NetConfig:
    """The network's config of a recipe's ``model`` section."""
    m = recipe["model"]
    residual = None if m["residual"] == "none" else m["residual"]
    return NetConfig(m["d_model"], m["heads"], m["layers"], residual)


def _keys(net: TokenPolicyNet | NetConfig) -> tuple[str, ...]:
    cfg = net if isinstance(net, NetConfig) else net.encoder.config
    return OBS_KEYS + ((BASE_KEY,) if cfg.residual else ())


# --------------------------------------------------------------------- behaviour cloning
def _returns(rewards: list[float], gamma: float) -> list[float]:
    out, g = [0.0] * len(rewards), 0.0
    for i in range(len(rewards) - 1, -1, -1):
        g = rewards[i] + gamma * g
        out[i] = g
    return out


def collect(
    recipe: NavRecipe, round_: int, net: TokenPolicyNet | None
) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, dict[str, float]]:
    """One round of labelled steps: the expert drives (``net`` None) or the network drives and
    the expert labels (DAgger).

    Returns:
        ``(obs, actions, returns, stats)``: ``obs`` ``{key: (N, ...)}`` arrays, ``actions``
        ``float32 (N, 2)`` the expert's (for a residual network, the expert's less the base
        policy's, which ``obs`` holds as :data:`~simcrowd.nav.learned.BASE_KEY`), ``returns``
        ``float32 (N,)`` discounted returns from each step, ``stats`` the round's success and
        collision rates (of whoever drove).
    """
    from .evaluate import load_policy

    bc, gamma = recipe["bc"], recipe["ppo"]["gamma"]
    cfg = net_config(recipe)
    keys = _keys(cfg)
    obs_rows: dict[str, list] = {k: [] for k in keys}
    acts, rets, outcomes = [], [], []
    for s, scene in enumerate(recipe["scenes"]):
        env = _make_env(recipe.nav_config(scene).to_dict())
        expert = load_policy(bc["expert"], env, seed=0)  # oracle: reads env's simulation
        base = None
        if cfg.residual:
            base = base_policy(
                cfg.residual,
                env.robot_kind,
                env.v_max,
                env.w_max,
                env.dt,
                robot_visible=env.robot_visible,
            )
        driver = None
        if net is not None:
            driver = LearnedPolicy(
                net, env.robot_kind, env.v_max, env.w_max, env.dt, robot_visible=env.robot_visible
            )
        for e in range(bc["episodes"]):
            seed = bc_seed(recipe["seed"], round_, s, e)
            obs, _ = env.reset(seed=seed)
            for policy in (expert, base, driver):
                if policy is not None:
                    policy.reset(seed)
            rewards = []
            while True:
                label = expert_action = np.asarray(expert.act(obs), np.float32)
                if base is not None:
                    b = np.asarray(base.act(obs), np.float32)
                    obs_rows[BASE_KEY].append(b)
                    label = expert_action - b
                for k in OBS_KEYS:
                    obs_rows[k].append(np.asarray(obs[k], np.float32))
                acts.append(label)
                action = expert_action if driver is None else driver.act(obs)
                obs, reward, terminated, truncated, info = env.step(action)
                rewards.append(float(reward))
                if terminated or truncated:
                    break
            rets.extend(_returns(rewards, gamma))
            m = info["episode_metrics"]
            outcomes.append((bool(m["success"]), bool(m["collision"])))
        env.close()
    stats = {
        "success": float(np.mean([o[0] for o in outcomes])) if outcomes else float("nan"),
        "collision": float(np.mean([o[1] for o in outcomes])) if outcomes else float("nan"),
        "episodes": len(outcomes),
    }
    obs_arr = {k: np.stack(v) for k, v in obs_rows.items()} if acts else {}
    return obs_arr, np.array(acts, np.float32).reshape(-1, 2), np.array(rets, np.float32), stats


def imitation_loss(
    net: TokenPolicyNet,
    obs: dict[str, np.ndarray],
    actions: np.ndarray,
    action_scale: tuple[float, float],
) -> float:
    """The imitation loss of ``net`` on labelled steps: the mean squared error of its action
    means against ``actions`` ``(N, 2)``, each component divided by ``action_scale`` (the
    speed limit, m/s, and for a unicycle the turn-rate limit, rad/s)."""
    with torch.no_grad():
        pred = net({k: torch.as_tensor(v) for k, v in obs.items()})
        scale = torch.tensor(action_scale, dtype=torch.float32)
        return float((((pred - torch.as_tensor(actions)) / scale) ** 2).mean())


def fit_bc(
    net: TokenPolicyNet,
    obs: dict[str, np.ndarray],
    actions: np.ndarray,
    returns: np.ndarray,
    *,
    epochs: int,
    lr: float,
    batch_size: int,
    value_weight: float,
    action_scale: tuple[float, float],
    seed: int,
    progress: Callable[[str], None] | None = None,
) -> list[float]:
    """Fit ``net`` to the labels (see the module doc); the imitation loss (mean squared error
    of the scaled actions) of each epoch, averaged over its batches."""
    n = len(actions)
    if not n or not epochs:
        return []
    gen = torch.Generator().manual_seed(seed)
    tensors = {k: torch.as_tensor(v) for k, v in obs.items()}
    target = torch.as_tensor(actions)
    ret = torch.as_tensor(returns)
    scale = torch.tensor(action_scale, dtype=torch.float32)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    net.train()
    losses = []
    for epoch in range(epochs):
        order = torch.randperm(n, generator=gen)
        total, batches = 0.0, 0
        for i in range(0, n, batch_size):
            idx = order[i : i + batch_size]
            pred, value = net.action_and_value({k: t[idx] for k, t in tensors.items()})
            imitation = (((pred - target[idx]) / scale) ** 2).mean()
            loss = imitation + value_weight * ((value - ret[idx]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            total += float(imitation.detach())
            batches += 1
        losses.append(total / batches)
        if progress:
            progress(f"    epoch {epoch + 1}/{epochs}: imitation loss {losses[-1]:.4f}")
    net.eval()
    return losses


# --------------------------------------------------------------------- PPO
@functools.cache
def _extractor_class():
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class TokenExtractor(BaseFeaturesExtractor):
        """The learned policy's :class:`~simcrowd.nav.learned.TokenEncoder` as a
        stable-baselines3 features extractor."""

        def __init__(self, observation_space, net: dict):
            cfg = NetConfig(**net)
            super().__init__(observation_space, cfg.features_dim)
            self.encoder = TokenEncoder(cfg)

        def forward(self, observations):
            return self.encoder(observations)

    return TokenExtractor


def __getattr__(name: str):
    if name == "TokenExtractor":  # built on first use: stable-baselines3 is an extra
        return _extractor_class()
    raise AttributeError(name)


def _vec_env(recipe: NavRecipe, iteration: int):
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    ppo, scenes = recipe["ppo"], recipe["scenes"]
    fns = [
        functools.partial(
            _make_env,
            recipe.nav_config(scenes[i % len(scenes)]).to_dict(),
            ppo_seed(recipe["seed"], iteration, i),
        )
        for i in range(ppo["n_envs"])
    ]
    venv = SubprocVecEnv(fns) if ppo["vec"] == "subproc" else DummyVecEnv(fns)
    residual = recipe["model"]["residual"]
    if residual != "none":
        from .residual import residual_vec_env

        venv = residual_vec_env(venv, residual, recipe["seed"], iteration)
    return venv


def _ppo_model(recipe: NavRecipe, venv):
    from dataclasses import asdict

    from stable_baselines3 import PPO

    ppo, model = recipe["ppo"], recipe["model"]
    net = asdict(net_config(recipe))
    return PPO(
        "MultiInputPolicy",
        venv,
        learning_rate=ppo["lr"],
        n_steps=ppo["n_steps"],
        batch_size=ppo["batch_size"],
        n_epochs=ppo["epochs"],
        gamma=ppo["gamma"],
        gae_lambda=ppo["gae_lambda"],
        clip_range=ppo["clip_range"],
        ent_coef=ppo["ent_coef"],
        vf_coef=ppo["vf_coef"],
        max_grad_norm=ppo["max_grad_norm"],
        policy_kwargs={
            "features_extractor_class": _extractor_class(),
            "features_extractor_kwargs": {"net": net},
            "net_arch": {"pi": [], "vf": []},
            "log_std_init": model["log_std_init"],
        },
        seed=recipe["seed"],
        device="cpu",
        verbose=0,
    )


def _to_sb3(net: TokenPolicyNet, policy) -> None:
    policy.features_extractor.encoder.load_state_dict(net.encoder.state_dict())
    policy.action_net.load_state_dict(net.action.state_dict())
    policy.value_net.load_state_dict(net.value_head.state_dict())


def _from_sb3(policy, net: TokenPolicyNet) -> None:
    net.encoder.load_state_dict(policy.features_extractor.encoder.state_dict())
    net.action.load_state_dict(policy.action_net.state_dict())
    net.value_head.load_state_dict(policy.value_net.state_dict())


def _outcome_callback(episodes: list):
    from stable_baselines3.common.callbacks import BaseCallback

    class Outcomes(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                m = info.get("episode_metrics")
                if m is not None:
                    episodes.append((bool(m["success"]), bool(m["collision"])))
            return True

    return Outcomes()


# --------------------------------------------------------------------- the run
class _Run:
    """The files of a run folder."""

    def __init__(self, out: Path):
        self.out = out
        self.ckpt = out / "checkpoints"

    def ppo_checkpoints(self) -> list[Path]:
        return sorted(self.ckpt.glob("ppo-[0-9][0-9][0-9].pt"))


def _log(run: _Run, entry: dict) -> None:
    with open(run.out / "log.jsonl", "a", encoding="utf-8") as f:
        f.write(json.dumps(entry) + "\n")


def train_policy(
    recipe: NavRecipe,
    out: str | Path,
    *,
    resume: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Train the policy of ``recipe`` into the folder ``out`` (see the module doc); the
    folder is expected checked by the caller (empty, or a run of this recipe to resume).

    Returns:
        ``{"policy": path, "curve": path, "eval": {scene: summary}, "seconds": s}``.
    """
    say = (lambda text: print(text, file=sys.stderr, flush=True)) if progress else (lambda t: None)
    out = Path(out)
    run = _Run(out)
    run.ckpt.mkdir(parents=True, exist_ok=True)
    text = recipe.to_yaml()
    if not (out / RUN_MARKER).is_file():
        atomic_write_text(out / RUN_MARKER, text)
    torch.manual_seed(recipe["seed"])
    np.random.seed(recipe["seed"])
    torch.set_num_threads(1)
    net = TokenPolicyNet(net_config(recipe))
    robot = recipe["nav"]["robot"]
    start = time.perf_counter()
    curve: dict[str, list] = {"bc": [], "ppo": []}
    ppo_done = run.ppo_checkpoints() if resume else []
    bc_path = run.ckpt / "bc.pt"
    if resume and (ppo_done or bc_path.is_file()):
        last = ppo_done[-1] if ppo_done else bc_path
        doc = torch.load(last, map_location="cpu", weights_only=True)
        net.load_state_dict(doc["state_dict"])
        curve = doc["curve"]
        say(f"nav-train: resuming after {last.name}")
    else:
        curve = _behaviour_cloning(recipe, net, run, say, start)
        save_checkpoint(bc_path, net, robot=robot, recipe=text, extra={"curve": curve})
        validate_checkpoint(recipe, bc_path, 0, curve, say)
    wall0 = curve["ppo"][-1]["seconds"] if curve["ppo"] else time.perf_counter() - start
    if recipe["ppo"]["timesteps"]:
        _ppo(recipe, net, run, curve, ppo_done[-1] if ppo_done else None, say, wall0, text)
    extra: dict[str, Any] = {"curve": curve}
    if recipe["validate"]["episodes"]:
        best = select_checkpoint(recipe, run.ckpt, curve, say)
        net.load_state_dict(
            torch.load(run.ckpt / best["checkpoint"], weights_only=True)["state_dict"]
        )
        extra["selected"] = best
    policy_path = out / "policy.pt"
    save_checkpoint(policy_path, net, robot=robot, recipe=text, extra=extra)
    from .plots import plot_curve

    curve_path = out / "curve.png"
    plot_curve(curve, curve_path, title=f"nav-train {recipe.source or ''}".strip())
    results = evaluate_policy(recipe, policy_path, say)
    atomic_write_text(out / "eval.json", json.dumps(results, indent=1, allow_nan=False) + "\n")
    return {
        "policy": policy_path,
        "curve": curve_path,
        "eval": results,
        "seconds": time.perf_counter() - start,
    }


def _behaviour_cloning(recipe, net, run, say, start) -> dict[str, list]:
    bc = recipe["bc"]
    curve: dict[str, list] = {"bc": [], "ppo": []}
    data: list = []
    env = _make_env(recipe.nav_config(recipe["scenes"][0]).to_dict())
    scale = (env.v_max, env.v_max if env.robot_kind == "holonomic" else env.w_max)
    env.close()
    for round_ in range(bc["dagger_rounds"] + 1 if bc["episodes"] else 0):
        who = bc["expert"] if round_ == 0 else "network (DAgger)"
        say(f"nav-train: BC round {round_}: {who} drives {bc['episodes']} episodes per scene")
        obs, acts, rets, stats = collect(recipe, round_, None if round_ == 0 else net)
        data.append((obs, acts, rets))
        all_obs = {k: np.concatenate([d[0][k] for d in data]) for k in _keys(net)}
        all_acts = np.concatenate([d[1] for d in data])
        all_rets = np.concatenate([d[2] for d in data])
        say(
            f"  {len(acts)} steps (all {len(all_acts)}); driver's success {stats['success']:.2f}, "
            f"collision {stats['collision']:.2f}"
        )
        losses = fit_bc(
            net,
            all_obs,
            all_acts,
            all_rets,
            epochs=bc["epochs"],
            lr=bc["lr"],
            batch_size=bc["batch_size"],
            value_weight=bc["value_weight"],
            action_scale=scale,
            seed=recipe["seed"] * 100 + round_,
            progress=say,
        )
        entry = {
            "stage": "bc",
            "round": round_,
            "steps": len(all_acts),
            "driver_success": stats["success"],
            "driver_collision": stats["collision"],
            "loss": losses,
            "seconds": time.perf_counter() - start,
        }
        curve["bc"].append(entry)
        _log(run, entry)
    return curve


def _ppo(recipe, net, run, curve, last, say, wall0, text) -> None:
    ppo = recipe["ppo"]
    per_iter = ppo["timesteps"] // ppo["iterations"]
    first = 0
    venv = _vec_env(recipe, 0)
    model = _ppo_model(recipe, venv)
    _to_sb3(net, model.policy)
    if last is not None:
        doc = torch.load(last, map_location="cpu", weights_only=True)
        model.policy.load_state_dict(doc["sb3_policy"])
        model.policy.optimizer.load_state_dict(doc["sb3_optimizer"])
        model.num_timesteps = int(doc["num_timesteps"])
        first = int(doc["iteration"]) + 1
    t0 = time.perf_counter() - wall0
    for it in range(first, ppo["iterations"]):
        if it != first or last is not None:
            venv.close()
            venv = _vec_env(recipe, it)
            model.set_env(venv)
        episodes: list = []
        model.learn(per_iter, callback=_outcome_callback(episodes), reset_num_timesteps=False)
        _from_sb3(model.policy, net)
        entry = {
            "stage": "ppo",
            "iteration": it,
            "timesteps": int(model.num_timesteps),
            "episodes": len(episodes),
            "success": float(np.mean([e[0] for e in episodes])) if episodes else None,
            "collision": float(np.mean([e[1] for e in episodes])) if episodes else None,
            "seconds": time.perf_counter() - t0,
        }
        curve["ppo"].append(entry)
        _log(run, entry)
        rates = (
            f"success {entry['success']:.2f}, collision {entry['collision']:.2f}"
            if episodes
            else "no episode ended"
        )
        say(
            f"nav-train: PPO iteration {it + 1}/{ppo['iterations']}: {entry['timesteps']} steps, "
            f"{entry['episodes']} training episodes, {rates}, {entry['seconds']:.0f} s"
        )
        extra = {
            "curve": curve,
            "iteration": it,
            "num_timesteps": int(model.num_timesteps),
            "sb3_policy": model.policy.state_dict(),
            "sb3_optimizer": model.policy.optimizer.state_dict(),
        }
        path = run.ckpt / f"ppo-{it:03d}.pt"
        save_checkpoint(path, net, robot=recipe["nav"]["robot"], recipe=text, extra=extra)
        if (it + 1) % recipe["validate"]["every"] == 0 or it + 1 == ppo["iterations"]:
            if validate_checkpoint(recipe, path, entry["timesteps"], curve, say):
                save_checkpoint(path, net, robot=recipe["nav"]["robot"], recipe=text, extra=extra)
    venv.close()


def evaluate_policy(recipe: NavRecipe, policy_path: Path, say) -> dict[str, Any]:
    """``{scene: summary}`` of the policy at ``policy_path`` on ``eval.episodes`` episodes per
    scene, seeds ``eval.seed ..`` (never training seeds)."""
    from .evaluate import aggregate, run_episodes, to_jsonable

    ev = recipe["eval"]
    seeds = list(range(ev["seed"], ev["seed"] + ev["episodes"]))
    results = {}
    for scene in recipe["scenes"] if seeds else []:
        records = run_episodes(f"learned:{policy_path}", recipe.nav_config(scene).to_dict(), seeds)
        summary = aggregate(records)
        results[scene] = to_jsonable(summary)
        say(
            f"nav-train: eval {scene}: success {summary['success']['rate']:.2f}, "
            f"collision {summary['collision']['rate']:.2f} ({len(seeds)} episodes, seeds "
            f"{seeds[0]}-{seeds[-1]})"
        )
    return results
