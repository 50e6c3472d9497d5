"""Recorded GroupNav-v0 episodes: the environment's observations and rewards for fixed
seeds and actions, so that a refactor of the environment can be checked bit for bit.

``python tests/simcrowd/nav/nav_golden.py`` rewrites ``data/golden_episodes.json`` from the
current code (only when a change of behaviour is intended); the test compares against it.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from simcrowd.nav.rewards import RewardConfig

FILE = Path(__file__).with_name("data") / "golden_episodes.json"

#: (name, environment keywords, reset seed, steps)
CASES = [
    ("plaza-gt-holonomic", {"scenario": "plaza"}, 3, 40),
    (
        "corridor-unicycle-discrete",
        {"scenario": "nav-corridor", "robot": "unicycle", "discrete": True},
        5,
        40,
    ),
    (
        "crossing-perceived",
        {"scenario": "crossing", "observation": "perceived", "grouper": "baseline:proximity"},
        2,
        15,
    ),
    (
        "courtyard-options",
        {
            "scenario": "courtyard",
            "max_humans": 5,
            "max_groups": 2,
            "dt": 0.5,
            "substeps": 4,
            "margin": 0.5,
            "near": 2.0,
            "time_limit": 6.0,
            "v_max": 1.2,
            "radius": 0.25,
            "robot_visible": False,
            "max_walls": 3,
            "wall_range": 3.0,
            "reward": RewardConfig(progress=2.0, intrusion=-0.5, discomfort_distance=0.5),
        },
        7,
        20,
    ),
]


#: The observation keys the ``digests`` hash (those recorded first); keys added to the
#: observation later are hashed apart, in ``added_digests``, so that an addition leaves the
#: recorded digests of the older keys as they were.
DIGEST_KEYS = (
    "groups",
    "groups_mask",
    "human_group",
    "humans",
    "humans_mask",
    "robot",
    "walls",
    "walls_mask",
)


def _digest(obs: dict, keys=None) -> str:
    h = hashlib.sha256()
    keys = DIGEST_KEYS if keys is None else keys
    for key in sorted(keys):
        a = np.ascontiguousarray(obs[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def run_case(make, kwargs: dict, seed: int, steps: int) -> dict:
    """One episode of ``make(**kwargs)`` with actions from a fixed generator: the digest of
    every observation, every reward (repr), and the final episode metrics (repr)."""
    env = make(**kwargs)
    rng = np.random.default_rng(seed + 100)
    obs, _ = env.reset(seed=seed)
    added = sorted(set(obs) - set(DIGEST_KEYS))
    digests, rewards, terms, metrics = [_digest(obs)], [], [], None
    added_digests = [_digest(obs, added)]
    low, high = None, None
    if not kwargs.get("discrete"):
        low, high = env.action_space.low, env.action_space.high
    for _ in range(steps):
        if kwargs.get("discrete"):
            action = int(rng.integers(0, 81))
        else:
            action = rng.uniform(low, high).astype(np.float32)
        obs, r, te, tr, info = env.step(action)
        digests.append(_digest(obs))
        added_digests.append(_digest(obs, added))
        rewards.append(repr(float(r)))
        terms.append([repr(float(v)) for v in info["reward_terms"].values()])
        if te or tr:
            metrics = {k: repr(v) for k, v in sorted(info["episode_metrics"].items())}
            break
    env.close()
    return {
        "digests": digests,
        "added_digests": added_digests,
        "rewards": rewards,
        "terms": terms,
        "metrics": metrics,
    }


#: (policy, environment keywords, seed): one whole episode of each shipped policy.
POLICY_CASES = [
    ("straight", {"scenario": "plaza"}, 0),
    ("social-force", {"scenario": "plaza"}, 1),
    ("group-sf", {"scenario": "plaza", "robot": "unicycle"}, 2),
    ("mpc", {"scenario": "nav-corridor"}, 3),
    ("random", {"scenario": "crossing", "discrete": True}, 4),
    ("group-sf", {"scenario": "courtyard", "discrete": True}, 5),
]


def run_policy(spec: str, kwargs: dict, seed: int) -> dict:
    """One episode of a shipped policy: its record from ``run_episodes`` (values as repr)."""
    from simcrowd.nav.evaluate import run_episodes

    (rec,) = run_episodes(spec, kwargs, [seed])
    return {k: repr(v) for k, v in sorted(rec.items())}


def record(make) -> dict:
    out = {name: run_case(make, kw, seed, steps) for name, kw, seed, steps in CASES}
    out["policies"] = [run_policy(*case) for case in POLICY_CASES]
    return out


if __name__ == "__main__":
    from simcrowd.nav.env import GroupNavEnv

    FILE.write_text(json.dumps(record(GroupNavEnv), indent=1) + "\n")
    print(f"wrote {FILE}")
