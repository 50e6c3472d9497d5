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
