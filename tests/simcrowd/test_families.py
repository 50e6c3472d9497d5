"""Scenario families: valid, deterministic, short, seen by a camera, and unlike the check suite."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from simcrowd.crowd.simulation import Simulation
from simcrowd.datasets.families import DURATION, FAMILY_NAMES, SEED_RANGE, sample_family
from simcrowd.scenario import Scenario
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
def test_each_family_shows_people_to_its_camera(name):
    from simcrowd.datasets.record import simulate_and_sense

    sc = sample_family(name, np.random.default_rng(3))
    rec = simulate_and_sense(sc, duration=6.0).recording
    per_frame = np.bincount(np.searchsorted(rec.frames, rec.gt.frame), minlength=rec.frames.size)
    assert (per_frame >= 2).mean() >= 0.5  # the panorama reports two people or more


def test_occluded_groups_are_partly_hidden_from_the_camera():
    from simcrowd.datasets.record import simulate_and_sense
    from simcrowd.sensors.visibility import OCCLUSION_TAGS

    partly = []
    for seed in range(4):
        sc = sample_family("occluded", np.random.default_rng(seed))
        members = list(Simulation(sc).standing[0].members)  # the group, before any step
        gt = simulate_and_sense(sc, duration=6.0).recording.gt
        mine = np.isin(gt.person_id, members)
        hidden = gt.occlusion[mine] == OCCLUSION_TAGS.index("Fully_occluded")
        frames = gt.frame[mine]
        partly.append(
            np.mean(
                [
                    hidden[frames == f].any() and not hidden[frames == f].all()
                    for f in np.unique(frames)
                ]
            )
        )
    assert np.mean(partly) >= 0.3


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


def test_join_leave_walking_groups_lose_and_gain_members_mid_walk():
    """A walking group's leaver is alone from the step they leave, a joiner in the group
    from the step they join, both while walking."""
    from simcrowd.crowd.agents import WALK

    left = joined = 0
    for seed in range(3):
        sc = sample_family("join_leave", np.random.default_rng(seed))
        assert any(src.leave_rate > 0 and src.join_rate > 0 for src in sc.sources)
        sim = Simulation(sc)
        label: dict[int, int] = {}
        for _ in sim.frames():
            p = sim.people
            for row in range(p.n):
                pid, g = int(p.pid[row]), int(p.group[row])
                if pid in label and p.mode[row] == WALK:
                    left += label[pid] >= 0 and g == -1
                    joined += label[pid] == -1 and g >= 0
                label[pid] = g
    assert left >= 1 and joined >= 1


def test_standing_radius_is_the_simulators():
    from simcrowd.crowd.groups import formation_radius
    from simcrowd.datasets.families import _standing_radius

    for seed in range(10):
        sc = sample_family("passers_by", np.random.default_rng(seed))
        for f in sc.formations:
            want = formation_radius(f.size, f.radius, sc.group_spacing)
            assert _standing_radius(f, sc.group_spacing) == want


def test_some_samples_carry_the_camera_on_a_robot_that_sees_people():
    from simcrowd.datasets.families import ROBOT_SHARE
    from simcrowd.datasets.record import simulate_and_sense

    samples = [sample_family("join_leave", np.random.default_rng(s)) for s in range(40)]
    on_robot = [sc for sc in samples if sc.robot is not None]
    assert 0.1 < len(on_robot) / len(samples) < 2 * ROBOT_SHARE
    rec = simulate_and_sense(on_robot[0], duration=6.0).recording
    per_frame = np.bincount(np.searchsorted(rec.frames, rec.gt.frame), minlength=rec.frames.size)
    assert (per_frame >= 2).mean() >= 0.5
    # the occluded family keeps its camera where the group is hidden from
    assert all(sample_family("occluded", np.random.default_rng(s)).robot is None for s in range(20))
