"""GroupNav-v0 environment steps per second: 20 people, dt 0.25 s, ground truth and
perceived, one process and 2 vector workers, the batched env with 1, 8 and 32 episodes;
peers in the same run.

    python -m benchmarks.nav_env --json OUT [--steps N] [--grouper SPEC] [--socnavgym-python PATH]
                                 [--no-peers] [--envs 1,8,32] [--batch-workers 0,2] [--repeat R]
                                 [--group-batch]

Batched rows (``"batched": true``): ``gym.make_vec("simcrowd/GroupNav-v0", num_envs=envs,
workers=W)`` (:class:`simcrowd.nav.vector.GroupNavVectorEnv`; ``workers`` 0: every episode in
this process, else that many processes, this one included), random actions from its action
space after 10 steps, ``steps_per_s`` counting the env steps of all episodes per second of
wall-clock time, ``vs_single`` its ratio to the one-process row of the same observation
measured just before in the same run; ``cpu_steps_per_s`` per second of CPU time of all the
env's processes together (``time.process_time`` of each) and ``cpu_vs_single`` its ratio to
the single env's ``cpu_steps_per_s``; ``busiest_cpu_steps_per_s`` per CPU second of its
busiest process (what the processes would give with a core each and no waiting). With the
``crowdnav-orca`` peer measured, every row of ours with a CPU rate also carries
``vs_crowdnav`` and ``cpu_vs_crowdnav``: its wall-clock and CPU rates over the peer's of the
same run. ``--repeat R`` measures each row of ours (and the ``crowdnav-orca`` peer) R times
and keeps the run with the most steps per CPU second (on a shared machine, the least
disturbed). ``--group-batch`` adds the perceived batched rows again with the vector env's
``group_batch=True`` (``"group_batch": true``: the grouper reads the windows of all the
episodes of a process in one call; not bit for bit the single env's with a learned grouper).
At the end a table of the ratios is printed.

Rows ``{"observation", "humans", "workers", "steps_per_s"}`` (workers: 1 = the env in this
process; 2 = ``gymnasium.vector.AsyncVectorEnv``, steps/s counts env steps of all workers);
one-process rows also carry ``"cpu_steps_per_s"``, env steps per second of the process's CPU
time (``time.process_time``), less disturbed by other jobs on a busy machine.
Our rows step ``scenario="nav-plaza"`` (the plaza's people: five standing groups and passers-by;
``humans`` is the observation's ``max_humans``) with a fixed random holonomic policy.

Peer rows carry ``"peer"`` (one process, the same number of steps, in the same run):

- ``"socnavgym"``: SocNavGym 0.1.1's ``SocNavGym-v1`` with 20 dynamic humans (social-force
  policy), no tables, plants or laptops, a 20 m square room, ``time_step`` 0.25 s, DSRNN
  reward, holonomic robot, random actions; run in its own interpreter (``--socnavgym-python``,
  e.g. a virtual environment made with ``--system-site-packages`` for torch, since its pins
  clash with ours: gym 0.26) by the timing script :data:`SOCNAVGYM_SCRIPT`. SocNavGym imports
  Python-RVO2 (not on the package index) and runs ORCA every step for its reference robot:
  the script lends it ``pyrvo``'s RVO2 under the ``rvo2`` names; it imports DGL for its SNGNN
  reward (DGL does not install with our torch): the script puts placeholders there that
  raise when used (the DSRNN reward never uses them). Skipped, with a note, without the
  interpreter.
- ``"crowdnav-orca"``: CrowdNav's ``CrowdSim.step`` rebuilt on ``pyrvo`` (ORCA, RVO2 2.0):
  20 humans on a circle crossing, each with its own ORCA policy instance that keeps an RVO2
  simulator of everybody and steps it (CrowdNav's ``ORCA.predict``: positions and velocities
  set each step, others' preferred velocity 0), the robot visible to them, CrowdNav's
  per-human collision check along the step, then the observation as CrowdNav builds it: a
  list of observable states per human, turned into the robot-centred rows of SARL's
  ``rotate`` (13 features per human); its row carries ``cpu_steps_per_s`` too. Skipped, with a note, without ``pyrvo``
  (``pip install .[bench]``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from collections import namedtuple

import gymnasium as gym
import numpy as np

import simcrowd  # noqa: F401  (registers simcrowd/GroupNav-v0)
from simcrowd.nav.config import NAV_GROUPER

HUMANS = 20
DT = 0.25


def _kwargs(observation: str, grouper: str) -> dict:
    kw = dict(scenario="nav-plaza", observation=observation, max_humans=HUMANS, dt=DT)
    if observation == "perceived":
        kw["grouper"] = grouper
    return kw


def one_process(observation: str, steps: int, grouper: str) -> tuple[float, float]:
    """Env steps per second of wall-clock time and per second of this process's CPU time
    (``time.process_time``, which other jobs on a busy machine disturb less)."""
    env = gym.make("simcrowd/GroupNav-v0", **_kwargs(observation, grouper)).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-0.5, 1.0, (steps, 2)).astype(np.float32)
    for a in acts[:10]:
        env.step(a)
    t, c = time.perf_counter(), time.process_time()
    for a in acts:
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
    return steps / (time.perf_counter() - t), steps / (time.process_time() - c)


def vector(observation: str, steps: int, grouper: str, workers: int = 2) -> float:
    kw = _kwargs(observation, grouper)
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("simcrowd/GroupNav-v0", **kw) for _ in range(workers)]
    )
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


def batched(
    observation: str, steps: int, grouper: str, envs: int, workers: int, group_batch: bool = False
) -> tuple:
    """Env steps per second (all episodes) of the batched env: of wall-clock time, of the CPU
    time of all its processes together, and of the busiest process's CPU time.
    ``group_batch``: the vector env's option (the grouper reads every episode's window of a
    process in one call)."""
    vec = gym.make_vec(
        "simcrowd/GroupNav-v0",
        num_envs=envs,
        workers=workers,
        group_batch=group_batch,
        **_kwargs(observation, grouper),
    )
    try:
        vec.reset(seed=0)
        vec.action_space.seed(0)
        for _ in range(10):  # as the single env's rows: a full perceived window (8 steps)
            vec.step(vec.action_space.sample())
        n = max(5, steps // envs)
        acts = [vec.action_space.sample() for _ in range(n)]
        c0 = vec.unwrapped.process_times()
        t = time.perf_counter()
        for a in acts:
            vec.step(a)
        wall = time.perf_counter() - t
        cpu = [b - a for a, b in zip(c0, vec.unwrapped.process_times())]
        return n * envs / wall, n * envs / sum(cpu), n * envs / max(cpu)
    finally:
        vec.close()


def _best(repeat: int, fn, *args) -> tuple:
    """``fn(*args)`` run ``repeat`` times: the run with the most steps per CPU second (its
    second value), the one least disturbed by other jobs on a shared machine."""
    return max((fn(*args) for _ in range(repeat)), key=lambda r: r[1])


def _int_list(text: str, flag: str, least: int) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        out = []
    if not out or min(out) < least:
        raise ValueError(f"{flag}: expected comma-separated integers >= {least}, got {text!r}")
    return out


# ---------------------------------------------------------------------------------- peers
ObservableState = namedtuple("ObservableState", "px py vx vy radius")


class _CrowdNavAgent:
    """A CrowdNav agent (``crowd_sim.envs.utils.agent``): holonomic, position, velocity, goal."""

    def __init__(self, px, py, gx, gy, radius=0.3, v_pref=1.0):
        self.px, self.py, self.gx, self.gy = px, py, gx, gy
        self.vx = self.vy = 0.0
        self.radius, self.v_pref = radius, v_pref
        self.sim = None

    def observable(self) -> ObservableState:
        return ObservableState(self.px, self.py, self.vx, self.vy, self.radius)

    def step(self, vx, vy, dt):
        self.px += vx * dt
        self.py += vy * dt
        self.vx, self.vy = vx, vy

    def orca(self, others: list, pyrvo, dt: float) -> tuple[float, float]:
        """CrowdNav's ``ORCA.predict``: one RVO2 simulator per agent, kept between steps."""
        params = (
            10.0,
            10,
            5.0,
            5.0,
        )  # neighbor_dist, max_neighbors, time_horizon, time_horizon_obst
        if self.sim is not None and self.sim.get_num_agents() != len(others) + 1:
            self.sim = None
        if self.sim is None:
            self.sim = pyrvo.RVOSimulator(dt, *params, 0.3, 1.0)
            self.sim.add_agent(
                (self.px, self.py), *params, self.radius + 0.01, self.v_pref, (self.vx, self.vy)
            )
            for o in others:
                self.sim.add_agent((o.px, o.py), *params, o.radius + 0.01, 1.0, (o.vx, o.vy))
        else:
            self.sim.set_agent_position(0, (self.px, self.py))
            self.sim.set_agent_velocity(0, (self.vx, self.vy))
            for i, o in enumerate(others):
                self.sim.set_agent_position(i + 1, (o.px, o.py))
                self.sim.set_agent_velocity(i + 1, (o.vx, o.vy))
        v = np.array((self.gx - self.px, self.gy - self.py))
        speed = np.linalg.norm(v)
        pref = v / speed if speed > 1 else v
        self.sim.set_agent_pref_velocity(0, (float(pref[0]), float(pref[1])))
        for i in range(len(others)):
            self.sim.set_agent_pref_velocity(i + 1, (0.0, 0.0))
        self.sim.do_step()
        return self.sim.get_agent_velocity(0).to_tuple()


