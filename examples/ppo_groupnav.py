"""Train PPO on ``simcrowd/GroupNav-v0`` and evaluate it next to the baselines.

Needs the ``rl`` extra (``pip install 'simcrowd-groupdet[rl]'``: stable-baselines3).

    python examples/ppo_groupnav.py --out runs/ppo_courtyard
    # then, on evaluation seeds the training never used (done at the end unless --no-eval):
    simcrowd nav-eval --policy random --policy straight --policy social-force --policy group-sf \\
        --policy mpc --policy sb3:runs/ppo_courtyard/model.zip --scenario courtyard \\
        --episodes 100 --seed 1000 --json runs/ppo_courtyard/eval.json

What it does: makes ``--envs`` copies of the environment (``--scenario``, default
``courtyard``, the learning scenario: ``simcrowd/scenarios/nav/courtyard.yaml``; ground-truth
observations, a holonomic robot, continuous actions or CrowdNav's 81 with ``--discrete``)
with the reward of CrowdNav++'s scale (goal ``--goal``, collision ``--collision``,
potential-based progress ``--progress`` per meter, the group terms ``--intrusion`` per
second and ``--cut-through`` per crossing: a :class:`simcrowd.nav.rewards.RewardConfig`
passed through ``gymnasium.make``), normalises observations (and rewards) with
stable-baselines3's ``VecNormalize``, trains PPO with ``MultiInputPolicy`` (the observation
is a ``Dict``) on the CPU for ``--steps`` environment steps, and writes to ``--out``:

- ``model.zip``: the model (``sb3:OUT/model.zip`` for ``simcrowd nav-eval``);
- ``model.vecnormalize.pkl``: the observation statistics, which nav-eval loads with the
  model (the file beside ``STEM.zip`` named ``STEM.vecnormalize.pkl``);
- ``train.json``: the options, seeds, stable-baselines3 version, training time (s), the
  environment's settings (``nav``: a :class:`~simcrowd.nav.config.NavConfig` mapping, which
  ``load_nav_config(train.json, section="nav")`` and ``nav-eval --config`` read) and the
  learning curve (success and collision rates of the last 100 training episodes, printed
  every twentieth of ``--steps``);
- ``eval.json``: ``simcrowd nav-eval`` of the model and the baselines on ``--eval-episodes``
  episodes, seeds ``--eval-seed`` (1000) on (unless ``--no-eval``).

Seeds: worker ``i`` resets once with seed ``--seed + i`` and its later episodes continue
that worker's random stream, so training never resets with an evaluation seed (nav-eval
resets episode ``k`` with seed ``--eval-seed + k``). Choose options on a validation seed
range (say ``nav-eval --seed 5000``), not on the evaluation seeds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

#: Observation keys VecNormalize scales (the float features; masks and group rows are left as they are).
NORM_KEYS = ("robot", "humans", "groups", "walls")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--scenario",
        default="courtyard",
        help="navigation scenario (default courtyard, the learning scenario)",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=40_000,
        help="training environment steps, all workers together, rounded up to whole rollouts (default 40000)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="training seed: PPO's and the workers' first resets (default 0)",
    )
    p.add_argument("--envs", type=int, default=2, help="environment copies (default 2)")
    p.add_argument(
        "--subproc",
        action="store_true",
        help="run the copies in subprocesses (SubprocVecEnv) instead of in turn",
    )
    p.add_argument(
        "--discrete",
        action="store_true",
        help="CrowdNav's 81 discrete actions instead of continuous ones",
    )
    p.add_argument(
        "--goal", type=float, default=10.0, help="reward on reaching the goal (default 10)"
    )
    p.add_argument(
        "--collision",
        type=float,
        default=-5.0,
        help="reward on a collision (default -5; CrowdNav++'s -20 taught the robot to stay put)",
    )
    p.add_argument(
        "--progress",
        type=float,
        default=2.0,
        help="reward per meter of progress toward the goal (potential-based; default 2, as CrowdNav++)",
    )
    p.add_argument(
        "--discomfort-distance",
        type=float,
        default=0.2,
        help="m from people under which discomfort is charged (default 0.2, CrowdNav's)",
    )
    p.add_argument(
        "--discomfort-scale",
        type=float,
        default=5.0,
        help="discomfort reward per m under --discomfort-distance per s (default 5)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=0.0,
        help="reward at the time limit (default 0, as CrowdNav)",
    )
    p.add_argument(
        "--intrusion",
        type=float,
        default=-2.5,
        help="reward per second in a group space (default -2.5)",
    )
    p.add_argument(
        "--cut-through",
        type=float,
        default=-2.5,
        help="reward per group cut through (default -2.5)",
    )
    p.add_argument("--no-normalize", action="store_true", help="train without VecNormalize")
    p.add_argument(
        "--n-steps",
        type=int,
        default=256,
        help="PPO rollout length per environment copy (default 256)",
    )
    p.add_argument("--batch-size", type=int, default=128, help="PPO minibatch (default 128)")
    p.add_argument("--epochs", type=int, default=10, help="PPO epochs per rollout (default 10)")
    p.add_argument("--lr", type=float, default=3e-4, help="learning rate (default 3e-4)")
    p.add_argument("--gamma", type=float, default=0.99, help="discount (default 0.99)")
    p.add_argument("--ent-coef", type=float, default=0.0, help="entropy bonus (default 0)")
    p.add_argument(
        "--log-std-init",
        type=float,
        default=-1.0,
        help="continuous actions: initial log standard deviation of the Gaussian policy (default -1: "
        "0.37 m/s of exploration noise on a 1 m/s robot)",
    )
    p.add_argument(
        "--net",
        type=int,
        nargs="+",
        default=[128, 128],
        metavar="UNITS",
        help="hidden layers of the policy and value networks (default 128 128)",
    )
    p.add_argument(
        "--out",
        required=True,
        help="output folder (model.zip, model.vecnormalize.pkl, train.json, eval.json)",
    )
    p.add_argument(
        "--eval-episodes", type=int, default=100, help="nav-eval episodes per policy (default 100)"
    )
    p.add_argument(
        "--eval-seed", type=int, default=1000, help="first nav-eval episode seed (default 1000)"
    )
    p.add_argument("--no-eval", action="store_true", help="train and save only")
    args = p.parse_args(argv)
    for name, low in (
        ("steps", 1),
        ("envs", 1),
        ("n_steps", 2),
        ("batch_size", 2),
        ("epochs", 1),
        ("eval_episodes", 1),
    ):
        if getattr(args, name) < low:
            p.error(
                f"--{name.replace('_', '-')}: expected an integer >= {low}, got {getattr(args, name)}"
            )
    if args.seed < 0 or args.eval_seed < 0:
        p.error("--seed and --eval-seed: expected integers >= 0")
    if not (args.lr > 0 and 0 < args.gamma <= 1 and args.ent_coef >= 0):
        p.error("--lr must be > 0, --gamma in (0, 1], --ent-coef >= 0")
    if any(u < 1 for u in args.net):
        p.error(f"--net: expected layer sizes >= 1, got {args.net}")
    return args


def reward_config(args: argparse.Namespace):
    """The :class:`~simcrowd.nav.rewards.RewardConfig` of the options."""
    from simcrowd.nav.rewards import RewardConfig

    return RewardConfig(
        goal=args.goal,
        collision=args.collision,
        progress=args.progress,
        discomfort_distance=args.discomfort_distance,
        discomfort_scale=args.discomfort_scale,
        timeout=args.timeout,
        intrusion=args.intrusion,
        cut_through=args.cut_through,
    )


def env_kwargs(args: argparse.Namespace) -> dict:
    """``gymnasium.make`` keyword arguments of the training environments."""
    return {
        "scenario": args.scenario,
        "observation": "ground_truth",
        "robot": "holonomic",
        "discrete": args.discrete,
        "reward": reward_config(args),
    }


def _maker(kwargs: dict):
    def make():
        import gymnasium

        import simcrowd  # noqa: F401  (registers simcrowd/GroupNav-v0)

        return gymnasium.make("simcrowd/GroupNav-v0", **kwargs)

    return make


def progress_callback(every: int, start: float):
    """A stable-baselines3 callback that keeps the training episodes' outcomes and, every
    ``every`` environment steps, prints and records the last 100 episodes' success and
    collision rates (``.curve``: ``[{"steps", "seconds", "episodes", "success", "collision"}]``)."""
    from collections import deque

    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        def __init__(self):
            super().__init__()
            self.recent: deque = deque(maxlen=100)
            self.episodes = 0
            self.curve: list[dict] = []
            self.next = every

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                m = info.get("episode_metrics")
                if m is not None:
                    self.recent.append((bool(m["success"]), bool(m["collision"])))
                    self.episodes += 1
            if self.num_timesteps >= self.next and self.recent:
                self.next += every
                n = len(self.recent)
                row = {
                    "steps": int(self.num_timesteps),
                    "seconds": round(time.perf_counter() - start, 1),
                    "episodes": self.episodes,
                    "success": sum(s for s, _ in self.recent) / n,
                    "collision": sum(c for _, c in self.recent) / n,
                }
                self.curve.append(row)
                print(
                    f"ppo_groupnav: {row['steps']} steps, {row['seconds']:.0f} s, {row['episodes']} episodes; last {n}: "
                    f"success {100 * row['success']:.0f} %, collision {100 * row['collision']:.0f} %",
                    file=sys.stderr,
                )
            return True

    return Progress()


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        import stable_baselines3
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize
    except ImportError:
        print(
            "ppo_groupnav: stable-baselines3 is not installed (pip install 'simcrowd-groupdet[rl]')",
            file=sys.stderr,
        )
        return 2
    from groupdet.errors import GroupdetError
    from groupdet.fileio import atomic_path, atomic_write_text, check_output_folder
    from simcrowd.errors import SimcrowdError
    from simcrowd.nav.config import NavConfig
    from simcrowd.nav.env import load_nav_scenario
    from simcrowd.nav.evaluate import vecnormalize_path

    # everything checked before any work: the scenario, the reward, the output folder
    try:
        load_nav_scenario(args.scenario)
        kwargs = env_kwargs(args)
        out = check_output_folder(args.out, "--out")
    except (SimcrowdError, GroupdetError, ValueError) as exc:
        print(f"ppo_groupnav: {exc}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)

    torch.set_num_threads(1)
    makers = [_maker(kwargs) for _ in range(args.envs)]
    venv = (
        SubprocVecEnv(makers, start_method="spawn")
        if args.subproc and args.envs > 1
        else DummyVecEnv(makers)
    )
    venv.seed(args.seed)
    if not args.no_normalize:
        venv = VecNormalize(
            venv, norm_obs=True, norm_reward=True, norm_obs_keys=list(NORM_KEYS), gamma=args.gamma
        )
    policy_kwargs = (
        {"net_arch": list(args.net)}
        if args.discrete
        else {"net_arch": list(args.net), "log_std_init": args.log_std_init}
    )
    n_steps = min(args.n_steps, max(2, -(-args.steps // args.envs)))
    model = PPO(
        "MultiInputPolicy",
        venv,
        n_steps=n_steps,
        batch_size=min(args.batch_size, n_steps * args.envs),
        n_epochs=args.epochs,
        learning_rate=args.lr,
        gamma=args.gamma,
        gae_lambda=0.95,
        ent_coef=args.ent_coef,
        policy_kwargs=policy_kwargs,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    start = time.perf_counter()
    callback = progress_callback(max(args.steps // 20, 1), start)
    model.learn(total_timesteps=args.steps, callback=callback)
    seconds = time.perf_counter() - start
    path = out / "model.zip"
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        model.save(fh)
    stats = vecnormalize_path(path)  # where nav-eval looks for them
    if isinstance(venv, VecNormalize):
        with atomic_path(stats) as tmp:
            venv.save(str(tmp))
    elif stats.exists():
        stats.unlink()  # a stale file from an earlier run would be loaded with this model
    venv.close()
    doc = {
        "scenario": args.scenario,
        "steps": int(model.num_timesteps),
        "seconds": round(seconds, 1),
        "seeds": [args.seed + i for i in range(args.envs)],
        "stable_baselines3": stable_baselines3.__version__,
        "options": {k: v for k, v in vars(args).items() if k != "out"},
        "reward": {
            k: getattr(kwargs["reward"], k)
            for k in (
                "goal",
                "collision",
                "discomfort_distance",
                "discomfort_scale",
                "timeout",
                "intrusion",
                "cut_through",
                "progress",
            )
        },
        # the environment's settings as a NavConfig mapping (what a training recipe's nav:
        # section holds); load_nav_config(train.json, section="nav") reads it back
        "nav": NavConfig.from_mapping(kwargs).to_dict(),
        "curve": callback.curve,
    }
    atomic_write_text(out / "train.json", json.dumps(doc, indent=1) + "\n")
    print(
        f"ppo_groupnav: trained {model.num_timesteps} steps on {args.scenario} in {seconds:.1f} s; model {path}",
        file=sys.stderr,
    )
    if args.no_eval:
        return 0

    from simcrowd.cli import main as simcrowd_main

    policies = ["random", "straight", "social-force", "group-sf", "mpc", f"sb3:{path}"]
    command = [
        "nav-eval",
        *[a for p in policies for a in ("--policy", p)],
        "--scenario",
        args.scenario,
        "--episodes",
        str(args.eval_episodes),
        "--seed",
        str(args.eval_seed),
        "--json",
        str(out / "eval.json"),
    ]
    return simcrowd_main(command + (["--discrete"] if args.discrete else []))


if __name__ == "__main__":
    sys.exit(main())
