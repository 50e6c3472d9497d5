"""GroupNav-v0 environment steps per second: 20 people, dt 0.25 s, ground truth and
perceived, one process and 2 vector workers.

    python benchmarks/nav_env.py --json OUT [--steps N] [--grouper SPEC]

Rows ``{"observation", "humans", "workers", "steps_per_s"}`` (workers: 1 = the env in this
process; 2 = ``gymnasium.vector.AsyncVectorEnv``, steps/s counts env steps of all workers).
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import simcrowd  # noqa: F401  (registers simcrowd/GroupNav-v0)

HUMANS = 20


def _kwargs(observation: str, grouper: str) -> dict:
    kw = dict(scenario="nav-plaza", observation=observation, max_humans=HUMANS, dt=0.25)
    if observation == "perceived":
        kw["grouper"] = grouper
    return kw


def one_process(observation: str, steps: int, grouper: str) -> float:
    env = gym.make("simcrowd/GroupNav-v0", **_kwargs(observation, grouper)).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-0.5, 1.0, (steps, 2)).astype(np.float32)
    for a in acts[:10]:
        env.step(a)
    t = time.perf_counter()
    for a in acts:
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
    return steps / (time.perf_counter() - t)


def vector(observation: str, steps: int, grouper: str, workers: int = 2) -> float:
    kw = _kwargs(observation, grouper)
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("simcrowd/GroupNav-v0", **kw) for _ in range(workers)])
    try:
        envs.reset(seed=list(range(workers)))
        envs.action_space.seed(0)
        for _ in range(5):
            envs.step(envs.action_space.sample())
        n = max(1, steps // workers)
        t = time.perf_counter()
        for _ in range(n):
            envs.step(envs.action_space.sample())
        return n * workers / (time.perf_counter() - t)
    finally:
        envs.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", required=True)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--grouper", default="pretrained")
    args = ap.parse_args(argv)
    rows = []
    for obs in ("ground_truth", "perceived"):
        steps = args.steps if obs == "ground_truth" else max(50, args.steps // 4)
        for workers, fn in ((1, one_process), (2, vector)):
            sps = fn(obs, steps, args.grouper)
            rows.append({"observation": obs, "humans": HUMANS, "workers": workers, "steps_per_s": round(sps, 1)})
            print(json.dumps(rows[-1]), flush=True)
    with open(args.json, "w", encoding="utf-8") as f:
        json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