def _point_to_segment_dist(x1, y1, x2, y2, x3, y3):
    """CrowdNav's ``point_to_segment_dist``: from (x3, y3) to the segment (x1, y1)-(x2, y2)."""
    px, py = x2 - x1, y2 - y1
    if px == 0 and py == 0:
        return np.linalg.norm((x3 - x1, y3 - y1))
    u = ((x3 - x1) * px + (y3 - y1) * py) / (px * px + py * py)
    u = min(max(u, 0), 1)
    return np.linalg.norm((x1 + u * px - x3, y1 + u * py - y3))


def _sarl_rows(robot: _CrowdNavAgent, obs: list) -> np.ndarray:
    """SARL's ``rotate``: the joint state of the robot and each observed human in the robot-goal frame."""
    dx, dy = robot.gx - robot.px, robot.gy - robot.py
    rot = math.atan2(dy, dx)
    c, s = math.cos(rot), math.sin(rot)
    dg = math.hypot(dx, dy)
    vx, vy = robot.vx * c + robot.vy * s, robot.vy * c - robot.vx * s
    rows = []
    for h in obs:
        vx1, vy1 = h.vx * c + h.vy * s, h.vy * c - h.vx * s
        px1, py1 = (
            (h.px - robot.px) * c + (h.py - robot.py) * s,
            (h.py - robot.py) * c - (h.px - robot.px) * s,
        )
        da = math.hypot(robot.px - h.px, robot.py - h.py)
        rows.append(
            (
                dg,
                robot.v_pref,
                0.0,
                robot.radius,
                vx,
                vy,
                px1,
                py1,
                vx1,
                vy1,
                h.radius,
                da,
                robot.radius + h.radius,
            )
        )
    return np.array(rows, np.float32)


