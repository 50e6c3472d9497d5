import math

import numpy as np
import pytest

from simcrowd.crowd.robot import PathFollower, Robot
from simcrowd.crowd.world import World
from simcrowd.scenario import RobotSpec

DT = 0.1


def test_path_follower_heads_for_the_next_point_at_its_speed():
    f = PathFollower([(0, 0), (3, 4), (3, 10)], speed=1.5)
    vx, vy, yaw = f.command(0.0, 0.0, DT)
    assert (vx, vy) == pytest.approx((0.9, 1.2)) and yaw == pytest.approx(math.atan2(4, 3))
    assert f.leg == 1


def test_path_follower_moves_on_within_a_step_and_does_not_overshoot():
    f = PathFollower([(0, 0), (1, 0), (1.02, 0), (1.02, 5)], speed=1.0)
    vx, vy, _ = f.command(0.85, 0.0, DT)  # 0.15 m short: full speed
    assert (vx, vy) == pytest.approx((1.0, 0.0)) and f.leg == 1
    vx, vy, yaw = f.command(
        0.95, 0.0, DT
    )  # within one step's travel: on to the next point, 0.07 m away
    assert (
        f.leg == 2 and (vx, vy) == pytest.approx((0.7, 0.0)) and yaw == pytest.approx(0.0)
    )  # lands on it
    vx, vy, yaw = f.command(1.02, 0.0, DT)
    assert (
        f.leg == 3 and (vx, vy) == pytest.approx((0.0, 1.0)) and yaw == pytest.approx(math.pi / 2)
    )


def test_path_follower_stops_at_the_end_or_loops():
    f = PathFollower([(0, 0), (2, 0)], speed=1.0)
    assert tuple(f.command(1.99, 0.0, DT)) == (0.0, 0.0, None)
    assert tuple(f.command(1.99, 0.0, DT)) == (0.0, 0.0, None)
    g = PathFollower([(0, 0), (2, 0), (2, 2)], speed=1.0, loop=True)
    g.leg = 2
    vx, vy, _ = g.command(2.0, 1.95, DT)
    assert g.leg == 0 and vx < 0 and vy < 0  # back to the first point
    with pytest.raises(ValueError):
        PathFollower([(0, 0)], 1.0)


def test_robot_follows_its_path_in_the_world_until_driven_from_outside():
    world = World([])
    robot = Robot(
        RobotSpec(path=((1.0, 1.0), (1.0, 4.0), (3.0, 4.0)), speed=1.0, radius=0.3, loop=False),
        world,
    )
    pose = robot.pose()
    assert (pose.x, pose.y, pose.yaw) == pytest.approx(
        (1.0, 1.0, math.pi / 2)
    ) and robot.radius == 0.3
    for _ in range(60):  # 6 s at 1 m/s: 3 m up, 2 m right, then it waits at the end
        robot.control(DT)
        world.step(np.zeros((0, 2)), DT)
    pose = robot.pose()
    assert (pose.x, pose.y) == pytest.approx((3.0, 4.0), abs=0.11) and (pose.vx, pose.vy) == (
        0.0,
        0.0,
    )
    robot.set_velocity(-0.5, 0.0, yaw=math.pi)
    for _ in range(10):
        robot.control(DT)  # the path no longer counts
        world.step(np.zeros((0, 2)), DT)
    pose = robot.pose()
    assert (pose.vx, pose.vy, pose.yaw) == (-0.5, 0.0, math.pi) and pose.x == pytest.approx(
        2.5, abs=0.12
    )
