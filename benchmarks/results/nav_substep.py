"""An experiment, not a feature: perceived navigation with the camera sensed at every
simulation substep (8 images a second with the env's dt 0.25 s and 2 substeps) instead of
once an env step, every image going to the people tracker; the grouper's window keeps one
frame an env step. ``docs/logs/nav-substep-sensing.md`` has the question and the readings.

    python -m benchmarks.results.nav_substep START EPISODES SCENE[,SCENE...] OUT.json

``mpc`` on perceived observations, seeds START .. START + EPISODES - 1 of each scene, once as
the environment is and once with the substep images, in two processes (one job a process,
so that a patched process never runs an unpatched job).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import sys
from dataclasses import replace


def _track_only(per, frame, rng, t: float) -> None:
    """One image between env steps: its measurements (:meth:`Perception.measure
    <simcrowd.nav.perception.Perception.measure>`) to the tracker at time ``t`` s, without a
    window row."""
    _, _, person, z, R = per.measure(frame, rng)
    per.tracker.step(t, z, R, person)


def _patch() -> None:
    from simcrowd.crowd.state import RobotPose
    from simcrowd.nav.env import GroupNavEnv

    def step(self, action):
        self.begin_step(action)
        per = self._perception
        for i in range(self.substeps):
            self.sim.step()
            if per is not None and i < self.substeps - 1:
                _, _, vx, vy = self._pending
                st = self.sim.frame_state(10_000_000 + 10 * self._frame_index + i)
                frame = replace(st, robot=RobotPose(*self._robot_xy(), self.yaw, vx, vy))
                t = (per._steps - 1 + (i + 1) / self.substeps) * per.dt
                _track_only(per, frame, self._sensor_rng, t)
        return self.finish_step()

    GroupNavEnv.step = step


def _job(args):
    scene, seeds, mode = args
    if mode == "substeps":
        _patch()
    from simcrowd.nav.evaluate import run_episodes

    return run_episodes("mpc", dict(scenario=scene, observation="perceived"), seeds)


def _arguments(argv: list[str]) -> tuple[int, int, list[str], str]:
    """``(start, episodes, scenes, out)``, every one checked before any work.

    Raises:
        SimcrowdError: a bad argument, named."""
    from groupdet.fileio import check_output_file
    from simcrowd.errors import SimcrowdError
    from simcrowd.nav.scenes import load_nav_scenario

    if len(argv) != 4:
        raise SimcrowdError("expected START EPISODES SCENE[,SCENE...] OUT.json")
    try:
        start, n = int(argv[0]), int(argv[1])
    except ValueError:
        raise SimcrowdError(f"START and EPISODES: expected integers, got {argv[:2]}") from None
    if start < 0 or n < 2:
        raise SimcrowdError(f"START >= 0 and EPISODES >= 2 expected, got {start} and {n}")
    scenes = argv[2].split(",")
    for scene in scenes:
        load_nav_scenario(scene)  # an unknown scene is named here
    check_output_file(argv[3], "OUT")
    return start, n, scenes, argv[3]


def main(argv: list[str]) -> int:
    from groupdet.errors import GroupdetError
    from simcrowd.errors import SimcrowdError

    try:
        start, n, scenes, out = _arguments(argv)
    except (SimcrowdError, GroupdetError) as exc:
        print(f"nav_substep: {exc}", file=sys.stderr)
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    seeds = list(range(start, start + n))
    jobs = [
        (scene, part, mode)
        for scene in scenes
        for mode in ("step", "substeps")
        for part in (seeds[: n // 2], seeds[n // 2 :])
    ]
    with mp.get_context("fork").Pool(2, maxtasksperchild=1) as pool:
        done = pool.map(_job, jobs, chunksize=1)
    table: dict[str, list] = {}
    for (scene, _, mode), records in zip(jobs, done):
        table.setdefault(f"{scene}/{mode}", []).extend(records)
    for key, records in table.items():
        ok = sum(bool(r["success"]) for r in records)
        hit = sum(bool(r["collision"]) for r in records)
        print(f"{key}: success {ok} / {len(records)}, collision {hit}", flush=True)
    from groupdet.fileio import atomic_write_text

    atomic_write_text(out, json.dumps(table, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