def crowdnav_orca(steps: int, humans: int = HUMANS, dt: float = DT) -> tuple[float, float]:
    """Env steps per second of the CrowdNav-like ORCA crowd (see the module doc): of
    wall-clock time and of this process's CPU time."""
    import pyrvo

    rng = np.random.default_rng(0)

    def crowd():
        out = []
        for k in range(humans):
            ang = 2 * math.pi * k / humans + rng.uniform(-0.1, 0.1)
            r = 6.0
            px, py = (
                r * math.cos(ang) + rng.uniform(-0.3, 0.3),
                r * math.sin(ang) + rng.uniform(-0.3, 0.3),
            )
            out.append(_CrowdNavAgent(px, py, -px, -py))
        return out, _CrowdNavAgent(0.0, -7.0, 0.0, 7.0)

    people, robot = crowd()
    acts = rng.uniform(-0.5, 1.0, (steps + 10, 2))
    t = c = None
    for k, (ax, ay) in enumerate(acts):
        if k == 10:
            t, c = time.perf_counter(), time.process_time()
        # CrowdSim.step: every human acts on the observable states of the others and the robot
        actions = []
        for h in people:
            ob = [o.observable() for o in people if o is not h] + [robot.observable()]
            actions.append(h.orca(ob, pyrvo, dt))
        dmin, collision = math.inf, False
        for h in people:
            px, py = h.px - robot.px, h.py - robot.py
            vx, vy = h.vx - ax, h.vy - ay
            d = (
                _point_to_segment_dist(px, py, px + vx * dt, py + vy * dt, 0, 0)
                - h.radius
                - robot.radius
            )
            if d < 0:
                collision = True
                break
            dmin = min(dmin, d)
        for i in range(humans):
            for j in range(i + 1, humans):
                _ = (
                    math.hypot(people[i].px - people[j].px, people[i].py - people[j].py)
                    - people[i].radius
                    - people[j].radius
                )
        end = np.array((robot.px + ax * dt, robot.py + ay * dt))
        reached = np.linalg.norm(end - np.array((robot.gx, robot.gy))) < robot.radius
        robot.step(ax, ay, dt)
        for h, (vx, vy) in zip(people, actions):
            h.step(vx, vy, dt)
        _sarl_rows(robot, [h.observable() for h in people])
        if collision or reached:
            people, robot = crowd()
    return steps / (time.perf_counter() - t), steps / (time.process_time() - c)


