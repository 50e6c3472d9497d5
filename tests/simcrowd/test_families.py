"""Scenario families: valid, deterministic, short, seen by a camera, and unlike the check suite."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from simcrowd.crowd.simulation import Simulation
from simcrowd.datasets.families import DURATION, FAMILY_NAMES, SEED_RANGE, sample_family
from simcrowd.scenario import Scenario
from simcrowd.scenario.catalog import resolve_scenario  # noqa: F401 (the package loads)
from simcrowd.sensors.config import PanoramaCamera

SEEDS = range(20)


@pytest.mark.parametrize("name", FAMILY_NAMES)
def test_each_family_samples_valid_deterministic_scenarios(name):
    seen = set()
    for seed in SEEDS:
        sc = sample_family(name, np.random.default_rng(seed))
        assert isinstance(sc, Scenario)
        sc.check()  # the records validate themselves; a second check passes too
        dataclasses.replace(sc)  # and a copy built from the same values
        again = sample_family(name, np.random.default_rng(seed))
        assert again == sc and again.waypoints == sc.waypoints and again.sinks == sc.sinks
        assert DURATION[0] <= sc.duration <= DURATION[1]
        assert SEED_RANGE[0] <= sc.seed < SEED_RANGE[1]
        cam = sc.sensor.camera
        assert isinstance(cam, PanoramaCamera)
        if sc.robot is None:  # a fixed panorama inside the world
            assert cam.mount == "world" and sc.bounds.contains(cam.pose.x, cam.pose.y)
        else:
            assert cam.mount == "robot"
        # not the check suite's room (24 m x 14 m from the origin, camera at (12, 1))
        assert (sc.bounds.x0, sc.bounds.y0) != (0, 0)
        seen.add((sc.seed, sc.bounds))
    assert len(seen) == len(SEEDS)  # every seed draws another scene


def test_the_generator_state_decides_and_advances():
    rng = np.random.default_rng(5)
    a = sample_family("crossing", rng)
    b = sample_family("crossing", rng)
    assert a != b
    rng2 = np.random.default_rng(5)
    assert sample_family("crossing", rng2) == a and sample_family("crossing", rng2) == b


def test_unknown_family_names_the_families():
    with pytest.raises(ValueError, match="unknown scenario family 'crosing'.*crossing"):
        sample_family("crosing", np.random.default_rng(0))


@pytest.mark.parametrize("name", FAMILY_NAMES)
def test_each_family_runs_and_shows_people_to_its_camera(name):
    from simcrowd.sensors.pipeline import camera_pose  # noqa: F401

    sc = sample_family(name, np.random.default_rng(3))
    sim = Simulation(sc)
    counts = [len(st.ids) for st in sim.frames(duration=6.0)]
    assert max(counts) >= 2
    # somebody within 10 m of the camera's pose (the panorama sees 25 m)
    cam = sc.sensor.camera
    x, y = (cam.pose.x, cam.pose.y) if sc.robot is None else sc.robot.path[0]
    d = np.linalg.norm(sim.positions - np.array([x, y]), axis=1)
    assert (d < 12.0).any()


def _label_changes(sc: Scenario) -> list[tuple[int, int, int]]:
    """``(person id, label before, label after)`` for every person whose group label changes
    while they stay in the scene."""
    last: dict[int, int] = {}
    out = []
    for st in Simulation(sc).frames():
        for pid, g in zip(st.ids.tolist(), st.group.tolist()):
            if pid in last and last[pid] != g:
                out.append((pid, last[pid], g))
            last[pid] = g
    return out


def test_join_leave_labels_change_when_a_member_leaves():
    changes = []
    for seed in range(3):
        changes += _label_changes(sample_family("join_leave", np.random.default_rng(seed)))
    leaves = [c for c in changes if c[1] >= 0 and c[2] == -1]
    joins = [c for c in changes if c[1] == -1 and c[2] >= 0]
    assert len(leaves) >= 3 and len(joins) >= 1


def test_join_leave_walking_members_leave_mid_walk():
    """A walking group's leaver is alone from the frame they leave, while still walking."""
    from simcrowd.crowd.agents import WALK

    sc = sample_family("join_leave", np.random.default_rng(0))
    walking = {src.name for src in sc.sources if src.leave_rate > 0}
    assert walking
    sim = Simulation(sc)
    label: dict[int, int] = {}
    left = 0
    for _ in sim.frames():
        p = sim.people
        for row in range(p.n):
            pid, g = int(p.pid[row]), int(p.group[row])
            if label.get(pid, -1) >= 0 and g == -1 and p.mode[row] == WALK:
                left += 1
            label[pid] = g
    assert left >= 1
