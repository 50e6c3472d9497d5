import math

import numpy as np
import pytest

from simcrowd.crowd.groups import (
    QueueLine,
    StandingGroup,
    abreast_offsets,
    formation_radius,
    formation_spots,
    group_speed_factor,
    sample_unit_size,
)
from simcrowd.crowd.simulation import STAND, Simulation
from simcrowd.scenario import Formation, Queue, parse_scenario


def _formation(size=3, idle=0.0, radius=None, center=(2.0, 1.0)):
    return Formation(
        name="f",
        center=center,
        size=size,
        radius=radius,
        join_rate=0.0,
        leave_rate=0.0,
        max_size=8,
        exits=("out",),
        idle=idle,
    )


def test_abreast_offsets_side_by_side_and_symmetric():
    d = np.array([3.0, 4.0])  # any length: only the direction counts
    e = d / 5.0
    side = np.array([-e[1], e[0]])
    for size in (1, 2, 3):
        off = abreast_offsets(size, d)
        assert off.shape == (size, 2)
        assert np.allclose(off @ e, 0.0)  # nobody ahead of anybody: abreast
        assert np.allclose(off.sum(axis=0), 0.0)  # centred on the unit's point
        lateral = np.sort(off @ side)
        assert np.allclose(np.diff(lateral), 0.75)  # one spacing apart
    assert np.allclose(abreast_offsets(2, [1, 0], spacing=1.0), [[0, -0.5], [0, 0.5]])


def test_abreast_offsets_two_rows_beyond_three():
    off = abreast_offsets(5, np.array([1.0, 0.0]))
    front, back = off[:3], off[3:]
    assert np.allclose(front[:, 0], 0.0) and np.allclose(
        back[:, 0], -0.75
    )  # second row one spacing behind
    assert np.allclose(np.sort(front[:, 1]), [-0.75, 0, 0.75]) and np.allclose(
        np.sort(back[:, 1]), [-0.375, 0.375]
    )


def test_formation_radius_keeps_neighbours_apart():
    assert formation_radius(1) == formation_radius(2) == 0.45
    for k in range(3, 12):
        r = formation_radius(k)
        spots = formation_spots((0, 0), 2 * math.pi * np.arange(k) / k, r)
        gap = np.linalg.norm(spots[0] - spots[1])
        assert gap >= 0.75 - 1e-9 and (r == 0.45 or abs(gap - 0.75) < 1e-9)
    assert formation_radius(6) == pytest.approx(0.75)
    assert formation_radius(3, minimum=1.2) == 1.2 and formation_radius(
        8, minimum=0.1
    ) == formation_radius(8)


def test_group_speed_factor_slower_as_groups_grow():
    f = [group_speed_factor(k) for k in range(1, 10)]
    assert f[0] == 1.0 and f[1] == 0.88
    assert all(a >= b for a, b in zip(f, f[1:]))
    assert f[-1] == group_speed_factor(6)  # the table's last value beyond it


def test_sample_unit_size_follows_the_weights():
    sizes = ((1, 0.6), (2, 0.3), (4, 0.1))
    rng = np.random.default_rng(7)
    n = 20000
    draws = np.array([sample_unit_size(sizes, rng) for _ in range(n)])
    assert set(draws.tolist()) == {1, 2, 4}
    for s, w in sizes:
        freq = (draws == s).mean()
        assert abs(freq - w) < 4 * math.sqrt(w * (1 - w) / n)
    # weights need not sum to one
    assert {sample_unit_size(((3, 2.0), (5, 0.0)), rng) for _ in range(50)} == {3}


def test_standing_group_spots_on_circle_evenly_spaced():
    sg = StandingGroup(_formation(), members=[10, 11, 12, 13], phase=0.3)
    spots = sg.spots()
    assert list(spots) == [10, 11, 12, 13]
    pts = np.array(list(spots.values()))
    rel = pts - sg.center
    assert np.allclose(np.linalg.norm(rel, axis=1), formation_radius(4))
    ang = np.arctan2(rel[:, 1], rel[:, 0])
    assert np.allclose(np.diff(np.unwrap(ang)), math.pi / 2) and ang[0] == pytest.approx(0.3)


def test_standing_group_add_inserts_at_nearest_place_and_remove_keeps_spots():
    sg = StandingGroup(_formation(), members=[1, 2, 3], phase=0.0)  # spots at 0, 120, 240 degrees
    newcomer_at = sg.center + 2.0 * np.array(
        [math.cos(math.radians(170)), math.sin(math.radians(170))]
    )
    sg.add(9, newcomer_at)
    assert sg.members == [1, 2, 9, 3]  # between the members at 120 and 240 degrees
    spot = sg.spots()[9] - sg.center
    assert math.degrees(math.atan2(spot[1], spot[0])) == pytest.approx(
        170
    )  # a spot where they arrived
    before = sg.spots()
    sg.remove(1)  # the first member: the others keep their angles (then re-spaced)
    assert sg.members == [2, 9, 3]
    after = sg.spots()
    a_before = math.atan2(*(before[2] - sg.center)[::-1])
    a_after = math.atan2(*(after[2] - sg.center)[::-1])
    assert a_after == pytest.approx(a_before)
    empty = StandingGroup(_formation())
    empty.add(5, empty.center + np.array([0.0, 1.0]))
    assert empty.members == [5] and empty.phase == pytest.approx(math.pi / 2)


def test_standing_group_idle_motion_has_configured_spread():
    sg = StandingGroup(_formation(idle=0.1), members=[1, 2])
    rng = np.random.default_rng(0)
    offsets = []
    for _ in range(6000):
        sg.wander(1 / 30, rng)
        offsets.append(sg.idle[1])
    off = np.array(offsets[1000:])
    assert 0.06 < off.std(axis=0).mean() < 0.14  # stationary std = idle
    still = StandingGroup(_formation(idle=0.0), members=[1])
    still.wander(1 / 30, rng)
    assert still.idle == {}


def test_queue_line_spots_one_spacing_apart_in_order():
    q = QueueLine(
        Queue(
            name="q",
            head=(5.0, 5.0),
            direction=(0.0, -1.0),
            spacing=0.8,
            service_time=2.0,
            exit="out",
        ),
        units=[[4], [7, 8]],
    )
    spots = q.spots()
    assert list(spots) == [4, 7, 8]
    assert np.allclose(np.array(list(spots.values())), [[5, 5], [5, 4.2], [5, 3.4]])


def test_formation_in_a_simulation_stands_on_its_circle_facing_the_centre():
    sc = parse_scenario("""name: f
duration: 5
world: {bounds: [0, 0, 10, 10]}
sinks: {out: [9, 0, 10, 10]}
formations: [{name: f, center: [5, 5], size: 5, idle: 0.0, exits: [out]}]
""")
    sim = Simulation(sc, 0)
    f0 = sim.frame_state(0)
    rel = f0.position - np.array([5.0, 5.0])
    assert np.allclose(np.linalg.norm(rel, axis=1), formation_radius(5))
    to_centre = np.arctan2(-rel[:, 1], -rel[:, 0])
    assert np.allclose(np.angle(np.exp(1j * (f0.heading - to_centre))), 0.0)
    assert (sim.modes == STAND).all() and len(set(f0.group.tolist())) == 1 and f0.group[0] >= 0
