"""The crowd simulation: scenario -> world -> one :class:`~simcrowd.crowd.state.FrameState` per output frame.

A fixed simulation step ``dt = 1 / (fps * steps_per_frame)`` (1/30 s by default): fixed so
that a run is reproducible bit for bit and the social forces stay stable; the output is
every ``steps_per_frame``-th step (15 fps by default, like JRDB). Each step:

1. events (:class:`~simcrowd.crowd.behaviour.Behaviour`): arrivals at the sources (Poisson),
   joins and leaves of standing groups, queue service;
2. the robot (:class:`~simcrowd.crowd.robot.Robot`) follows its path, unless driven from outside;
3. steering, vectorised over everybody (:mod:`simcrowd.crowd.steering`, forces in
   :mod:`simcrowd.crowd.forces`): desired velocity towards the current target (speed capped by
   the free space ahead), pedestrian, wall and robot repulsion, Moussaid group forces for
   walking groups; speeds capped;
4. physics (:class:`~simcrowd.crowd.world.World`, pymunk): new velocities in, contacts resolved,
   positions out; headings follow (:func:`simcrowd.crowd.steering.update_heading`);
5. events after moving: joiners take their spots, people who reach a waypoint move on to
   the next, people in a sink leave.

Everybody's state lives in one :class:`~simcrowd.crowd.agents.People` store (``sim.people``).
All randomness comes from one ``numpy.random.Generator`` seeded from the run's seed.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from ..scenario import Scenario
from .agents import APPROACH, QUEUE, STAND, WALK, People
from .behaviour import Behaviour
from .groups import QueueLine, StandingGroup
from .robot import Robot
from .state import FrameState, RobotPose
from .steering import SteeringParams, Walls, accelerations, capped_velocity, update_heading
from .world import World

__all__ = ["Simulation", "simulate", "WALK", "APPROACH", "STAND", "QUEUE"]


class Simulation:
    """A running scenario.

    Args:
        scenario: the validated scenario.
        seed: seed of the run (``scenario.seed`` when None).
        params: steering model parameters (with a scenario ``group_spacing`` s other than 1,
            ``member_margin`` and ``attraction_reach`` are taken times s).

    Attributes:
        scenario, params, seed, dt (s): as given / derived.
        time: simulated seconds so far. step_index: steps so far.
        rng: the run's random generator (every draw of the run comes from it).
        world: the physics world.
        walls: the scenario's wall segments.
        people: the person store (row ``k`` = person ``k`` now; see
            :class:`~simcrowd.crowd.agents.People` for its columns).
        behaviour: spawning, routes, standing groups, queues, sinks.
        robot: the robot, None when the scenario has none.

    Robot hook: with ``scenario.robot`` the robot follows its path; call
    :meth:`set_robot_velocity` to drive it yourself instead (a navigation policy).
    :meth:`set_robot_visible` (False) makes the robot invisible to people: their steering
    ignores it and its body passes through them (as CrowdNav's invisible robot).
    """

    def __init__(
        self, scenario: Scenario, seed: int | None = None, params: SteeringParams = SteeringParams()
    ):
        self.scenario = scenario
        if scenario.group_spacing != 1.0:
            # Walking groups keep d0 and the attraction's reach in proportion to the spacing.
            params = replace(
                params,
                member_margin=params.member_margin * scenario.group_spacing,
                attraction_reach=params.attraction_reach * scenario.group_spacing,
            )
        self.params = params
        self.seed = scenario.seed if seed is None else int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.dt = scenario.dt
        self.time = 0.0
        self.step_index = 0
        segs = scenario.wall_segments()
        self.world = World(segs)
        self.walls = Walls(segs)
        self.people = People()
        self.behaviour = Behaviour(scenario, self.people, self.world, self.walls, self.rng)
        self.robot = Robot(scenario.robot, self.world) if scenario.robot is not None else None
        self.robot_visible = True
        self.behaviour.populate()

    # ------------------------------------------------------------------ read-only views
    @property
    def n(self) -> int:
        """Number of people in the world now."""
        return self.people.n

    @property
    def positions(self) -> np.ndarray:
        """Everybody's position ``float64[n, 2]`` m (the store's array: do not write)."""
        return self.people.position

    @property
    def modes(self) -> np.ndarray:
        """What everybody is doing, ``int8[n]``: WALK, APPROACH, STAND or QUEUE (do not write)."""
        return self.people.mode

    @property
    def groups(self) -> np.ndarray:
        """Everybody's group label ``int64[n]``, -1 alone (do not write)."""
        return self.people.group

    @property
    def standing(self) -> list[StandingGroup]:
        """The standing groups, in the scenario's order."""
        return self.behaviour.standing

    @property
    def queues(self) -> dict[str, QueueLine]:
        """The queues by name."""
        return self.behaviour.queues

    def robot_pose(self) -> RobotPose | None:
        """The robot's pose and velocity now, None without a robot."""
        return self.world.robot_pose()

    # ------------------------------------------------------------------ control
    def add_unit(self, position: np.ndarray, route: tuple[str, ...]) -> np.ndarray:
        """Place people walking together (alone when one) at ``position`` ``float[k, 2]`` m, no overlap check.

        ``route``: waypoint names ending with a sink or a queue, as in a scenario's sources.
        Returns their person ids ``int64[k]``.
        """
        return self.behaviour.add_unit(position, route)

    def set_robot_velocity(self, vx: float, vy: float, yaw: float | None = None) -> None:
        """Drive the robot (m/s, rad) from outside; its scripted path is abandoned from now on."""
        if self.robot is None:
            raise ValueError("the scenario has no robot")
        self.robot.set_velocity(vx, vy, yaw)

    def set_robot_visible(self, visible: bool) -> None:
        """Whether people see and avoid the robot (default True); invisible, it is neither
        in their steering nor a body they bump into."""
        if self.robot is None:
            raise ValueError("the scenario has no robot")
        self.robot_visible = bool(visible)
        self.world.set_robot_solid(self.robot_visible)

    def steering(self) -> np.ndarray:
        """Accelerations ``float64[n, 2]`` m/s^2 of everybody at the current state."""
        robot = self.world.robot_pose() if self.robot_visible else None
        return accelerations(
            self.people,
            self.walls,
            self.params,
            robot,
            self.world.robot_radius if robot is not None else 0.0,
        )

    def step(self) -> None:
        """Advance the simulation by one step of ``dt`` seconds."""
        self.begin_step()
        self.finish_step(self.steering() if self.n else None)

    def begin_step(self) -> None:
        """The first part of :meth:`step`: the events before moving and the robot's command;
        :meth:`steering` then gives the accelerations that :meth:`finish_step` takes
        (:func:`simcrowd.crowd.batch.step_many` steps several simulations so)."""
        self.behaviour.before_move(self.time)
        if self.robot is not None:
            self.robot.control(self.dt)

    def finish_step(self, acc: np.ndarray | None) -> None:
        """The rest of :meth:`step` after :meth:`begin_step`, with ``acc`` the
        accelerations ``float64[n, 2]`` m/s^2 of :meth:`steering` (None with nobody)."""
        dt, people = self.dt, self.people
        if self.n:
            vel = capped_velocity(people.velocity + acc * dt, people.v0, self.params)
            people.position, people.velocity = self.world.step(vel, dt)
            update_heading(people, self.behaviour.facing(), dt)
            self.behaviour.after_move()
        else:
            self.world.step(np.zeros((0, 2)), dt)
        self.step_index += 1
        self.time = self.step_index * dt

    # ------------------------------------------------------------------ output
    def frame_state(self, frame: int) -> FrameState:
        """The current state as output frame ``frame`` (copies; safe to keep)."""
        p = self.people
        return FrameState(
            frame=frame,
            time=round(self.time, 9),
            ids=p.pid.copy(),
            position=p.position.copy(),
            velocity=p.velocity.copy(),
            heading=p.heading.copy(),
            radius=p.radius.copy(),
            height=p.height.copy(),
            group=p.group.copy(),
            robot=self.world.robot_pose(),
        )

    def frames(self, duration: float | None = None, progress: bool = False) -> Iterator[FrameState]:
        """Run for ``duration`` s (the scenario's when None), yielding frame 0 (now) and every output frame after."""
        duration = self.scenario.duration if duration is None else duration
        spf = self.scenario.steps_per_frame
        n_frames = int(math.floor(duration * self.scenario.fps + 1e-9))
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=n_frames, unit="frame", desc=self.scenario.name, leave=False, disable=None
            )
        yield self.frame_state(0)
        for f in range(1, n_frames + 1):
            for _ in range(spf):
                self.step()
            if bar is not None:
                bar.update(1)
            yield self.frame_state(f)
        if bar is not None:
            bar.close()


def simulate(
    scenario: Scenario,
    seed: int | None = None,
    duration: float | None = None,
    progress: bool = False,
) -> Iterator[FrameState]:
    """Frames of a fresh run of ``scenario`` (see :meth:`Simulation.frames`)."""
    return Simulation(scenario, seed).frames(duration, progress)