#: Run by ``--socnavgym-python`` as ``python -c SOCNAVGYM_SCRIPT HUMANS DT STEPS``; prints one JSON line.
SOCNAVGYM_SCRIPT = r"""
import json, sys, time, types, tempfile, os
import numpy as np
# SocNavGym runs ORCA through Python-RVO2 (``rvo2``, not on the package index) every step
# (its reference ORCA robot). Without it, the same RVO2 library through ``pyrvo`` stands in:
# the calls SocNavGym makes, renamed.
try:
    import rvo2  # noqa: F401
except ImportError:
    import pyrvo

    class PyRVOSimulator:
        def __init__(self, time_step, neighbor_dist, max_neighbors, time_horizon, time_horizon_obst, radius, max_speed):
            self._sim = pyrvo.RVOSimulator(float(time_step), float(neighbor_dist), int(max_neighbors),
                                           float(time_horizon), float(time_horizon_obst), float(radius),
                                           float(max_speed))

        def addAgent(self, position):
            return self._sim.add_agent(tuple(float(v) for v in position))

        def addObstacle(self, vertices):
            return self._sim.add_obstacle([tuple(float(v) for v in p) for p in vertices])

        def processObstacles(self):
            self._sim.process_obstacles()

        def setAgentPrefVelocity(self, i, v):
            self._sim.set_agent_pref_velocity(i, tuple(float(x) for x in v))

        def setAgentNeighborDist(self, i, d):
            self._sim.set_agent_neighbor_dist(i, float(d))

        def setAgentRadius(self, i, r):
            self._sim.set_agent_radius(i, float(r))

        def doStep(self):
            self._sim.do_step()

        def getAgentVelocity(self, i):
            return self._sim.get_agent_velocity(i).to_tuple()

    sys.modules["rvo2"] = types.SimpleNamespace(PyRVOSimulator=PyRVOSimulator)
# Its SNGNN reward (a DGL graph network) is imported at module level too; DGL does not install
# with this torch, and the DSRNN reward used here does not need it.
try:
    import dgl  # noqa: F401
except ImportError:
    def _no_sngnn(*a, **k):
        raise RuntimeError("dgl is not installed: SocNavGym's SNGNN reward is unavailable")

    class _NoSNGNN:
        '''Stands for the SNGNN model that every SocNavGym reward constructs; any use raises.'''

        def __init__(self, *a, **k):
            pass

        def __getattr__(self, name):
            _no_sngnn()
    for name, attrs in (("socnavgym.envs.utils.sngnnv2", {}), ("socnavgym.envs.utils.sngnnv2.socnav", {"SocNavDataset": _no_sngnn}),
                        ("socnavgym.envs.utils.sngnnv2.socnav_V2_API",
                         {"Human": _no_sngnn, "Object": _no_sngnn, "SNScenario": _no_sngnn, "SocNavAPI": _NoSNGNN})):
        mod = types.ModuleType(name)
        mod.__dict__.update(attrs)
        sys.modules[name] = mod
import gym, socnavgym  # noqa: E402

humans, dt, steps = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
cfg = f'''
rendering: {{resolution_view: 1000, milliseconds: 30}}
episode: {{episode_length: 100000, time_step: {dt}}}
robot: {{robot_radius: 0.25, goal_radius: 0.5, robot_type: holonomic}}
human: {{human_diameter: 0.72, human_goal_radius: 0.25, human_policy: sfm, gaze_angle: 3.14159, fov_angle: 6.2831853, prob_to_avoid_robot: 0.1}}
laptop: {{laptop_width: 0.4, laptop_length: 0.6}}
plant: {{plant_radius: 0.4}}
table: {{table_width: 1.5, table_length: 3.0}}
wall: {{wall_thickness: 0.01}}
human-human-interaction: {{interaction_radius: 0.72, interaction_goal_radius: 1.0, noise_variance: 0.0005}}
human-laptop-interaction: {{human_laptop_distance: 1.0}}
env:
  margin: 0.5
  max_advance_human: 0.14
  max_advance_robot: 0.1
  max_rotation: 0.7853981633974483
  wall_segment_size: 1.0
  speed_threshold: 0.05
  min_static_humans: 0
  max_static_humans: 0
  min_dynamic_humans: {humans}
  max_dynamic_humans: {humans}
  min_tables: 0
  max_tables: 0
  min_plants: 0
  max_plants: 0
  min_laptops: 0
  max_laptops: 0
  min_h_h_dynamic_interactions: 0
  max_h_h_dynamic_interactions: 0
  min_h_h_dynamic_interactions_non_dispersing: 0
  max_h_h_dynamic_interactions_non_dispersing: 0
  min_h_h_static_interactions: 0
  max_h_h_static_interactions: 0
  min_h_h_static_interactions_non_dispersing: 0
  max_h_h_static_interactions_non_dispersing: 0
  min_human_in_h_h_interactions: 2
  max_human_in_h_h_interactions: 3
  min_h_l_interactions: 0
  max_h_l_interactions: 0
  min_h_l_interactions_non_dispersing: 0
  max_h_l_interactions_non_dispersing: 0
  get_padded_observations: false
  set_shape: square
  add_corridors: false
  min_map_x: 20
  max_map_x: 20
  min_map_y: 20
  max_map_y: 20
  reward_file: dsrnn
  cuda_device: 0
  crowd_dispersal_probability: 0.0
  human_laptop_dispersal_probability: 0.0
  crowd_formation_probability: 0.0
  human_laptop_formation_probability: 0.0
'''
with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
    f.write(cfg)
try:
    np.random.seed(0)
    import random; random.seed(0)
    env = gym.make("SocNavGym-v1", config=f.name, disable_env_checker=True).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps + 10, 3)).astype(np.float32)
    for a in acts[:10]:
        env.step(a)
    t = time.perf_counter()
    resets = 0
    for a in acts[10:]:
        out = env.step(a)
        if out[2] or out[3]:
            env.reset(); resets += 1
    sps = steps / (time.perf_counter() - t)
    print(json.dumps({"steps_per_s": sps, "resets": resets, "humans": humans, "dt": dt}))
finally:
    os.unlink(f.name)
"""


