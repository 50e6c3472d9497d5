import numpy as np
import pytest

from simcrowd.crowd.world import World

DT = 1 / 30


def _pairwise_gap(pos, radius):
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2) - (radius[:, None] + radius[None])
    return d[np.triu_indices(len(pos), 1)]


def test_state_round_trips_positions_and_velocities():
    w = World([])
    pos = np.array([[0.0, 0.0], [3.0, 1.0], [-2.0, 4.0]])
    w.add(pos, np.full(3, 0.2), np.full(3, 70.0))
    p, v = w.state()
    assert np.array_equal(p, pos) and np.array_equal(v, np.zeros((3, 2)))
    vel = np.array([[1.0, 0.0], [0.0, -0.5], [0.3, 0.4]])
    p, v = w.step(vel, DT)  # nobody touches: free flight
    assert np.allclose(v, vel) and np.allclose(p, pos + vel * DT)
    # removing a row moves the later ones up, order kept; the bodies keep their state
    w.remove([0])
    assert w.n == 2
    p2, v2 = w.state()
    assert np.array_equal(p2, p[1:]) and np.array_equal(v2, v[1:])
    w.add(np.array([[9.0, 9.0]]), [0.2], [60.0])
    p3, _ = w.state()
    assert np.array_equal(p3[:2], p[1:]) and np.array_equal(p3[2], [9.0, 9.0])


def test_overlapping_discs_are_pushed_apart():
    rng = np.random.default_rng(0)
    n = 30
    pos = rng.uniform(0, 1.5, (n, 2))  # a heap: many overlaps
    radius = rng.uniform(0.18, 0.25, n)
    w = World([])
    w.add(pos, radius, np.full(n, 70.0))
    assert _pairwise_gap(pos, radius).min() < -0.2
    for _ in range(120):
        p, _ = w.step(np.zeros((n, 2)), DT)
    assert _pairwise_gap(p, radius).min() > -0.02


def test_walls_are_not_crossed():
    w = World([((0.0, -5.0), (0.0, 5.0))])
    n = 9
    pos = np.stack([np.full(n, -1.0), np.linspace(-2, 2, n)], 1)
    w.add(pos, np.full(n, 0.2), np.full(n, 70.0))
    for _ in range(90):  # everybody pushes east at 2 m/s into the wall at x = 0
        p, v = w.step(np.tile([2.0, 0.0], (n, 1)), DT)
        assert (
            p[:, 0] < -0.1
        ).all()  # the centres stay west, the discs at most pressed into the wall
    assert np.allclose(p[:, 0], p[0, 0]) and np.allclose(
        p[:, 1], pos[:, 1]
    )  # held at the wall, no sliding
    w.step(np.tile([-1.0, 0.0], (n, 1)), DT)
    p, v = w.step(np.tile([-1.0, 0.0], (n, 1)), DT)
    assert np.allclose(v, [-1.0, 0.0])  # free again once they turn back


def test_kinematic_robot_moves_as_commanded_and_is_not_pushed():
    w = World([])
    w.add(np.array([[2.0, 0.0]]), [0.25], [70.0])  # a person in the robot's way
    w.add_robot(0.0, 0.0, 0.3, yaw=0.5)
    pose = w.robot_pose()
    assert (pose.x, pose.y, pose.yaw, pose.vx, pose.vy) == (0.0, 0.0, 0.5, 0.0, 0.0)
    w.set_robot(vx=1.0, vy=0.0, yaw=0.0)
    for _ in range(60):
        p, _ = w.step(np.zeros((1, 2)), DT)
    pose = w.robot_pose()
    assert pose.x == pytest.approx(2.0, abs=1e-9) and pose.y == pytest.approx(0.0, abs=1e-9)
    assert (pose.vx, pose.vy, pose.yaw) == (1.0, 0.0, 0.0)
    assert p[0, 0] > 2.2 and p[0, 0] - 0.25 > pose.x + 0.3 - 0.1  # the person was pushed ahead
    w.set_robot(x=5.0, y=5.0)  # teleport; the velocity is kept
    assert (w.robot_pose().x, w.robot_pose().y, w.robot_pose().vx) == (5.0, 5.0, 1.0)
    with pytest.raises(ValueError):
        w.add_robot(0, 0, 0.3)
    with pytest.raises(ValueError):
        World([]).set_robot(vx=1.0)
    assert World([]).robot_pose() is None
