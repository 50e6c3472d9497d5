"""An experiment, not a feature: ``mpc`` with each nearby person's constant-velocity forecast
corrected by a regression learnt from simulated episodes (the displacement 1 s ahead minus
the constant-velocity one, from features of the observation alone).
``docs/logs/nav-steering-predict.md`` has the question and the readings.

    python -m benchmarks.results.nav_learned_predict train SCENE[,SCENE...] MODEL.pkl
    PREDICTOR=MODEL.pkl simcrowd nav-eval --policy benchmarks.results.nav_learned_predict:LearnedPredictMPC ...

``train`` drives ``mpc`` with ground truth on seeds 660600-660639 of each scene, fits one
scikit-learn ``HistGradientBoostingRegressor`` per axis (the ``bench`` extra) to the people
within 3 m, and prints the 1 s error of both forecasts on seeds 660640-660659.
"""

from __future__ import annotations

import math
import os
import pickle
import sys

import numpy as np

from simcrowd.nav.mpc import SamplingMPC
from simcrowd.nav.observation import parse_observation


def features(o) -> np.ndarray:
    """``float[M, 13]`` per observed person, from the observation only: position (m) and
    velocity (m/s) in the robot frame, the robot's velocity, distance, closing speed, the
    nearest other person's relative position and velocity, whether they share a group."""
    pos, vel = o.human_pos, o.human_vel
    M = len(pos)
    d = np.linalg.norm(pos, axis=1)
    rv = np.asarray(o.velocity, float)
    rel = vel - rv[None]
    closing = -(rel * pos).sum(1) / np.maximum(d, 1e-6)
    nb = np.zeros((M, 4))
    nb[:, :2] = 9.0
    same = np.zeros(M)
    if M > 1:
        D = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
        np.fill_diagonal(D, np.inf)
        j = D.argmin(1)
        nb = np.c_[pos[j] - pos, vel[j] - vel]
        g = o.human_group
        same = ((g[j] == g) & (g >= 0)).astype(float)
    return np.c_[pos, vel, np.repeat(rv[None], M, 0), d, closing, nb, same]


def collect(scene: str, seeds) -> tuple[np.ndarray, np.ndarray]:
    """Features ``float[N, 13]`` and 1 s residuals ``float[N, 2]`` m of the people within 3 m."""
    import gymnasium as gym

    import simcrowd.nav  # noqa: F401  (registers the environment)

    X, Y = [], []
    for seed in seeds:
        env = gym.make("simcrowd/GroupNav-v0", scenario=scene)
        obs, _ = env.reset(seed=seed)
        pol = SamplingMPC.from_env(env, seed=seed)
        pol.reset(seed)
        frames, done = [], False
        while not done:
            base = env.unwrapped
            sim = base.sim
            o = parse_observation(obs)
            x0 = np.array(sim.world._robot.position)
            c, s = math.cos(base.yaw), math.sin(base.yaw)
            rot = np.array([[c, -s], [s, c]])
            loc = (sim.people.position - x0) @ rot
            # observed rows -> pids (ground truth: exact positions)
            if len(o.human_pos):
                dd = np.linalg.norm(o.human_pos[:, None] - loc[None], axis=-1)
                pids = sim.people.pid[dd.argmin(1)]
            else:
                pids = np.zeros(0, int)
            frames.append(
                dict(
                    o=o,
                    pids=pids,
                    x0=x0,
                    rot=rot,
                    allpid=sim.people.pid.copy(),
                    allpos=sim.people.position.copy(),
                )
            )
            obs, r, term, trunc, info = env.step(pol.act(obs))
            done = term or trunc
        for t in range(len(frames) - 4):
            f, f1 = frames[t], frames[t + 4]
            if not len(f["pids"]):
                continue
            F = features(f["o"])
            for k, pid in enumerate(f["pids"]):
                if np.linalg.norm(f["o"].human_pos[k]) > 3.0:
                    continue
                j = np.nonzero(f1["allpid"] == pid)[0]
                if not j.size:
                    continue
                fut = (f1["allpos"][j[0]] - f["x0"]) @ f["rot"]
                X.append(F[k])
                Y.append(fut - (f["o"].human_pos[k] + f["o"].human_vel[k]))
    return np.array(X), np.array(Y)


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[0] != "train":
        print(__doc__.strip().splitlines()[4].strip(), file=sys.stderr)
        return 2
    from sklearn.ensemble import HistGradientBoostingRegressor

    scenes = argv[1].split(",")
    tr = [collect(s, range(660600, 660640)) for s in scenes]
    te = [collect(s, range(660640, 660660)) for s in scenes]
    x_tr, y_tr = np.concatenate([a for a, _ in tr]), np.concatenate([b for _, b in tr])
    x_te, y_te = np.concatenate([a for a, _ in te]), np.concatenate([b for _, b in te])
    models = [
        HistGradientBoostingRegressor(max_iter=300, learning_rate=0.05, random_state=0).fit(
            x_tr, y_tr[:, i]
        )
        for i in range(2)
    ]
    pred = np.stack([m.predict(x_te) for m in models], 1)
    e_cv, e_l = np.linalg.norm(y_te, axis=1), np.linalg.norm(y_te - pred, axis=1)
    print(f"train {len(x_tr)} person-steps, test {len(x_te)}")
    print(
        f"constant velocity: mean {e_cv.mean():.3f} m, 90th percentile {np.percentile(e_cv, 90):.3f}"
    )
    print(
        f"learned residual: mean {e_l.mean():.3f} m, 90th percentile {np.percentile(e_l, 90):.3f}"
    )
    with open(argv[2], "wb") as f:
        pickle.dump(models, f)
    return 0


class LearnedPredictMPC(SamplingMPC):
    """``mpc`` whose people within 3 m are foreseen at constant velocity plus the learnt 1 s
    residual, grown as ``(t / 1 s)^2`` over the rollout (the model file in ``$PREDICTOR``)."""

    name = "mpc-learned-predict"
    _models = None

    def predict_people(self, o, t: np.ndarray) -> np.ndarray:
        q = o.human_pos[None] + o.human_vel[None] * t[:, None, None]
        near = np.linalg.norm(o.human_pos, axis=1) <= 3.0 if len(o.human_pos) else np.zeros(0, bool)
        if not near.any():
            return q
        if LearnedPredictMPC._models is None:
            with open(os.environ["PREDICTOR"], "rb") as f:
                LearnedPredictMPC._models = pickle.load(f)
        x = features(o)[near]
        res = np.stack([m.predict(x) for m in LearnedPredictMPC._models], 1)
        q[:, near] += (np.minimum(t, 1.0) ** 2)[:, None, None] * res[None]
        return q


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
