"""A diagnostic, not a feature: how ``mpc``'s collisions form. For every episode that ends in
a collision, the steps from 4 before the trap (the run of steps at which every candidate
met somebody, ``cost >= 50``) to the collision: the true distance to the person hit (m),
how far the nearest perceived person was from them (m; ``MISS`` beyond 0.5 m) and the
chosen plan's cost. ``docs/nav.md`` ("What perception costs") has a reading.

    python -m benchmarks.results.nav_traps SCENE START EPISODES [ground_truth|perceived]
"""

from __future__ import annotations

import math
import sys

import numpy as np


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4) or (len(argv) == 4 and argv[3] not in ("ground_truth", "perceived")):
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    try:
        scene, start, n = argv[0], int(argv[1]), int(argv[2])
    except ValueError:
        print("nav_traps: START and EPISODES are integers", file=sys.stderr)
        return 2
    import gymnasium as gym

    import simcrowd.nav  # noqa: F401  (registers the environment)
    from simcrowd.nav.mpc import SamplingMPC
    from simcrowd.nav.observation import parse_observation

    observation = argv[3] if len(argv) == 4 else "perceived"
    collisions = trapped = 0
    for seed in range(start, start + n):
        env = gym.make("simcrowd/GroupNav-v0", scenario=scene, observation=observation)
        obs, _ = env.reset(seed=seed)
        policy = SamplingMPC.from_env(env, seed=seed)
        policy.reset(seed)
        steps, done = [], False
        while not done:
            o = parse_observation(obs)
            v_max = policy._limits(o)
            actions = policy.candidates(v_max)
            costs = policy.costs(o, actions)
            best = int(np.argmin(costs))
            base = env.unwrapped
            x0, y0 = base.sim.world._robot.position
            c, s = math.cos(base.yaw), math.sin(base.yaw)
            local = (base.sim.people.position - np.array([x0, y0])) @ np.array([[c, -s], [s, c]])
            steps.append((o, float(costs[best]), local, base.sim.people.pid.copy()))
            obs, _, term, trunc, info = env.step(policy._finish(actions[best], v_max))
            done = term or trunc
            if not info["events"].get("collision"):
                continue
            collisions += 1
            p, (xr, yr) = base.sim.people, base.sim.world._robot.position
            gap = np.hypot(p.position[:, 0] - xr, p.position[:, 1] - yr) - p.radius - base.radius
            if not len(gap) or gap.min() >= 0:
                print(seed, "a wall")
                continue
            pid = int(p.pid[np.argmin(gap)])
            first = len(steps) - 1
            while first > 0 and steps[first - 1][1] >= 50:
                first -= 1
            trapped += steps[-1][1] >= 50
            trail = []
            for o_b, cost, local_b, pid_b in steps[max(0, first - 4) :]:
                row = np.flatnonzero(pid_b == pid)
                if not row.size:
                    trail.append("absent")
                    continue
                true = local_b[row[0]]
                err = (
                    np.linalg.norm(o_b.human_pos - true, axis=1).min()
                    if len(o_b.human_pos)
                    else 9.0
                )
                seen = f"{err:.2f}" if err < 0.5 else "MISS"
                trail.append(f"d{np.linalg.norm(true):.1f}/{seen}/c{cost:.0f}")
            print(seed, f"trapped {len(steps) - first} steps:", " ".join(trail), flush=True)
    print(f"collisions {collisions} of {n}, trapped at the last step {trapped}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
