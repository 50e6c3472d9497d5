"""Train PPO on ``simcrowd/GroupNav-v0`` and evaluate it next to the baselines.

Needs the ``rl`` extra (``pip install 'simcrowd-groupdet[rl]'``: stable-baselines3).

    python examples/ppo_groupnav.py --steps 50000 --out runs/ppo_plaza
    # then, on the same seeds as the baselines (done at the end unless --no-eval):
    simcrowd nav-eval --policy straight --policy group-sf --policy mpc \\
        --policy sb3:runs/ppo_plaza/model.zip --scenario plaza --episodes 50 --seed 1000 \\
        --json runs/ppo_plaza/eval.json

What it does: makes the environment (``--scenario``, default ``plaza``; ground-truth
observations, a holonomic robot with continuous actions), trains stable-baselines3's PPO
with ``MultiInputPolicy`` (the observation is a ``Dict``) for ``--steps`` environment steps
on the CPU, saves ``OUT/model.zip``, and runs ``simcrowd nav-eval`` with the model and the
baselines (``OUT/eval.json``). Evaluation seeds start at 1000 so that they are not the
training episodes' (training resets with seeds from ``--seed``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="plaza", help="navigation scenario (default plaza)")
    parser.add_argument("--steps", type=int, default=50_000, help="training environment steps (default 50000)")
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--n-steps", type=int, default=512, help="PPO rollout length per update (default 512)")
    parser.add_argument("--progress", type=float, default=1.0,
                        help="reward per meter of progress toward the goal (potential-based shaping, as CrowdNav++; "
                             "0 = CrowdNav's sparse reward) (default 1)")
    parser.add_argument("--out", required=True, help="output folder (model.zip, eval.json)")
    parser.add_argument("--eval-episodes", type=int, default=20, help="nav-eval episodes per policy (default 20)")
    parser.add_argument("--no-eval", action="store_true", help="train and save only")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: expected an integer >= 1, got {args.steps}")

    try:
        import gymnasium
        from stable_baselines3 import PPO
    except ImportError:
        print("ppo_groupnav: stable-baselines3 is not installed (pip install 'simcrowd-groupdet[rl]')", file=sys.stderr)
        return 2
    import simcrowd  # noqa: F401  (registers simcrowd/GroupNav-v0)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from simcrowd.nav.rewards import RewardConfig

    env = gymnasium.make("simcrowd/GroupNav-v0", scenario=args.scenario, observation="ground_truth", robot="holonomic",
                         reward=RewardConfig(progress=args.progress))
    env.reset(seed=args.seed)
    model = PPO("MultiInputPolicy", env, n_steps=min(args.n_steps, max(args.steps, 2)),
                batch_size=min(64, args.n_steps),
                seed=args.seed, device="cpu", verbose=0)
    model.learn(total_timesteps=args.steps)
    path = out / "model.zip"
    model.save(str(path))
    env.close()
    print(f"ppo_groupnav: trained {args.steps} steps on {args.scenario}; model {path}", file=sys.stderr)
    if args.no_eval:
        return 0

    from simcrowd.cli import main as simcrowd_main

    return simcrowd_main(["nav-eval", "--policy", "random", "--policy", "straight", "--policy", "group-sf", "--policy", "mpc",
                          "--policy", f"sb3:{path}", "--scenario", args.scenario, "--episodes", str(args.eval_episodes),
                          "--seed", "1000", "--json", str(out / "eval.json")])


if __name__ == "__main__":
    sys.exit(main())
