"""``simcrowd/GroupNav-v0``: a gymnasium environment for group-aware robot navigation.

A robot drives to a goal through a simulated crowd (:class:`~simcrowd.crowd.simulation.Simulation`)
whose people walk and stand in labelled social groups. Interface (``docs/navigation.md``):

- ``reset(seed, options) -> (obs, info)``, ``step(action) -> (obs, reward, terminated,
  truncated, info)`` (gymnasium >= 1.0). All randomness comes from ``self.np_random``: the
  simulation's seed, the start and the goal, the sensor noise are drawn from it.
- Observations: a ``Dict`` of ``robot`` (9), ``humans`` (max_humans x 7) with
  ``humans_mask``, ``groups`` (max_groups x 8) with ``groups_mask`` and ``human_group``, all
  in the robot frame (x forward, y left), and ``walls`` (max_walls x 4: the nearest wall and
  obstacle segments clipped to ``wall_range`` m, as end points) with ``walls_mask``; the
  walls come from the scenario's map in both observation kinds. ``ground_truth`` fills them from the world;
  ``perceived`` from the sensor model's tracks at the current step (a robot-mounted
  panorama: positions back-projected from the boxes) grouped by a
  :class:`groupdet.grouper.Grouper`; what is true is then in ``info["truth"]``.
- Actions: holonomic ``(v_forward, v_left)`` or unicycle ``(v, omega)``, a ``Box`` or
  ``Discrete(81)``.
- Each step of ``dt`` s runs ``substeps`` simulation steps of ``dt / substeps`` s.
- Reward: :mod:`~simcrowd.nav.rewards`; metrics at the end: :mod:`~simcrowd.nav.metrics`;
  group spaces and cut-throughs: :mod:`~simcrowd.nav.groupspace`.

Shipped scenarios live in ``simcrowd/scenarios/nav/``; ``scenario="plaza"`` or ``"nav-plaza"`` names
``simcrowd/scenarios/nav/plaza.yaml``, anything else is a path to a scenario file with a ``nav:``
section.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..crowd.agents import APPROACH, QUEUE, STAND, WALK
from ..crowd.forces import clip_ufunc as _clip
from ..crowd.simulation import Simulation
from ..crowd.state import FrameState, RobotPose
from ..crowd.steering import Walls
from ..errors import ScenarioError
from ..scenario import SCENARIOS_DIR, RobotSpec, Scenario, open_scenario
from .groupspace import DEFAULT_MARGIN, group_spaces, label_sizes, nearby_group_spaces
from .metrics import EpisodeRecorder, people_slowdown
from .rewards import REWARD_TERMS, RewardConfig, reward_terms

__all__ = [
    "GroupNavEnv",
    "NAV_SCENARIOS_DIR",
    "load_nav_scenario",
    "discrete_actions",
    "HUMAN_FEATURES",
    "GROUP_FEATURES",
    "ROBOT_FEATURES",
    "WALL_FEATURES",
    "wall_features",
]

#: Folder of the shipped navigation scenarios.
NAV_SCENARIOS_DIR = SCENARIOS_DIR / "nav"
ROBOT_FEATURES = (
    "goal_x",
    "goal_y",
    "goal_distance",
    "vx",
    "vy",
    "cos_heading",
    "sin_heading",
    "radius",
    "v_max",
)
HUMAN_FEATURES = ("px", "py", "vx", "vy", "radius", "distance", "group_size")
GROUP_FEATURES = ("cx", "cy", "vx", "vy", "size", "extent", "walking", "confidence")
WALL_FEATURES = ("ax", "ay", "bx", "by")
#: Group extent margin (m) beyond the farthest member's body, and the body radius assumed
#: for perceived people.
EXTENT_MARGIN = 0.3
PERCEIVED_RADIUS = 0.23
#: Perceived: frames (one per step) of the track window given to the grouper.
WINDOW_STEPS = 8
_BIG = 1e3


def load_nav_scenario(spec: str | Path) -> Scenario:
    """A navigation scenario: ``"plaza"`` / ``"nav-plaza"`` (``simcrowd/scenarios/nav/plaza.yaml``) or a path.

    Raises:
        ScenarioNotFoundError: no such file or shipped navigation scenario.
        ScenarioError: not valid, or without a ``nav:`` section.
    """
    text = str(spec)
    name = text[4:] if text.startswith("nav-") and not Path(text).exists() else text
    sc = open_scenario(name, NAV_SCENARIOS_DIR)
    if sc.nav is None:
        raise ScenarioError(
            sc.path, None, "nav", "a navigation scenario needs a nav: section (start, goal regions)"
        )
    return sc


def discrete_actions(kind: str, v_max: float, w_max: float) -> np.ndarray:
    """CrowdNav's 81 actions as ``float64[81, 2]`` continuous actions: 0 stops, then 5 speeds
    ``v_max * (exp((i + 1) / 5) - 1) / (e - 1)`` times 16 headings (holonomic: directions in the
    robot frame, as ``(v_forward, v_left)``) or 16 turn rates in ``[-w_max, w_max]`` (unicycle,
    as ``(v, omega)``)."""
    speeds = v_max * (np.exp((np.arange(5) + 1) / 5.0) - 1.0) / (math.e - 1.0)
    out = [(0.0, 0.0)]
    if kind == "holonomic":
        angles = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        out += [(s * math.cos(a), s * math.sin(a)) for s in speeds for a in angles]
    else:
        rates = np.linspace(-w_max, w_max, 16)
        out += [(s, w) for s in speeds for w in rates]
    return np.array(out, np.float64)


def wall_features(
    a: np.ndarray, b: np.ndarray, robot_xy, yaw: float, max_walls: int, wall_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """The ``walls`` rows of an observation: the nearest wall segments, clipped to range.

    Each segment ``a[i] -> b[i]`` (world frame, m) is cut to its part within ``wall_range`` m
    of the robot (the chord of the disc of that radius around ``robot_xy``), so that a long
    wall is represented by the sub-segment next to the robot; segments farther than
    ``wall_range`` m (closest point) are left out. The kept parts are sorted by the distance
    of their closest point to the robot (stable), the nearest ``max_walls`` listed.

    Args:
        a, b: ``float[m, 2]`` segment end points, world frame, m (a :class:`Walls`' arrays).
        robot_xy: the robot's position, world frame, m. yaw: its heading, rad.
        max_walls: rows. wall_range: m.

    Returns:
        ``float32[max_walls, 4]`` rows ``[ax, ay, bx, by]``: the clipped part's end points in
        the robot frame (x forward, y left, m; each coordinate within ``±wall_range``), padding
        rows 0; and ``int8[max_walls]`` the mask (1 = a real row).
    """
    rows = np.zeros((max_walls, 4), np.float32)
    mask = np.zeros(max_walls, np.int8)
    if not len(a):
        return rows, mask
    c, s = math.cos(yaw), math.sin(yaw)
    rot_t = np.array([[c, -s], [s, c]])  # row vectors: world -> robot frame is v @ rot_t
    ra = (a - robot_xy) @ rot_t
    rb = (b - robot_xy) @ rot_t
    d = rb - ra
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    ad = np.einsum("ij,ij->i", ra, d)
    # closest point of each segment to the robot (the origin)
    t_close = _clip(-ad / dd, 0.0, 1.0)
    close = ra + t_close[:, None] * d
    dist = np.hypot(close[:, 0], close[:, 1])
    keep = (dist <= wall_range).nonzero()[0]
    if not keep.size:
        return rows, mask
    keep = keep[dist[keep].argsort(kind="stable")][:max_walls]
    ra, d, dd, ad = ra[keep], d[keep], dd[keep], ad[keep]
    # |ra + t d|^2 = R^2: t = (-ad +- sqrt(ad^2 - dd (|ra|^2 - R^2))) / dd
    disc = np.maximum(ad * ad - dd * (np.einsum("ij,ij->i", ra, ra) - wall_range**2), 0.0)
    root = np.sqrt(disc)
    t0 = _clip((-ad - root) / dd, 0.0, 1.0)
    t1 = _clip((-ad + root) / dd, 0.0, 1.0)
    k = len(keep)
    rows[:k, 0:2] = ra + t0[:, None] * d
    rows[:k, 2:4] = ra + t1[:, None] * d
    _clip(rows, -wall_range, wall_range, out=rows)
    mask[:k] = 1
    return rows, mask


class GroupNavEnv(gym.Env):
    """Group-aware navigation in a simulated crowd (see the module doc).

    Args:
        scenario: a navigation scenario name or path (:func:`load_nav_scenario`).
        observation: ``"ground_truth"`` or ``"perceived"``.
        robot: ``"holonomic"`` or ``"unicycle"``.
        max_humans, max_groups: rows of ``humans`` and ``groups`` (nearest kept, rest masked).
        render_mode: None or ``"rgb_array"``.
        dt: environment step, s (0.25).
        discrete: ``Discrete(81)`` actions instead of a ``Box``.
        robot_visible: people see and avoid the robot (else they ignore it and pass through).
        reward: a :class:`RewardConfig` (default CrowdNav's terms plus group terms).
        grouper: perceived only: a :func:`groupdet.registry.load_grouper` spec or a Grouper.
        time_limit: s; default the scenario's ``nav.time_limit``.
        radius, v_max, w_max: the robot's (m, m/s, rad/s); default the scenario's ``nav:`` ones.
        substeps: simulation steps per environment step (2: a 0.125 s simulation step).
        near: m, radius around the robot in which the people's slowdown is measured.
        margin: m, the group-space margin around walking groups.
        max_walls: rows of ``walls`` (the nearest wall segments, rest masked); 8.
        wall_range: m, walls farther than this from the robot are not listed and the listed
            ones are clipped to their part within it; 5.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: str | Path = "nav-plaza",
        observation: str = "ground_truth",
        robot: str = "holonomic",
        max_humans: int = 20,
        max_groups: int = 8,
        render_mode: str | None = None,
        dt: float = 0.25,
        discrete: bool = False,
        robot_visible: bool = True,
        reward: RewardConfig | None = None,
        grouper="pretrained",
        time_limit: float | None = None,
        radius: float | None = None,
        v_max: float | None = None,
        w_max: float | None = None,
        substeps: int = 2,
        near: float = 3.0,
        margin: float = DEFAULT_MARGIN,
        max_walls: int = 8,
        wall_range: float = 5.0,
    ):
        if observation not in ("ground_truth", "perceived"):
            raise ValueError(
                f"observation: expected 'ground_truth' or 'perceived', got {observation!r}"
            )
        if robot not in ("holonomic", "unicycle"):
            raise ValueError(f"robot: expected 'holonomic' or 'unicycle', got {robot!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        if int(max_humans) < 1 or int(max_groups) < 1 or int(max_walls) < 1:
            raise ValueError("max_humans, max_groups and max_walls must be >= 1")
        if not wall_range > 0:
            raise ValueError(f"wall_range: expected a distance > 0 m, got {wall_range}")
        if not (dt > 0 and int(substeps) >= 1):
            raise ValueError("dt must be > 0 and substeps >= 1")
        rate = substeps / dt
        if abs(rate - round(rate)) > 1e-6:
            raise ValueError(
                f"substeps / dt must be a whole number of simulation steps per second, got {rate:g}"
            )
        base = scenario if isinstance(scenario, Scenario) else load_nav_scenario(scenario)
        if base.nav is None:
            raise ValueError(f"{base.path}: the scenario has no nav: section")
        nav = base.nav
        self.nav = nav
        self.base_scenario = base
        self.observation_kind = observation
        self.robot_kind = robot
        self.max_humans, self.max_groups = int(max_humans), int(max_groups)
        self.max_walls, self.wall_range = int(max_walls), float(wall_range)
        self.render_mode = render_mode
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.discrete = bool(discrete)
        self.robot_visible = bool(robot_visible)
        self.reward_config = RewardConfig() if reward is None else reward
        self.time_limit = float(nav.time_limit if time_limit is None else time_limit)
        self.radius = float(nav.robot_radius if radius is None else radius)
        self.v_max = float(nav.v_max if v_max is None else v_max)
        self.w_max = float(nav.w_max if w_max is None else w_max)
        self.near = float(near)
        self.margin = float(margin)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        self._max_steps = int(math.ceil(self.time_limit / self.dt - 1e-9))
        # the simulation runs at dt / substeps; the people's arrivals follow the same rates
        self._scenario = replace(base, fps=int(round(rate)), steps_per_frame=1)
        self._walls = Walls(base.wall_segments())
        self._grouper = None
        if observation == "perceived":
            from ..sensors.config import PanoramaCamera

            if (
                not isinstance(base.sensor.camera, PanoramaCamera)
                or base.sensor.camera.mount != "robot"
            ):
                raise ValueError(
                    "observation='perceived' needs a robot-mounted panorama camera (sensor.camera)"
                )
            if isinstance(grouper, str):
                from groupdet.registry import load_grouper

                grouper = load_grouper(grouper)
            self._grouper = grouper
        self.grouper_name = getattr(self._grouper, "name", None)

        big = np.float32(_BIG)
        m, g = self.max_humans, self.max_groups
        self.observation_space = spaces.Dict(
            {
                "robot": spaces.Box(-big, big, (9,), np.float32),
                "humans": spaces.Box(-big, big, (m, 7), np.float32),
                "humans_mask": spaces.MultiBinary(m),
                "groups": spaces.Box(-big, big, (g, 8), np.float32),
                "groups_mask": spaces.MultiBinary(g),
                "human_group": spaces.Box(-1, g - 1, (m,), np.int64),
                "walls": spaces.Box(
                    np.float32(-self.wall_range),
                    np.float32(self.wall_range),
                    (self.max_walls, 4),
                    np.float32,
                ),
                "walls_mask": spaces.MultiBinary(self.max_walls),
            }
        )
        if self.discrete:
            self.action_space = spaces.Discrete(81)
            self._actions = discrete_actions(robot, self.v_max, self.w_max)
        elif robot == "holonomic":
            self.action_space = spaces.Box(
                np.float32(-self.v_max), np.float32(self.v_max), (2,), np.float32
            )
        else:
            self.action_space = spaces.Box(
                np.array([0.0, -self.w_max], np.float32),
                np.array([self.v_max, self.w_max], np.float32),
                dtype=np.float32,
            )
        self.sim: Simulation | None = None

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        nav = self.nav
        self.sim = sim = None
        for _ in range(20):
            sim_seed = int(rng.integers(0, 2**31 - 1))
            start, goal = self._draw_start_goal(rng)
            sc = replace(
                self._scenario,
                robot=RobotSpec((tuple(start), tuple(goal)), 0.0, self.radius, False),
            )
            sim = Simulation(sc, sim_seed)
            if self._clear(sim, start, nav.clearance):
                break
        self.sim = sim
        sim.set_robot_visible(self.robot_visible)
        self.goal = np.asarray(goal, np.float64)
        self.start = np.asarray(start, np.float64)
        self.yaw = float(math.atan2(goal[1] - start[1], goal[0] - start[0]))
        self.velocity = np.zeros(2)
        sim.set_robot_velocity(0.0, 0.0, self.yaw)
        self.steps = 0
        self._cutting: set[int] = set()
        self.recorder = EpisodeRecorder(
            self.start, self.goal, self.dt, self.reward_config.discomfort_distance
        )
        self._sensor_rng = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
        self._frames: deque[FrameState] = deque(maxlen=WINDOW_STEPS)
        self._frame_index = 0
        self._record_frame()
        obs, truth = self._observe()
        info = {
            "time": 0.0,
            "reward_terms": dict.fromkeys(REWARD_TERMS, 0.0),
            "events": dict.fromkeys(
                ("collision", "success", "timeout", "cut_through", "intrusion"), False
            ),
        }
        if truth is not None:
            info["truth"] = truth
        return obs, info

    def _draw_start_goal(self, rng):
        nav = self.nav
        s, g = nav.start, nav.goal
        for _ in range(200):
            start = np.array([rng.uniform(s.x0, s.x1), rng.uniform(s.y0, s.y1)])
            goal = np.array([rng.uniform(g.x0, g.x1), rng.uniform(g.y0, g.y1)])
            if (
                np.hypot(*(goal - start)) >= nav.min_distance
                and self._wall_clear(start)
                and self._wall_clear(goal)
            ):
                return start, goal
        return start, goal

    def _wall_clear(self, p) -> bool:
        return (
            not len(self._walls)
            or float(self._walls.distance(np.asarray(p)[None])[0].min()) > self.radius + 0.05
        )

    def _clear(self, sim: Simulation, start, clearance: float) -> bool:
        if not sim.n:
            return True
        d = np.hypot(*(sim.positions - start).T) - sim.people.radius - self.radius
        return bool(d.min() >= clearance)

    def _command(self, action) -> tuple[float, float]:
        """The action as the robot's world velocity (and the new heading in ``self.yaw``)."""
        if self.discrete:
            a = self._actions[int(action)]
        else:
            a = np.asarray(action, np.float64).reshape(2)
        if self.robot_kind == "holonomic":
            # min(max(x, lo), hi) is np.clip's value for floats (NaN passes through, as there)
            vm = self.v_max
            vf, vl = (min(max(float(x), -vm), vm) for x in a)
            sp = math.hypot(vf, vl)
            if sp > self.v_max:
                vf, vl = vf * self.v_max / sp, vl * self.v_max / sp
            c, s = math.cos(self.yaw), math.sin(self.yaw)
            vx, vy = c * vf - s * vl, s * vf + c * vl
            if (
                math.hypot(vx, vy) > 1e-6
            ):  # the heading follows the motion (CrowdNav's holonomic robot)
                self.yaw = math.atan2(vy, vx)
        else:
            v = min(max(float(a[0]), 0.0), self.v_max)
            w = min(max(float(a[1]), -self.w_max), self.w_max)
            self.yaw = float((self.yaw + w * self.dt + math.pi) % (2 * math.pi) - math.pi)
            vx, vy = v * math.cos(self.yaw), v * math.sin(self.yaw)
        return vx, vy

    def step(self, action):
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        sim = self.sim
        before = self._robot_xy()
        goal_before = float(np.hypot(*(self.goal - before)))
        vx, vy = self._command(action)
        sim.set_robot_velocity(vx, vy, self.yaw)
        for _ in range(self.substeps):
            sim.step()
        self.steps += 1
        self.velocity = np.array([vx, vy])
        after = self._robot_xy()
        goal_after = float(np.hypot(*(self.goal - after)))
        p = sim.people
        pos, rad = p.position, p.radius
        centre_dist = np.hypot(*(pos - after).T) if sim.n else None
        d_people = centre_dist - rad - self.radius if sim.n else np.zeros(0)
        d_min = float(d_people.min()) if sim.n else math.inf
        hit_wall = not self._wall_clear_strict(after)
        collision = (d_min < 0.0) or hit_wall
        success = (not collision) and goal_after < self.radius
        timeout = (not collision) and (not success) and self.steps >= self._max_steps
        # group spaces (ground truth)
        standing = (p.mode == STAND) | (p.mode == QUEUE)
        gspaces = nearby_group_spaces(pos, rad, p.group, standing, before, after, self.margin)
        inside = 0
        cutting = set()
        for gs in gspaces:
            if gs.contains(after[None])[0]:
                inside += 1
            if gs.cut_through(before, after):
                cutting.add(gs.label)
        new_cuts = len(cutting - self._cutting)
        self._cutting = cutting
        terms = reward_terms(
            self.reward_config,
            dt=self.dt,
            collision=collision,
            success=success,
            timeout=timeout,
            d_min=d_min,
            intrusions=inside,
            new_cut_throughs=new_cuts,
            goal_before=goal_before,
            goal_after=goal_after,
        )
        reward = float(sum(terms.values()))
        walking = (p.mode == WALK) | (p.mode == APPROACH)
        self.recorder.add_step(
            moved=float(np.hypot(*(after - before))),
            velocity=self.velocity,
            heading=self.yaw,
            d_min=d_min,
            intruding=inside > 0,
            new_cut_throughs=new_cuts,
            slowdown=people_slowdown(after, pos, p.velocity, p.v0, walking, self.near, centre_dist),
        )
        self._record_frame(after)
        obs, truth = self._observe(after, standing)
        terminated = bool(collision or success)
        truncated = bool(timeout)
        info = {
            "time": round(self.steps * self.dt, 9),
            "reward_terms": terms,
            "events": {
                "collision": bool(collision),
                "success": bool(success),
                "timeout": bool(timeout),
                "cut_through": new_cuts > 0,
                "intrusion": inside > 0,
            },
        }
        if truth is not None:
            info["truth"] = truth
        if terminated or truncated:
            self.recorder.finish(success, collision, timeout)
            info["episode_metrics"] = self.recorder.metrics()
        return obs, reward, terminated, truncated, info

    def _wall_clear_strict(self, p) -> bool:
        return not len(self._walls) or self._walls.nearest(float(p[0]), float(p[1])) >= self.radius

    def _robot_xy(self) -> np.ndarray:
        x, y = self.sim.world._robot.position
        return np.array([x, y], np.float64)

    # ------------------------------------------------------------------ observations
    def _record_frame(self, rxy: np.ndarray | None = None) -> None:
        if self.observation_kind != "perceived":
            return
        sim = self.sim
        st = sim.frame_state(self._frame_index)
        rxy = self._robot_xy() if rxy is None else rxy
        self._frames.append(replace(st, robot=RobotPose(*rxy, self.yaw, *self.velocity)))
        self._frame_index += 1

    def _observe(self, rxy: np.ndarray | None = None, standing: np.ndarray | None = None):
        """The observation (and the truth, perceived only); ``rxy`` the robot's position now
        and ``standing`` ``bool[n]`` who stands or queues now, when the caller has them."""
        sim = self.sim
        p = sim.people
        rxy = self._robot_xy() if rxy is None else rxy
        if self.observation_kind == "ground_truth":
            if standing is None:
                standing = (p.mode == STAND) | (p.mode == QUEUE)
            return self._build(p.position, p.velocity, p.radius, p.group, standing, None, rxy), None
        truth = {"n_humans": int(sim.n), "n_groups": int(len(np.unique(p.group[p.group >= 0])))}
        return self._build(*self._perceive(), rxy), truth

    def _perceive(self):
        """Tracks at the current step: world positions, velocities, radii, predicted groups,
        standing flags and per-person grouping confidences."""
        from groupdet.tracks import TrackWindow

        from ..sensors.pipeline import sense

        frames = list(self._frames)
        cfg = self.base_scenario.sensor
        cam = cfg.camera
        rec = sense(frames, cfg, self._sensor_rng, sequence="nav", fps=1.0 / self.dt)
        det = rec.detections
        empty = (
            np.zeros((0, 2)),
            np.zeros((0, 2)),
            np.zeros(0),
            np.zeros(0, np.int64),
            np.zeros(0, bool),
            np.zeros(0),
        )
        last = frames[-1].frame
        cur = np.flatnonzero(det.frame == last)
        if not cur.size:
            return empty
        W, H = cam.image_size
        f = W / (2 * math.pi)
        cx = W / 2 if cam.cx is None else cam.cx
        cy = H / 2 if cam.cy is None else cam.cy
        pose_of = {fr.frame: fr.robot for fr in frames}

        def world(rows):
            b = det.boxes[rows]
            xc = 0.5 * (b[:, 0] + b[:, 2])
            phi = (cx - xc) / f
            width = np.maximum(b[:, 2] - b[:, 0], 1e-3)
            rho_w = PERCEIVED_RADIUS / np.maximum(np.sin(np.minimum(width / (2 * f), 1.5)), 1e-6)
            feet = b[:, 3] - cy
            rho_f = f * cam.mount_height / np.maximum(feet, 1e-6)
            rho = np.where((b[:, 3] < H - 1) & (feet > 1.0), rho_f, rho_w)
            poses = np.array(
                [
                    [pose_of[int(k)].x, pose_of[int(k)].y, pose_of[int(k)].yaw]
                    for k in det.frame[rows]
                ]
            )
            az = poses[:, 2] + phi
            return poses[:, :2] + rho[:, None] * np.stack([np.cos(az), np.sin(az)], axis=1)

        tid = det.track_id[cur]
        pos = world(cur)
        vel = np.zeros_like(pos)
        if len(frames) >= 2:
            prev_f = frames[-2].frame
            prev = np.flatnonzero(det.frame == prev_f)
            if prev.size:
                prev_pos = world(prev)
                lookup = {int(t): k for k, t in enumerate(det.track_id[prev])}
                has = np.array([int(t) in lookup for t in tid])
                if has.any():
                    rows = np.array([lookup[int(t)] for t in tid[has]])
                    vel[has] = (pos[has] - prev_pos[rows]) / self.dt
        # the grouper on the window of tracks present now
        fr_idx = {fr.frame: i for i, fr in enumerate(frames)}
        T = len(frames)
        keep = np.isin(det.track_id, tid)
        col = np.array([fr_idx[int(k)] for k in det.frame[keep]], np.int64)
        row_of = {int(t): i for i, t in enumerate(tid)}
        row = np.array([row_of[int(t)] for t in det.track_id[keep]], np.int64)
        boxes = np.full((len(tid), T, 4), np.nan, np.float32)
        present = np.zeros((len(tid), T), bool)
        scores = np.full((len(tid), T), np.nan, np.float32)
        boxes[row, col] = det.boxes[keep]
        present[row, col] = True
        scores[row, col] = det.score[keep]
        window = TrackWindow(
            boxes=boxes,
            present=present,
            person_ids=tid.astype(np.int64),
            frames=np.array([fr.frame for fr in frames], np.int64),
            scores=scores,
            image_size=(W, H),
            wrap=True,
            units="pixels",
            fps=1.0 / self.dt,
            source="simcrowd",
            sequence="nav",
        )
        pred = self._grouper.predict(window)
        labels = np.asarray(pred.labels, np.int64)
        size = np.bincount(labels)[labels]
        group = np.where(size >= 2, labels, -1)
        standing = np.hypot(*vel.T) < 0.3
        return (
            pos,
            vel,
            np.full(len(tid), PERCEIVED_RADIUS),
            group,
            standing,
            np.asarray(pred.scores, np.float64),
        )

    def _build(self, pos, vel, radius, group, standing, confidence, rxy):
        """The observation dict from people arrays in the world frame (vectorised); ``rxy``
        the robot's position ``float64[2]`` m."""
        m, G = self.max_humans, self.max_groups
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rot = np.array([[c, s], [-s, c]])  # world -> robot frame
        gvec = rot @ (self.goal - rxy)
        vr = rot @ self.velocity
        robot = np.array(
            [gvec[0], gvec[1], math.hypot(*gvec), vr[0], vr[1], c, s, self.radius, self.v_max],
            np.float32,
        )
        humans = np.zeros((m, 7), np.float32)
        hmask = np.zeros(m, np.int8)
        groups = np.zeros((G, 8), np.float32)
        gmask = np.zeros(G, np.int8)
        hgroup = np.full(m, -1, np.int64)
        n = len(pos)
        if n:
            rel = (pos - rxy) @ rot.T
            vrel = vel @ rot.T
            dist = np.hypot(rel[:, 0], rel[:, 1])
            order = dist.argsort(kind="stable")[:m]
            k = len(order)
            labels, inv, counts, gsize, real_idx = label_sizes(group)
            humans[:k, 0:2] = rel[order]
            humans[:k, 2:4] = vrel[order]
            humans[:k, 4] = radius[order]
            humans[:k, 5] = dist[order]
            humans[:k, 6] = gsize[order]
            hmask[:k] = 1
            if real_idx.size:
                L = len(labels)
                cen = np.empty((L, 2))
                cen[:, 0] = np.bincount(inv, rel[:, 0], L)
                cen[:, 1] = np.bincount(inv, rel[:, 1], L)
                cen /= counts[:, None]
                gv = np.empty((L, 2))
                gv[:, 0] = np.bincount(inv, vrel[:, 0], L)
                gv[:, 1] = np.bincount(inv, vrel[:, 1], L)
                gv /= counts[:, None]
                reach = np.hypot(*(rel - cen[inv]).T) + radius
                ext = np.zeros(L)
                np.maximum.at(ext, inv, reach)
                stand = np.bincount(inv, standing.astype(np.float64), L) / counts > 0.5
                conf = (
                    (np.bincount(inv, confidence, L) / counts)
                    if confidence is not None
                    else np.ones(L)
                )
                idx = real_idx[np.hypot(*cen[real_idx].T).argsort(kind="stable")][:G]
                j = len(idx)
                groups[:j, 0:2] = cen[idx]
                groups[:j, 2:4] = gv[idx]
                groups[:j, 4] = counts[idx]
                groups[:j, 5] = ext[idx] + EXTENT_MARGIN
                groups[:j, 6] = ~stand[idx]
                groups[:j, 7] = conf[idx]
                gmask[:j] = 1
                row_of_label = np.full(L, -1, np.int64)
                row_of_label[idx] = np.arange(j)
                hgroup[:k] = row_of_label[inv[order]]
        _clip(humans, -_BIG, _BIG, out=humans)
        _clip(groups, -_BIG, _BIG, out=groups)
        walls, wmask = wall_features(
            self._walls.a, self._walls.b, rxy, self.yaw, self.max_walls, self.wall_range
        )
        return {
            "robot": _clip(robot, -_BIG, _BIG),
            "humans": humans,
            "humans_mask": hmask,
            "groups": groups,
            "groups_mask": gmask,
            "human_group": hgroup,
            "walls": walls,
            "walls_mask": wmask,
        }

    # ------------------------------------------------------------------ pictures
    def render(self):
        if self.render_mode != "rgb_array" or self.sim is None:
            return None
        from PIL import ImageDraw

        from ..render.topdown import draw_frame, view_transform

        sim = self.sim
        st = replace(
            sim.frame_state(self.steps),
            robot=RobotPose(*self._robot_xy(), self.yaw, *self.velocity),
        )
        width = 480
        img = draw_frame(st, self.base_scenario, width, label=f"t = {self.steps * self.dt:5.1f} s")
        view, scale, _ = view_transform(self.base_scenario, width)
        dr = ImageDraw.Draw(img)
        p = sim.people
        for gs in group_spaces(
            p.position, p.radius, p.group, (p.mode == STAND) | (p.mode == QUEUE), self.margin
        ):
            if gs.standing:
                cx_, cy_ = view(*gs.centre)
                r = gs.radius * scale
                dr.ellipse([cx_ - r, cy_ - r, cx_ + r, cy_ + r], outline=(200, 120, 0), width=2)
            else:
                ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
                ring = (
                    gs.hull[:, None, :] + gs.inflate * np.stack([np.cos(ang), np.sin(ang)], 1)[None]
                ).reshape(-1, 2)
                from .groupspace import convex_hull

                dr.polygon([view(*q) for q in convex_hull(ring)], outline=(200, 120, 0), width=2)
        gx, gy = view(*self.goal)
        dr.line([gx - 6, gy - 6, gx + 6, gy + 6], fill=(0, 150, 0), width=3)
        dr.line([gx - 6, gy + 6, gx + 6, gy - 6], fill=(0, 150, 0), width=3)
        rx, ry = view(*self._robot_xy())
        r = self.radius * scale
        dr.ellipse([rx - r, ry - r, rx + r, ry + r], outline=(20, 20, 20), width=2)
        return np.asarray(img, dtype=np.uint8)

    def close(self):
        self.sim = None
