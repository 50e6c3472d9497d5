"""``simcrowd/GroupNav-v0``: a gymnasium environment for group-aware robot navigation.

A robot drives to a goal through a simulated crowd (:class:`~simcrowd.crowd.simulation.Simulation`)
whose people walk and stand in labelled social groups. Interface (``docs/nav.md``):

- ``GroupNavEnv(config, render_mode=None, **options)``: ``config`` a
  :class:`~simcrowd.nav.config.NavConfig`, a mapping of its fields, or the path of a YAML
  file of them; ``options`` are fields that replace the config's
  (``gym.make("simcrowd/GroupNav-v0", scenario="plaza", observation="perceived")``).
- ``reset(seed, options) -> (obs, info)``, ``step(action) -> (obs, reward, terminated,
  truncated, info)`` (gymnasium >= 1.0). All randomness comes from ``self.np_random``: the
  simulation's seed, the start and the goal, the sensor noise are drawn from it.
- Observations (:mod:`~simcrowd.nav.features`): a ``Dict`` of ``robot`` (9), ``humans``
  (max_humans x 7) with ``humans_mask``, ``groups`` (max_groups x 8) with ``groups_mask`` and
  ``human_group``, all in the robot frame (x forward, y left), and ``walls`` (max_walls x 4:
  the nearest wall and obstacle segments clipped to ``wall_range`` m) with ``walls_mask``; the
  walls come from the scenario's map in both observation kinds, with the edges of the world's
  bounds unless ``bounds_in_walls`` is off; ``humans_age`` (max_humans)
  gives each human row's time since its last detection (s). ``ground_truth`` fills them
  from the world; ``perceived`` (:mod:`~simcrowd.nav.perception`) from one camera image per
  step through the sensor model's detector, box ranges and a Kalman tracker, grouped by a
  :class:`groupdet.grouper.Grouper`; what is true is then in ``info["truth"]``.
- Actions (:mod:`~simcrowd.nav.actions`): holonomic ``(v_forward, v_left)`` or unicycle
  ``(v, omega)``, a ``Box`` or ``Discrete(81)``. A continuous action must be two numbers, not
  NaN (values beyond the box, infinities included, are clipped to it), a discrete one an
  integer in ``[0, 81)``; anything else is an :class:`~simcrowd.nav.actions.ActionError`.
- Each step of ``dt`` s runs ``substeps`` simulation steps of ``dt / substeps`` s.
- An episode ends (``terminated``) on a collision, at the goal, or when the robot's centre
  leaves the world's ``bounds`` (``out_of_bounds``: a failure, rewarded as a collision);
  it is truncated at the time limit.
- Reward: :mod:`~simcrowd.nav.rewards`; metrics at the end: :mod:`~simcrowd.nav.metrics`;
  group spaces and cut-throughs: :mod:`~simcrowd.nav.groupspace`.

Shipped scenarios live in ``simcrowd/scenarios/nav/``; ``scenario="plaza"`` or ``"nav-plaza"`` names
``simcrowd/scenarios/nav/plaza.yaml``, anything else is a path to a scenario file with a ``nav:``
section.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from groupdet.errors import ConfigError

from ..crowd.agents import APPROACH, QUEUE, STAND, WALK
from ..crowd.simulation import Simulation
from ..crowd.state import FrameState, RobotPose
from ..crowd.steering import Walls
from ..scenario import RobotSpec, Scenario
from .actions import ActionError, check_box_action, check_discrete_action, discrete_actions
from .config import NavConfig, load_nav_config
from .features import (
    EXTENT_MARGIN,
    GROUP_FEATURES,
    HUMAN_FEATURES,
    ROBOT_FEATURES,
    WALL_FEATURES,
    ObservationLayout,
    listed_segments,
    wall_features,
)
from .groupspace import group_spaces, nearby_group_spaces
from .metrics import EpisodeRecorder, people_slowdown
from .outcome import step_outcome
from .perception import PERCEIVED_RADIUS, WINDOW_STEPS, BodyPrior, Perception, with_truth
from .rewards import REWARD_TERMS
from .scenes import NAV_SCENARIOS_DIR, _names_a_scenario, load_nav_scenario

__all__ = [
    "GroupNavEnv",
    "NavConfig",
    "ActionError",
    "NAV_SCENARIOS_DIR",
    "load_nav_scenario",
    "discrete_actions",
    "HUMAN_FEATURES",
    "GROUP_FEATURES",
    "ROBOT_FEATURES",
    "WALL_FEATURES",
    "EXTENT_MARGIN",
    "EVENTS",
    "PERCEIVED_RADIUS",
    "WINDOW_STEPS",
    "wall_features",
]

#: The keys of ``info["events"]``.
EVENTS = ("collision", "success", "timeout", "out_of_bounds", "cut_through", "intrusion")

#: Folder of the shipped navigation scenarios.


def resolve_config(config: Any = None, options: Mapping[str, Any] | None = None):
    """The :class:`NavConfig` of ``GroupNavEnv(config, **options)``, with the objects that
    options may give in place of a field's text: ``(config, scenario, grouper)``, where
    ``scenario`` is a :class:`Scenario` given as ``scenario=`` (else None) and ``grouper``
    a Grouper object given as ``grouper=`` (else None).

    Raises:
        ConfigError: an unknown option or a bad value; NavConfigError: a bad config file.
    """
    options = dict(options or {})
    scenario_obj = grouper_obj = None
    if isinstance(options.get("scenario"), Scenario):
        scenario_obj = options["scenario"]
        options["scenario"] = str(scenario_obj.path)
    grouper = options.get("grouper")
    if grouper is not None and not isinstance(grouper, str):
        grouper_obj = grouper
        options["grouper"] = str(getattr(grouper, "name", None) or type(grouper).__name__)
    for key in ("reward", "grouper"):  # None: the default, as the keywords always allowed
        if key in options and options[key] is None:
            del options[key]
    if config is None:
        base = NavConfig()
    elif isinstance(config, NavConfig):
        base = config
    elif isinstance(config, Scenario):
        scenario_obj = scenario_obj or config
        base = NavConfig(scenario=str(config.path))
    elif isinstance(config, Mapping):
        base = NavConfig.from_mapping(config, "config")
    elif isinstance(config, (str, Path)):
        if _names_a_scenario(config):
            base = NavConfig(scenario=str(config))
        elif not Path(config).is_file():
            raise ConfigError("config", f"{config}: no such navigation config file")
        else:
            base = load_nav_config(config)
    else:
        raise ConfigError(
            "config",
            f"expected a NavConfig, a mapping of its fields or a YAML file, got {config!r}",
        )
    return base.with_options(**options), scenario_obj, grouper_obj


class GroupNavEnv(gym.Env):
    """Group-aware navigation in a simulated crowd (see the module doc).

    Args:
        config: a :class:`~simcrowd.nav.config.NavConfig` (every setting, see there), a
            mapping of its fields, or the path of a YAML file of them; None for the
            defaults. (A shipped scenario's name or a scenario file here is read as
            ``scenario=``.)
        render_mode: None or ``"rgb_array"``.
        **options: fields of :class:`NavConfig` that replace the config's: ``scenario``,
            ``observation``, ``robot``, ``discrete``, ``max_humans``, ``max_groups``,
            ``max_walls``, ``wall_range``, ``dt``, ``substeps``, ``robot_visible``,
            ``reward``, ``grouper``, ``time_limit``, ``radius``, ``v_max``, ``w_max``,
            ``near``, ``margin``. ``scenario`` may also be a parsed :class:`Scenario`,
            ``grouper`` a Grouper object, ``reward`` a mapping of reward weights.

    Raises:
        ConfigError: an unknown option or a bad value (``NavConfig.max_humans: expected an
            integer >= 1, got 0``); NavConfigError: a bad config file (with its line);
            ScenarioError / ScenarioNotFoundError: the scenario; ValueError: a perceived
            observation in a scenario without a robot-mounted panorama camera.

    Attributes:
        config: the resolved :class:`NavConfig`; its fields are also attributes
        (``observation_kind`` and ``robot_kind`` for ``observation`` and ``robot``,
        ``reward_config`` for ``reward``), the robot's ``time_limit``, ``radius``, ``v_max``
        and ``w_max`` with the scenario's values filled in.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        config: NavConfig | str | Path | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        **options: Any,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        cfg, scenario_obj, grouper = resolve_config(config, options)
        base = scenario_obj if scenario_obj is not None else load_nav_scenario(cfg.scenario)
        if base.nav is None:
            raise ValueError(f"{base.path}: the scenario has no nav: section")
        nav = base.nav
        self.config = cfg
        self.nav = nav
        self.base_scenario = base
        self.observation_kind = cfg.observation
        self.robot_kind = cfg.robot
        self.max_humans, self.max_groups = cfg.max_humans, cfg.max_groups
        self.max_walls, self.wall_range = cfg.max_walls, cfg.wall_range
        self.render_mode = render_mode
        self.dt = cfg.dt
        self.substeps = cfg.substeps
        self.discrete = cfg.discrete
        # people see the robot unless the config or the scene (nav.robot_visible) says not
        self.robot_visible = bool(cfg.robot_visible and nav.robot_visible)
        self.reward_config = cfg.reward
        self.time_limit = float(nav.time_limit if cfg.time_limit is None else cfg.time_limit)
        self.radius = float(nav.robot_radius if cfg.radius is None else cfg.radius)
        self.v_max = float(nav.v_max if cfg.v_max is None else cfg.v_max)
        self.w_max = float(nav.w_max if cfg.w_max is None else cfg.w_max)
        self.near = cfg.near
        self.margin = cfg.margin
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        self._max_steps = int(math.ceil(self.time_limit / self.dt - 1e-9))
        # the simulation runs at dt / substeps; the people's arrivals follow the same rates
        rate = self.substeps / self.dt
        self._scenario = replace(base, fps=int(round(rate)), steps_per_frame=1)
        # _walls: what the robot collides with; _seen_walls: what the observation lists
        self._walls = Walls(base.wall_segments())
        self._seen_walls = Walls(listed_segments(base, cfg.bounds_in_walls))
        self._grouper = None
        if cfg.observation == "perceived":
            from ..sensors.config import PanoramaCamera

            if (
                not isinstance(base.sensor.camera, PanoramaCamera)
                or base.sensor.camera.mount != "robot"
            ):
                raise ValueError(
                    "observation='perceived' needs a robot-mounted panorama camera (sensor.camera)"
                )
            if grouper is None:
                from groupdet.registry import load_grouper

                grouper = load_grouper(cfg.grouper)
            self._grouper = grouper
            self._perception = Perception(
                base.sensor, self.dt, grouper, body=BodyPrior.of(base.people)
            )
        self.perceived_truth = cfg.perceived_truth
        b = base.bounds
        self._bounds = (float(b.x0), float(b.y0), float(b.x1), float(b.y1))
        self.grouper_name = getattr(self._grouper, "name", None)

        self._layout = ObservationLayout(
            self.max_humans, self.max_groups, self.max_walls, self.wall_range
        )
        self.observation_space = self._layout.space()
        if self.discrete:
            self.action_space = spaces.Discrete(81)
            self._actions = discrete_actions(self.robot_kind, self.v_max, self.w_max)
        elif self.robot_kind == "holonomic":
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
        if self._grouper is not None:
            self._perception.reset()
        self._record_frame()
        obs, truth = self._observe()
        info = {
            "time": 0.0,
            "reward_terms": dict.fromkeys(REWARD_TERMS, 0.0),
            "events": dict.fromkeys(EVENTS, False),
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
        self.begin_step(action)
        for _ in range(self.substeps):
            self.sim.step()
        return self.finish_step()

    def begin_step(self, action) -> None:
        """The first part of :meth:`step`: check ``action`` and drive the robot with it; the
        caller then runs ``substeps`` simulation steps and :meth:`finish_step` (the batched
        environment, :mod:`simcrowd.nav.vector`, runs those of many environments together).

        Raises:
            RuntimeError: before :meth:`reset`. ActionError: a bad action.
        """
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        before = self._robot_xy()
        goal_before = float(np.hypot(*(self.goal - before)))
        if self.discrete:
            action = check_discrete_action(action, self.action_space)
        else:
            check_box_action(action, self.action_space)
        vx, vy = self._command(action)
        self.sim.set_robot_velocity(vx, vy, self.yaw)
        self._pending = (before, goal_before, vx, vy)

    def finish_step(self):
        """The rest of :meth:`step` once the simulation steps have run: ``(obs, reward,
        terminated, truncated, info)``."""
        sim = self.sim
        before, goal_before, vx, vy = self._pending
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
        x0, y0, x1, y1 = self._bounds
        outside = (not collision) and not (x0 <= after[0] <= x1 and y0 <= after[1] <= y1)
        success = (not collision) and (not outside) and goal_after < self.radius
        ended = collision or outside or success
        timeout = (not ended) and self.steps >= self._max_steps
        # group spaces (ground truth)
        standing = (p.mode == STAND) | (p.mode == QUEUE)
        gspaces = nearby_group_spaces(pos, rad, p.group, standing, before, after, self.margin)
        walking = (p.mode == WALK) | (p.mode == APPROACH)
        reward, info = step_outcome(
            self,
            gspaces,
            before,
            after,
            collision=collision,
            outside=outside,
            success=success,
            timeout=timeout,
            d_min=d_min,
            goal_before=goal_before,
            goal_after=goal_after,
            moved=float(np.hypot(*(after - before))),
            slowdown=people_slowdown(after, pos, p.velocity, p.v0, walking, self.near, centre_dist),
        )
        self._record_frame(after)
        obs, truth = self._observe(after, standing)
        terminated = bool(collision or success or outside)
        truncated = bool(timeout)
        if truth is not None:
            info["truth"] = truth
        if terminated or truncated:
            self.recorder.finish(success, collision, timeout, outside)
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
            people = (p.position, p.velocity, p.radius, p.group, standing, None)
            return self._build(*people, rxy), None
        seen, truth = self._perceive(rxy, standing)
        return self._build(*seen.people(), rxy, age=seen.age), truth

    def _perceive(self, rxy: np.ndarray, standing: np.ndarray | None = None, seen=None):
        """The perceived part of :meth:`_observe`: ``(Perceived, truth dict)``, the sensor
        model's view of the latest frame (``seen``, when the caller has it from the
        perception of that frame) with the parts of ``perceived_truth`` made true."""
        p = self.sim.people
        truth = {
            "n_humans": int(self.sim.n),
            "n_groups": int(len(np.unique(p.group[p.group >= 0]))),
        }
        if seen is None:
            seen = self._perception.observe(self._frames[-1], self._sensor_rng)
        if self.perceived_truth:
            if standing is None:
                standing = (p.mode == STAND) | (p.mode == QUEUE)
            seen = with_truth(
                seen,
                self.perceived_truth,
                p.pid,
                p.position,
                p.velocity,
                p.group,
                standing,
                rxy,
                self.base_scenario.sensor.visibility.max_range,
            )
        return seen, truth

    def _build(self, pos, vel, radius, group, standing, confidence, rxy, age=None):
        return self._layout.build(
            pos,
            vel,
            radius,
            group,
            standing,
            confidence,
            rxy,
            yaw=self.yaw,
            goal=self.goal,
            velocity=self.velocity,
            robot_radius=self.radius,
            v_max=self.v_max,
            walls=self._seen_walls,
            age=age,
        )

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
