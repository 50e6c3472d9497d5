"""Perceived observations: box ranges, the Kalman tracker, the truth swaps, leaving the world."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from groupdet.errors import ConfigError
from simcrowd.crowd.state import FrameState, RobotPose
from simcrowd.nav.config import NavConfig
from simcrowd.nav.env import GroupNavEnv, load_nav_scenario
from simcrowd.nav.perception import Perception, box_ranges
from simcrowd.nav.tracker import PeopleTracker, TrackerSettings
from simcrowd.sensors.config import PRESETS, TrackerNoise
from simcrowd.sensors.pipeline import sense

FAST = "baseline:proximity"


def _still(d: float, k: int) -> FrameState:
    return FrameState(
        frame=k,
        time=0.25 * k,
        ids=np.array([1]),
        position=np.array([[d, 0.0]]),
        velocity=np.zeros((1, 2)),
        heading=np.zeros(1),
        radius=np.array([0.23]),
        height=np.array([1.7]),
        group=np.array([-1]),
        robot=RobotPose(0.0, 0.0, 0.0, 0.0, 0.0),
    )


@pytest.mark.parametrize("d", [1.0, 2.0, 5.0])
def test_box_range_of_a_still_person(d):
    # a box cut off by the image's bottom edge (anyone nearer than ~2.7 m) must not be read
    # from its jittered bottom row: the old rule read a person at 1.0 m at 1.9 m on average
    sc = load_nav_scenario("crossing")
    sensor = replace(sc.sensor, noise=replace(sc.sensor.noise, tracker=TrackerNoise()))
    rng = np.random.default_rng(0)
    got = []
    for k in range(200):
        det = sense([_still(d, k)], sensor, rng, fps=4).detections
        b = det.boxes[det.person_id == 1]
        if len(b):
            got.append(box_ranges(b, sensor.camera, sensor.noise.detector)[0][0])
    got = np.array(got)
    assert len(got) > 100
    assert abs(got.mean() - d) < 0.06 * d
    assert got.std() < 0.15 * d  # the old rule: sd 1.0 m at 1.0 m


def _walk(tracker: PeopleTracker, steps, miss=(), dt=0.25, v=(1.0, 0.5), noise=0.1, seed=0):
    rng = np.random.default_rng(seed)
    R = np.eye(2) * noise**2
    out = []
    for k in range(steps):
        truth = np.array([2.0, 1.0]) + k * dt * np.array(v)
        if k in miss:
            tracker.step(k * dt, np.zeros((0, 2)), np.zeros((0, 2, 2)))
        else:
            z = truth + noise * rng.standard_normal(2)
            tracker.step(k * dt, z[None], R[None], np.array([7]))
        out.append(truth)
    return np.array(out)


def test_tracker_filters_velocity_and_keeps_a_person_through_misses():
    tr = PeopleTracker(TrackerSettings(max_coast=1.0))
    truth = _walk(tr, 20)
    assert tr.confirmed().all() and len(tr) == 1
    assert np.hypot(*(tr.x[0, 2:] - [1.0, 0.5])) < 0.3  # one-step differences: ~0.6 m/s sd
    # two misses: still reported, at the predicted position, with its age
    truth = _walk(tr := PeopleTracker(TrackerSettings(max_coast=1.0)), 22, miss=(20, 21))
    assert len(tr) == 1 and tr.confirmed()[0]
    assert tr.age()[0] == pytest.approx(0.5)
    assert np.hypot(*(tr.x[0, :2] - truth[-1])) < 0.4
    assert tr.person[0] == 7
    # past max_coast: gone
    _walk(tr := PeopleTracker(TrackerSettings(max_coast=1.0)), 26, miss=range(20, 26))
    assert len(tr) == 0


@pytest.mark.parametrize("dt, first", [(0.25, 2), (0.125, 4)])
def test_birth_delay_is_in_seconds(dt, first):
    # 0.5 s: at 4 steps/s the third detection is the first reported, at 8 steps/s the fifth
    tr = PeopleTracker(TrackerSettings(birth_delay=0.5))
    seen = []
    for k in range(6):
        tr.step(k * dt, np.array([[1.0, 0.0]]), np.eye(2)[None] * 0.01)
        seen.append(bool(tr.confirmed().any()))
    assert seen.index(True) == first


def test_tracker_pairs_two_people_by_position():
    tr = PeopleTracker()
    R = np.stack([np.eye(2) * 0.01] * 2)
    for k in range(8):
        a, b = [0.0 + 0.25 * k, 0.0], [0.0, 3.0 - 0.25 * k]
        z = np.array([b, a]) if k % 2 else np.array([a, b])  # the detections' order changes
        tr.step(0.25 * k, z, R, np.array([2, 1]) if k % 2 else np.array([1, 2]))
    assert len(tr) == 2
    by_person = dict(zip(tr.person.tolist(), tr.x[:, 2:].tolist()))
    assert np.allclose(by_person[1], [1.0, 0.0], atol=0.2)
    assert np.allclose(by_person[2], [0.0, -1.0], atol=0.2)


def test_perception_reports_ages_and_keeps_misses():
    sc = load_nav_scenario("crossing")
    perc = Perception(sc.sensor, 0.25, _Alone())
    ages = []
    for k in range(40):
        seen = perc.observe(_still(1.5, k), np.random.default_rng(k))
        if len(seen.pos):
            ages.append(seen.age.max())
            near = seen.person == 1
            assert np.allclose(seen.pos[near], [1.5, 0.0], atol=0.5)
    assert ages and max(ages) > 0  # a miss (24 % within ~1 m with jrdb-like) is coasted


class _Alone:
    name = "alone"

    def predict(self, window):
        from types import SimpleNamespace

        n = len(window.person_ids)
        return SimpleNamespace(labels=np.arange(n), scores=np.ones(n))


def test_a_detection_whose_track_merged_away_gives_no_other_track_its_box():
    """Two people 0.25 m apart (nearer than the tracker's merge distance) make a track that
    is merged away every few steps; its detection must not be credited to another track (it
    went to the tracker's last row, here the still person's at (1.5, 0), whose window then
    lost frames): with a clean sensor the still person keeps a box at every frame of every
    window, all of one place."""
    sc = load_nav_scenario("crossing")
    sensor = replace(sc.sensor, noise=PRESETS["clean"])
    windows, rows = [], []

    class Keep(_Alone):
        def predict(self, window):
            windows.append(window)
            return super().predict(window)

    perc = Perception(sensor, 0.25, Keep())
    step = perc.tracker.step
    perc.tracker.step = lambda *a, **k: rows.append(step(*a, **k)) or rows[-1]
    for k in range(30):
        f = replace(
            _still(1.5, k),
            ids=np.array([1, 2, 3]),
            position=np.array([[3.0, 1.0], [3.0, 1.25], [1.5, 0.0]]),
            velocity=np.zeros((3, 2)),
            heading=np.zeros(3),
            radius=np.full(3, 0.23),
            height=np.full(3, 1.7),
            group=np.full(3, -1),
        )
        seen = perc.observe(f, np.random.default_rng(k))
        if not len(seen.pos):
            continue
        w = windows[-1]
        mid = 0.5 * (w.boxes[..., 0] + w.boxes[..., 2])  # px
        for row in np.flatnonzero(seen.person == 3):
            assert w.present[row].all(), (k, w.present[row])
            assert np.ptp(mid[row]) < 20, (k, mid[row])
    assert any((r < 0).any() for r in rows)  # tracks did merge away


def _true_rows(env):
    p = env.sim.people
    rxy = env._robot_xy()
    c, s = np.cos(env.yaw), np.sin(env.yaw)
    return (p.position - rxy) @ np.array([[c, s], [-s, c]]).T


def test_perceived_truth_parts():
    env = GroupNavEnv(
        scenario="crossing",
        observation="perceived",
        grouper=FAST,
        perceived_truth=("missed", "false", "position"),
    )
    obs, _ = env.reset(seed=3)
    for _ in range(6):
        obs, *_ = env.step(np.zeros(2, np.float32))
    rows = np.unique(obs["humans"][obs["humans_mask"] == 1, :2], axis=0)  # one per person
    true = _true_rows(env)
    near = np.hypot(*true.T) <= env.base_scenario.sensor.visibility.max_range
    assert len(rows) == min(int(near.sum()), env.max_humans)
    d = np.hypot(*(rows[:, None] - true[None]).transpose(2, 0, 1)).min(1)
    assert d.max() < 1e-4


def test_perceived_truth_is_checked():
    with pytest.raises(ConfigError, match="perceived_truth"):
        NavConfig(perceived_truth=("missed", "colour"))
    assert NavConfig(perceived_truth=["grouping"]).perceived_truth == ("grouping",)
    c = NavConfig(perceived_truth=("missed",))
    assert NavConfig.from_mapping(c.to_dict()) == c


def test_leaving_the_bounds_ends_the_episode_as_a_failure():
    env = GroupNavEnv(scenario="plaza")  # open to the west: no wall at x = 0
    env.reset(seed=0)
    x0 = env.base_scenario.bounds.x0
    for _ in range(40):
        # 1 m/s towards -x in the world, as a robot-frame command
        c, s = np.cos(env.yaw), np.sin(env.yaw)
        a = np.array([-c, s], np.float32)
        obs, r, te, tr, info = env.step(a)
        if te or tr:
            break
    assert te and not tr
    assert info["events"]["out_of_bounds"] and not info["events"]["success"]
    assert env._robot_xy()[0] < x0
    m = info["episode_metrics"]
    assert m["out_of_bounds"] and not (m["success"] or m["collision"] or m["timeout"])
    assert info["reward_terms"]["collision"] == env.reward_config.collision


@pytest.mark.parametrize(
    "scene, people, groups",
    [("circle-crossing", 5, False), ("circle-crossing-20", 20, False),
     ("circle-crossing-groups", 5, True)],
)  # fmt: skip
def test_circle_crossing_scenes(scene, people, groups):
    sc = load_nav_scenario(scene)
    assert not sc.nav.robot_visible
    assert len(sc.sources) == people
    assert all(s.initial == 1 and s.rate == 0 for s in sc.sources)
    env = GroupNavEnv(scenario=scene)
    env.reset(seed=0)
    assert not env.robot_visible and not env.sim.robot_visible
    assert np.allclose(env.start, [0, -4], atol=0.02) and np.allclose(env.goal, [0, 4], atol=0.02)
    assert (env.sim.people.group >= 0).any() == groups
    # everybody starts about 4 m from the centre and walks towards the far side
    r = np.hypot(*env.sim.positions.T)
    assert (np.abs(r - 4.0) < 0.8).all()


def test_nav_robot_visible_is_read_and_checked(tmp_path):
    from pathlib import Path

    from simcrowd.errors import ScenarioError

    text = Path(load_nav_scenario("circle-crossing").path).read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("robot_visible: false", "robot_visible: maybe"))
    with pytest.raises(ScenarioError, match="robot_visible"):
        load_nav_scenario(bad)
    assert load_nav_scenario("plaza").nav.robot_visible  # the default: people see it
    assert not GroupNavEnv(scenario="plaza", robot_visible=False).robot_visible


def test_with_truth_swaps_each_part_alone():
    from simcrowd.nav.perception import Perceived, with_truth

    # world: persons 10, 11 (a pair), 12 (alone, missed), 13 (far, out of range)
    ids = np.array([10, 11, 12, 13])
    pos = np.array([[1.0, 0.0], [1.0, 0.8], [3.0, 0.0], [40.0, 0.0]])
    vel = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    group = np.array([5, 5, -1, -1])
    standing = np.array([False, False, True, True])
    seen = Perceived(
        pos=np.array([[1.2, 0.1], [1.1, 0.9], [6.0, 6.0]]),  # 10, 11 and a false positive
        vel=np.zeros((3, 2)),
        radius=np.full(3, 0.23),
        group=np.array([-1, -1, -1]),
        standing=np.ones(3, bool),
        confidence=np.full(3, 0.5),
        age=np.array([0.0, 0.5, 0.0]),
        person=np.array([10, 11, -1]),
    )
    args = (ids, pos, vel, group, standing, np.zeros(2), 15.0)
    assert with_truth(seen, (), *args) is seen
    got = with_truth(seen, ("missed",), *args)
    assert got.person.tolist() == [10, 11, -1, 12] and got.group[-1] == -1
    assert np.allclose(got.pos[-1], [3, 0]) and got.age[-1] == 0
    got = with_truth(seen, ("false",), *args)
    assert got.person.tolist() == [10, 11]
    got = with_truth(seen, ("position",), *args)
    assert np.allclose(got.pos[:2], pos[:2]) and np.allclose(got.pos[2], [6, 6])
    assert np.allclose(got.vel, 0)  # velocities stay perceived
    got = with_truth(seen, ("velocity",), *args)
    assert np.allclose(got.vel[:2], vel[:2]) and not got.standing[:2].any()
    got = with_truth(seen, ("grouping",), *args)
    assert got.group.tolist() == [5, 5, -1] and np.allclose(got.confidence, 1)
    assert np.allclose(got.pos, seen.pos)


def test_phantoms_live_from_step_to_step():
    # the noise model's false positives are static phantoms living fp_length frames on
    # average; sensed one image a step, they must persist across steps (and so be tracked)
    from simcrowd.sensors.config import DetectorNoise

    sc = load_nav_scenario("crossing")
    noise = replace(sc.sensor.noise, detector=DetectorNoise(fp_rate=0.5, fp_length=8.0))
    perc = Perception(replace(sc.sensor, noise=noise), 0.25, _Alone())
    rng = np.random.default_rng(1)
    nobody = replace(_still(5.0, 0), position=np.array([[400.0, 0.0]]))  # out of range
    confirmed = 0
    for k in range(40):
        seen = perc.observe(replace(nobody, frame=k, time=0.25 * k), rng)
        confirmed += int((seen.person == -1).sum())
        assert (seen.person == -1).all()
    assert confirmed >= 10
    assert perc.tracker.hits.max() >= 4  # one phantom seen at least four steps running
