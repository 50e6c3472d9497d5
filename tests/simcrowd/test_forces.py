import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from simcrowd.crowd import forces


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_isotropic_pair_forces_are_equal_and_opposite(seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 4, (12, 2))
    e, _ = forces.unit(rng.normal(size=(12, 2)))
    r = rng.uniform(0.2, 0.25, 12)
    pairs = forces.neighbour_pairs(pos, 2.0)
    f = forces.pair_repulsion(pos, e, r, pairs, 2.0, 0.3, anisotropy=1.0)
    assert np.allclose(f.sum(axis=0), 0, atol=1e-9)
    g = forces.group_repulsion(pos, r, rng.integers(-1, 3, 12), pairs, 1.0, 0.3)
    assert np.allclose(g.sum(axis=0), 0, atol=1e-9)


def test_pair_repulsion_hand_computed_with_anisotropy():
    pos = np.array([[0.0, 0.0], [1.0, 0.0]])
    e = np.array([[1.0, 0.0], [1.0, 0.0]])  # 0 looks at 1, 1 has 0 behind it
    r = np.array([0.25, 0.25])
    f = forces.pair_repulsion(pos, e, r, np.array([[0, 1]]), 2.0, 0.5, anisotropy=0.2)
    mag = 2.0 * math.exp((0.5 - 1.0) / 0.5)
    assert np.allclose(f[0], [-mag * 1.0, 0])  # in front: full weight
    assert np.allclose(f[1], [mag * 0.2, 0])  # behind: lambda


def test_neighbour_pairs_only_within_cutoff():
    pos = np.array([[0, 0], [1.5, 0], [5, 0]], float)
    assert forces.neighbour_pairs(pos, 2.0).tolist() == [[0, 1]]


def test_wall_repulsion_points_away_and_decays():
    pos = np.array([[0.0, 0.5], [0.0, -0.3], [0.0, 3.0]])
    r = np.full(3, 0.25)
    f = forces.wall_repulsion(
        pos, r, np.array([[-5.0, 0.0]]), np.array([[5.0, 0.0]]), 5.0, 0.1, 1.0
    )
    assert np.isclose(f[0, 1], 5.0 * math.exp((0.25 - 0.5) / 0.1)) and f[0, 0] == 0
    assert f[1, 1] < 0 and np.all(f[2] == 0)


def test_headway_sees_only_people_ahead_walking_the_same_way():
    pos = np.array([[0, 0], [1.0, 0.1], [2.0, 0.0], [0.5, 2.0]])
    e = np.tile([1.0, 0.0], (4, 1))
    vel = np.array([[1.0, 0], [1.0, 0], [-1.0, 0], [1.0, 0]])
    gap = forces.headway(pos, e, np.full(4, 0.25), forces.neighbour_pairs(pos, 3.0), vel)
    assert np.isclose(gap[0], math.hypot(1.0, 0.1) - 0.5)  # person 1 ahead, same way
    assert np.isinf(gap[1])  # person 2 is oncoming: no cap
    assert np.isinf(gap[3])


def test_group_attraction_and_gaze():
    pos = np.array([[0, 0], [3.0, 0], [10.0, 10.0]])
    grp = np.array([0, 0, -1])
    f = forces.group_attraction(pos, grp, 3.0)
    assert np.allclose(f, [[3, 0], [-3, 0], [0, 0]])
    # walking east, the partner straight behind: brake (alpha = 90 degrees beyond a 90 degree field)
    vel = np.array([[1.0, 0], [1.0, 0], [0, 0]])
    e = np.array([[1.0, 0], [1.0, 0], [1, 0]])
    g = forces.group_gaze(pos, vel, e, grp, 4.0, math.pi / 2)
    assert np.allclose(g[1], [-4.0 * math.pi / 2, 0]) and np.allclose(g[0], 0)


def test_evasion_keeps_right_head_on():
    pos = np.array([[0.0, 0.0], [1.5, 0.0]])
    e = np.array([[1.0, 0.0], [-1.0, 0.0]])
    f = forces.evasion(
        pos, e, e * 1.2, np.full(2, 0.25), np.array([[0, 1]]), np.full(2, 1.3), 1.0, 0.6
    )
    assert f[0, 1] < 0 and f[1, 1] > 0  # each to its own right: they separate
