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


def test_step_many_steps_a_simulation_with_other_walls_on_its_own():
    plaza, corridor = _sims("plaza", [0, 1]), _sims("corridor", [0])
    ref_p, ref_c = _sims("plaza", [0, 1]), _sims("corridor", [0])
    for _ in range(30):
        step_many([*plaza, *corridor])
        for s in (*ref_p, *ref_c):
            s.step()
    for a, b in zip((*plaza, *corridor), (*ref_p, *ref_c)):
        assert a.people.position.tobytes() == b.people.position.tobytes()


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
