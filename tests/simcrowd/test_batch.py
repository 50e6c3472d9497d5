"""Simulations stepped together (:mod:`simcrowd.crowd.batch`) end bit for bit where each
simulation's own step takes it: the stacked accelerations on random crowds, and whole runs
of the shipped navigation scenarios with driven, visible and invisible robots."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from simcrowd.crowd.batch import accelerations_many, step_many
from simcrowd.crowd.simulation import Simulation
from simcrowd.crowd.state import RobotPose
from simcrowd.crowd.steering import SteeringParams, Walls, accelerations
from simcrowd.nav.env import load_nav_scenario
from simcrowd.scenario import RobotSpec

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_steering_fast import WALLS, random_crowd


@pytest.mark.parametrize("seed", range(12))
def test_stacked_accelerations_equal_each_world_alone(seed):
    rng = np.random.default_rng(seed)
    worlds = []
    for k in range(int(rng.integers(2, 7))):
        n = int(rng.integers(0, 30)) if k % 3 else int(rng.integers(0, 3))  # empty and tiny too
        robot = (
            RobotPose(*rng.uniform(0, 6, 2), float(rng.uniform(-3, 3)), *rng.normal(0, 1, 2))
            if rng.random() < 0.7
            else None
        )
        worlds.append(
            (random_crowd(rng, n, float(rng.uniform(2, 8))), robot, 0.3 * (robot is not None))
        )
    params = (
        SteeringParams() if seed % 2 else SteeringParams(member_margin=0.8, neighbour_cutoff=3.0)
    )
    walls = WALLS if seed % 3 else Walls([])
    got = accelerations_many(worlds, walls, params)
    for (people, robot, rr), acc in zip(worlds, got):
        want = accelerations(people, walls, params, robot, rr)
        assert acc.shape == want.shape
        assert acc.tobytes() == want.tobytes()


def _sims(name, seeds, spacing=None):
    sc = load_nav_scenario(name)
    sc = replace(
        sc, fps=8, steps_per_frame=1, robot=RobotSpec(((1.0, 1.0), (5.0, 5.0)), 0.0, 0.3, False)
    )
    if spacing is not None:  # walking groups keeping their own spacing, source by source
        sc = replace(sc, sources=tuple(replace(s, spacing=spacing) for s in sc.sources))
    sims = [Simulation(sc, s) for s in seeds]
    if len(sims) > 1:
        sims[1].set_robot_visible(False)
    return sims


@pytest.mark.parametrize(
    "name,spacing",
    [(n, None) for n in ("plaza", "courtyard", "campus", "corridor", "crossing")]
    + [("campus", 1.4), ("plaza", 0.8)],
)
def test_step_many_equals_stepping_each_simulation(name, spacing):
    seeds = range(5)
    together, alone = _sims(name, seeds, spacing), _sims(name, seeds, spacing)
    rng = np.random.default_rng(0)
    for _ in range(160):
        v = rng.uniform(-1.0, 1.0, (len(seeds), 2))
        for k in range(len(seeds)):
            together[k].set_robot_velocity(*v[k], 0.1)
            alone[k].set_robot_velocity(*v[k], 0.1)
        step_many(together)
        for s in alone:
            s.step()
    for a, b in zip(together, alone):
        assert a.n == b.n and a.time == b.time and a.step_index == b.step_index
        for col in ("pid", "position", "velocity", "heading", "heading_velocity", "target", "mode"):
            assert getattr(a.people, col).tobytes() == getattr(b.people, col).tobytes(), col
        assert a.world.robot_pose() == b.world.robot_pose()


#: walls for worlds of their own: none, one segment, and others than WALLS
OTHER_WALLS = (
    Walls([]),
    Walls([((0.5, 0.5), (5.5, 0.5))]),
    Walls(
        [((0, 0), (0, 6)), ((6, 0), (6, 6)), ((2, 3), (4, 3)), ((1, 5), (2, 5.5)), ((5, 1), (5, 2))]
    ),
)


@pytest.mark.parametrize("seed", range(12))
def test_stacked_accelerations_of_worlds_with_their_own_walls_and_spacing_equal_each_alone(seed):
    rng = np.random.default_rng(100 + seed)
    worlds, walls, params = [], [], []
    for k in range(int(rng.integers(2, 7))):
        n = int(rng.integers(0, 30)) if k % 3 else int(rng.integers(0, 3))
        robot = (
            RobotPose(*rng.uniform(0, 6, 2), float(rng.uniform(-3, 3)), *rng.normal(0, 1, 2))
            if rng.random() < 0.5
            else None
        )
        worlds.append(
            (random_crowd(rng, n, float(rng.uniform(2, 8))), robot, 0.3 * (robot is not None))
        )
        walls.append((WALLS, *OTHER_WALLS)[int(rng.integers(4))])
        g = (
            float(rng.uniform(0.5, 2.0)) if rng.random() < 0.7 else 1.0
        )  # a scenario's group_spacing
        base = SteeringParams() if seed % 2 else SteeringParams(neighbour_cutoff=3.0)
        params.append(
            replace(
                base,
                member_margin=base.member_margin * g,
                attraction_reach=base.attraction_reach * g,
            )
        )
    got = accelerations_many(worlds, walls, params)
    for (people, robot, rr), wl, pa, acc in zip(worlds, walls, params, got):
        want = accelerations(people, wl, pa, robot, rr)
        assert acc.shape == want.shape
        assert acc.tobytes() == want.tobytes()


def test_stacked_accelerations_refuse_parameters_that_differ_beyond_spacing():
    rng = np.random.default_rng(0)
    worlds = [(random_crowd(rng, 5), None, 0.0) for _ in range(2)]
    with pytest.raises(ValueError, match="beyond spacing"):
        accelerations_many(worlds, WALLS, [SteeringParams(), SteeringParams(tau=0.4)])


def test_step_many_steps_simulations_of_other_walls_and_group_spacing_together():
    def sims():
        campus = replace(_sims("campus", [3])[0].scenario, group_spacing=1.3)
        return [*_sims("plaza", [0, 1]), *_sims("corridor", [0]), Simulation(campus, 3)]

    together, alone = sims(), sims()
    assert together[3].params != together[0].params  # the spacing scales two parameters
    assert len({s.dt for s in together}) == 1
    for _ in range(60):
        step_many(together)
        for s in alone:
            s.step()
    for a, b in zip(together, alone):
        assert a.n == b.n and a.step_index == b.step_index
        for col in ("pid", "position", "velocity", "heading", "heading_velocity", "target", "mode"):
            assert getattr(a.people, col).tobytes() == getattr(b.people, col).tobytes(), col


def test_step_many_of_randomised_shipped_scenarios_and_families_equals_each_alone():
    """The sim: stream's mix (other walls, spacing, sinks or none, robots or none), long
    enough that people reach waypoints, enter sinks and leave."""
    from groupdet.datasets.spec import parse_data_spec
    from simcrowd.datasets.stream import _draw_scene

    jobs = parse_data_spec("sim:shipped,families?windows=10&per_scene=1").source.jobs("train")
    scenes = [_draw_scene(job).scenario for job in jobs]
    together = [Simulation(sc, 7) for sc in scenes]
    alone = [Simulation(sc, 7) for sc in scenes]
    for _ in range(300):
        step_many(together)
        for s in alone:
            s.step()
    left = 0
    for a, b in zip(together, alone):
        assert a.n == b.n and a.people.issued == b.people.issued
        left += a.people.issued - a.n
        for col in ("pid", "position", "velocity", "heading", "target", "mode", "group"):
            assert getattr(a.people, col).tobytes() == getattr(b.people, col).tobytes(), col
    assert left > 0  # some people left the worlds


def test_the_routes_events_of_worlds_together_are_each_worlds_own():
    """People put in their sink, out of the map and on their target: the worlds where one
    of these happens do what their own after_move does, the others nothing."""
    from simcrowd.crowd.agents import WALK
    from simcrowd.crowd.batch import _after_moves
    from simcrowd.scenario import open_scenario

    def sims():
        out = [Simulation(open_scenario(n), 2) for n in ("corridor", "station", "plaza", "cafe")]
        for s in out:
            for _ in range(40):
                s.step()
        return out

    def nudge(sims):
        for k, s in enumerate(sims[:3]):
            p, b = s.people, s.behaviour
            heading = (p.sink >= 0, p.sink > -2, p.sink < 0)[k]  # sink, any, a waypoint
            walking = np.flatnonzero((p.mode == WALK) & heading)
            row = walking[0]
            if k == 0:  # into its sink's box, away from the sink point
                x0, y0, x1, y1 = b._sink_boxes[p.sink[row]]
                p.position[row] = (x0 + 0.01, y0 + 0.01)
            elif k == 1:  # off the map
                p.position[row] = (s.scenario.bounds.x1 + 1.0, p.position[row, 1])
            else:  # on its target
                p.position[row] = p.target[row]

    together, alone = sims(), sims()
    nudge(together)
    nudge(alone)
    _after_moves(together)
    for s in alone:
        s.behaviour.after_move()
    for a, b in zip(together, alone):
        assert a.n == b.n
        for col in ("pid", "position", "target", "mode", "reach", "sink"):
            assert getattr(a.people, col).tobytes() == getattr(b.people, col).tobytes(), col
    assert sum(a.n for a in together) < sum(s.n for s in sims())  # somebody left


@pytest.mark.parametrize("name", ["queue", "cafe", "station", "bottleneck"])
def test_step_many_equals_stepping_each_simulation_with_queues_joins_and_leaves(name):
    """The shipped crowd scenarios without a robot: queues (their people's facing), standing
    groups that people join and leave (their draws in turn), exits and sinks."""
    from simcrowd.scenario import load_scenario, resolve_scenario

    sc = load_scenario(resolve_scenario(name))
    together = [Simulation(sc, s) for s in range(3)]
    alone = [Simulation(sc, s) for s in range(3)]
    queued = 0
    for _ in range(400):
        step_many(together)
        for s in alone:
            s.step()
        queued += sum(len(q.units) for s in together for q in s.behaviour.queues.values())
    for a, b in zip(together, alone):
        assert a.n == b.n and a.step_index == b.step_index
        for col in ("pid", "position", "velocity", "heading", "heading_velocity", "target", "mode"):
            assert getattr(a.people, col).tobytes() == getattr(b.people, col).tobytes(), col
        assert a.behaviour.rng.random() == b.behaviour.rng.random()
    if name == "queue":
        assert queued  # somebody queued