def socnavgym(python: str, steps: int) -> tuple[float | None, str]:
    """SocNavGym's steps per second in interpreter ``python`` (None and why when it cannot run)."""
    if not python:
        return None, "no --socnavgym-python given"
    if not os.path.exists(python):
        return None, f"--socnavgym-python: no such interpreter: {python}"
    r = subprocess.run(
        [python, "-c", SOCNAVGYM_SCRIPT, str(HUMANS), str(DT), str(steps)],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    if r.returncode != 0 or not lines:
        tail = (r.stderr.strip().splitlines() or ["(no output)"])[-1]
        return None, f"socnavgym run failed (exit {r.returncode}): {tail}"
    return float(json.loads(lines[-1])["steps_per_s"]), ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", required=True)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="runs of each row; the one with the most steps per CPU second is kept",
    )
    ap.add_argument("--grouper", default=NAV_GROUPER)
    ap.add_argument(
        "--socnavgym-python", default="", help="an interpreter with socnavgym 0.1.1 installed"
    )
    ap.add_argument("--no-peers", action="store_true", help="only our rows")
    ap.add_argument("--envs", default="1,8,32", help="episodes of the batched rows")
    ap.add_argument(
        "--batch-workers", default="0,2", help="worker processes of the batched rows (0: none)"
    )
    ap.add_argument(
        "--group-batch",
        action="store_true",
        help="also the perceived batched rows with group_batch=True (one grouper call a step)",
    )
    args = ap.parse_args(argv)
    try:
        env_counts = _int_list(args.envs, "--envs", 1)
        batch_workers = _int_list(args.batch_workers, "--batch-workers", 0)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.steps < 1:
        print(
            f"error: --steps: expected a positive number of steps, got {args.steps}",
            file=sys.stderr,
        )
        return 2
    if args.repeat < 1:
        print(f"error: --repeat: expected an integer >= 1, got {args.repeat}", file=sys.stderr)
        return 2
    out_dir = os.path.dirname(os.path.abspath(args.json))
    if not os.path.isdir(out_dir):
        print(f"error: --json: no such folder: {out_dir}", file=sys.stderr)
        return 2
    if args.socnavgym_python and not os.path.exists(args.socnavgym_python):
        print(
            f"error: --socnavgym-python: no such interpreter: {args.socnavgym_python}",
            file=sys.stderr,
        )
        return 2
    rows = []
    peer: dict = {}

    def emit(row):
        rows.append(row)
        print(json.dumps(row), flush=True)

    ratios = []
    for obs in ("ground_truth", "perceived"):
        steps = args.steps if obs == "ground_truth" else max(50, args.steps // 4)
        sps, cpu = _best(args.repeat, one_process, obs, steps, args.grouper)
        emit(
            {
                "observation": obs,
                "humans": HUMANS,
                "workers": 1,
                "steps_per_s": round(sps, 1),
                "cpu_steps_per_s": round(cpu, 1),
            }
        )
        together = (False, True) if obs == "perceived" and args.group_batch else (False,)
        for gb, workers, envs in (
            (g, w, e) for g in together for w in batch_workers for e in env_counts
        ):
            if workers > envs:
                continue
            b_sps, b_cpu, b_busiest = _best(
                args.repeat, batched, obs, steps, args.grouper, envs, workers, gb
            )
            row = {
                "observation": obs,
                "humans": HUMANS,
                "batched": True,
                "envs": envs,
                "workers": workers,
                **({"group_batch": True} if gb else {}),
                "steps_per_s": round(b_sps, 1),
                "vs_single": round(b_sps / sps, 2),
                "cpu_steps_per_s": round(b_cpu, 1),
                "cpu_vs_single": round(b_cpu / cpu, 2),
                "busiest_cpu_steps_per_s": round(b_busiest, 1),
            }
            emit(row)
            ratios.append(row)
        emit(
            {
                "observation": obs,
                "humans": HUMANS,
                "workers": 2,
                "steps_per_s": round(vector(obs, steps, args.grouper), 1),
            }
        )
    if not args.no_peers:
        peer_steps = max(50, args.steps // 4)
        try:
            import pyrvo  # noqa: F401

            p_sps, p_cpu = _best(args.repeat, crowdnav_orca, peer_steps)
            peer = {
                "peer": "crowdnav-orca",
                "observation": "ground_truth",
                "humans": HUMANS,
                "workers": 1,
                "steps_per_s": round(p_sps, 1),
                "cpu_steps_per_s": round(p_cpu, 1),
            }
            emit(peer)
        except ImportError:
            emit(
                {
                    "peer": "crowdnav-orca",
                    "humans": HUMANS,
                    "workers": 1,
                    "steps_per_s": None,
                    "note": "pyrvo not installed (pip install .[bench])",
                }
            )
        sps, why = socnavgym(args.socnavgym_python, max(20, args.steps // 20))
        row = {
            "peer": "socnavgym",
            "observation": "ground_truth",
            "humans": HUMANS,
            "workers": 1,
            "steps_per_s": None if sps is None else round(sps, 1),
        }
        if why:
            row["note"] = why
        emit(row)
    if peer:  # every row of ours against the CrowdNav-like peer of the same run
        for r in rows:
            if "peer" not in r and r.get("cpu_steps_per_s"):
                r["vs_crowdnav"] = round(r["steps_per_s"] / peer["steps_per_s"], 2)
                r["cpu_vs_crowdnav"] = round(r["cpu_steps_per_s"] / peer["cpu_steps_per_s"], 2)
    if ratios:
        print("\nbatched env against the single env of the same run (steps/s, ratio):")
        print(
            f"{'observation':<19} {'envs':>4} {'workers':>7} {'steps/s':>9} {'x single':>8}"
            f" {'cpu steps/s':>11} {'x single':>8} {'busiest':>8} {'x crowdnav':>10}"
            f" {'cpu x crowdnav':>14}"
        )
        for r in ratios:
            print(
                f"{r['observation'] + (' (gb)' if r.get('group_batch') else ''):<19} {r['envs']:>4} {r['workers']:>7} "
                f"{r['steps_per_s']:>9.0f} {r['vs_single']:>8.2f} {r['cpu_steps_per_s']:>11.0f}"
                f" {r['cpu_vs_single']:>8.2f} {r['busiest_cpu_steps_per_s']:>8.0f}"
                f" {r.get('vs_crowdnav', float('nan')):>10.2f}"
                f" {r.get('cpu_vs_crowdnav', float('nan')):>14.2f}"
            )
    from groupdet.fileio import atomic_write_text

    atomic_write_text(args.json, json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
