import math

import numpy as np
import pytest

from groupdet.errors import ConfigError
from groupdet.params import from_mapping
from simcrowd.crowd.agents import QUEUE, STAND, WALK, People
from simcrowd.crowd.state import RobotPose
from simcrowd.crowd.steering import (
    SteeringParams,
    Walls,
    accelerations,
    capped_velocity,
    update_heading,
)

P = SteeringParams()
NO_WALLS = Walls([])


def _people(position, target, mode=WALK, group=-1, v0=1.2, velocity=None, heading=0.0):
    n = len(position)
    store = People()
    store.append(
        {
            "pid": store.new_ids(n),
            "v0": np.full(n, v0),
            "radius": np.full(n, 0.25),
            "height": np.full(n, 1.7),
            "mass": np.full(n, 70.0),
            "unit": np.full(n, -1),
            "group": np.broadcast_to(group, n),
            "mode": np.broadcast_to(mode, n),
            "reach": np.full(n, 0.5),
            "heading": np.broadcast_to(heading, n),
            "sink": np.full(n, -1),
            "position": np.asarray(position, float),
            "target": np.asarray(target, float),
            **({} if velocity is None else {"velocity": np.asarray(velocity, float)}),
        }
    )
    return store


def test_steering_params_defaults_and_checks():
    assert P.tau == 0.5 and P.anisotropy == 0.6 and P.gaze_half_angle == math.pi / 2
    for field, bad in [
        ("tau", 0.0),
        ("headway_time", -1),
        ("anisotropy", 1.5),
        ("wall_cutoff", float("nan")),
        ("max_speed_factor", "fast"),
    ]:
        with pytest.raises(ConfigError, match=f"SteeringParams.{field}: expected"):
            SteeringParams(**{field: bad})
    assert SteeringParams(anisotropy=1, tau=2).tau == 2  # integers are numbers
    with pytest.raises(ConfigError, match="did you mean 'tau'"):
        from_mapping(SteeringParams, {"tua": 0.4})


def test_lone_walker_accelerates_towards_target_at_the_relaxation_rate():
    people = _people([[0.0, 0.0]], [[10.0, 0.0]], v0=1.2)
    acc = accelerations(people, NO_WALLS, P)
    assert acc == pytest.approx(np.array([[1.2 / P.tau, 0.0]]))
    # moving already at the desired velocity: no force
    people.velocity = np.array([[0.0, 1.2]])
    people.target = np.array([[0.0, 10.0]])
    assert np.abs(accelerations(people, NO_WALLS, P)).max() < 1e-12


def test_arriving_person_slows_down_on_the_spot():
    people = _people([[0.0, 0.0]], [[0.33, 0.0]], mode=STAND, v0=1.2)
    acc = accelerations(people, NO_WALLS, P)
    assert acc[0, 0] == pytest.approx(((0.33 - 0.03) / P.arrive_time) / P.tau)


def test_oncoming_people_repel_and_sidestep():
    people = _people(
        [[0.0, 0.0], [1.0, 0.0]], [[10.0, 0.0], [-10.0, 0.0]], velocity=[[1.0, 0.0], [-1.0, 0.0]]
    )
    acc = accelerations(people, NO_WALLS, P)
    assert acc[0, 0] == pytest.approx(-acc[1, 0]) and acc[0, 1] == pytest.approx(
        -acc[1, 1]
    )  # mirror images
    assert acc[0, 1] != 0 and np.sign(acc[0, 1]) == -np.sign(
        acc[1, 1]
    )  # sidestepping to opposite sides
    alone = accelerations(_people([[0.0, 0.0]], [[10.0, 0.0]], velocity=[[1.0, 0.0]]), NO_WALLS, P)
    assert acc[0, 0] < alone[0, 0] and abs(acc[0, 1]) > 0.3  # held back, and a clear sidestep


def test_walls_and_robot_push_people_away():
    people = _people([[0.0, 0.3]], [[0.0, 0.3]], mode=STAND)
    acc = accelerations(people, Walls([((-5.0, 0.0), (5.0, 0.0))]), P)
    assert acc[0, 1] == pytest.approx(P.wall_strength * math.exp((0.25 - 0.3) / P.wall_range))
    assert acc[0, 0] == pytest.approx(0.0)
    robot = RobotPose(0.8, 0.3, math.pi, -0.5, 0.0)
    with_robot = accelerations(people, NO_WALLS, P, robot, robot_radius=0.3)
    assert with_robot[0, 0] < -0.1  # pushed west, away from the robot


def test_group_forces_keep_walking_members_together():
    pos = [[0.0, 0.0], [0.0, 3.0]]
    target = [[20.0, 0.0], [20.0, 3.0]]
    apart = accelerations(_people(pos, target, group=[-1, -1]), NO_WALLS, P)
    together = accelerations(_people(pos, target, group=[4, 4]), NO_WALLS, P)
    assert (
        together[0, 1] - apart[0, 1] > 0.5 and together[1, 1] - apart[1, 1] < -0.5
    )  # drawn to each other
    queued = accelerations(_people(pos, target, group=[4, 4], mode=QUEUE), NO_WALLS, P)
    assert queued[0, 1] == pytest.approx(0.0)  # group forces only for walking groups


def test_capped_velocity_limits_speed_to_a_factor_of_the_desired_speed():
    v = capped_velocity(
        np.array([[3.0, 4.0], [0.5, 0.0], [1.0, 0.0]]), np.array([1.0, 1.0, 0.1]), P
    )
    assert np.linalg.norm(v[0]) == pytest.approx(1.3) and v[0] == pytest.approx([0.78, 1.04])
    assert v[1] == pytest.approx([0.5, 0.0])  # under the cap: unchanged
    assert np.linalg.norm(v[2]) == pytest.approx(1.3 * 0.3)  # at least 0.3 m/s counts as desired


def test_heading_follows_walking_direction_and_standing_people_turn_to_their_face():
    people = _people(
        [[0.0, 0.0], [5.0, 5.0]],
        [[0.0, 0.0], [5.0, 5.0]],
        velocity=[[0.0, 1.0], [0.0, 0.0]],
        heading=0.0,
    )
    face = np.array([np.nan, math.pi / 2])
    for _ in range(150):  # 5 s
        update_heading(people, face, 1 / 30)
    assert people.heading == pytest.approx([math.pi / 2, math.pi / 2], abs=1e-3)
    people.velocity = np.zeros((2, 2))
    for _ in range(60):  # stopped walker keeps facing where it went (no fixed direction)
        update_heading(people, np.array([np.nan, np.nan]), 1 / 30)
    assert people.heading[0] == pytest.approx(math.pi / 2, abs=1e-3)
    update_heading(people, np.array([-math.pi + 0.1, np.nan]), 1 / 30)  # turns the short way round
    assert math.pi / 2 < people.heading[0] < math.pi
