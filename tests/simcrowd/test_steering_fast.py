"""The one-pass :func:`simcrowd.crowd.steering.accelerations` equals, bit for bit, the composition of
the :mod:`simcrowd.crowd.forces` functions it replaces (the reference below), on random crowds."""

import copy
import math

import numpy as np
import pytest

from simcrowd.crowd import forces
from simcrowd.crowd.agents import APPROACH, QUEUE, STAND, WALK, People
from simcrowd.crowd.state import RobotPose
from simcrowd.crowd.steering import SteeringParams, Walls, accelerations


def reference_accelerations(people, walls, p, robot=None, robot_radius=0.0):
    """The force model composed from :mod:`simcrowd.crowd.forces`, one function per force."""
    pos, vel = people.position, people.velocity
    mode, radius = people.mode, people.radius
    e, dist = forces.unit(people.target - pos)
    facing = np.stack([np.cos(people.heading), np.sin(people.heading)], axis=1)
    moving = (mode == WALK) | (mode == APPROACH)
    look = np.where(moving[:, None], e, facing)
    if robot is not None:
        pos_x = np.vstack([pos, [[robot.x, robot.y]]])
        rad_x = np.append(radius, robot_radius)
        look_x = np.vstack([look, [[math.cos(robot.yaw), math.sin(robot.yaw)]]])
    else:
        pos_x, rad_x, look_x = pos, radius, look
    pairs = forces.neighbour_pairs(pos_x, p.neighbour_cutoff)
    n = people.n
    v0 = people.v0
    speed = np.where(mode == WALK, v0, np.minimum(v0, np.maximum(dist - 0.03, 0.0) / p.arrive_time))
    vel_x = np.vstack([vel, [[robot.vx, robot.vy]]]) if robot is not None else vel
    gap = forces.headway(pos_x, look_x, rad_x, pairs, vel_x)[:n]
    speed = np.minimum(speed, gap / p.headway_time)
    acc = forces.driving(vel, e * speed[:, None], p.tau)
    group_x = np.append(people.group, -2) if robot is not None else people.group
    gi, gj = group_x[pairs[:, 0]], group_x[pairs[:, 1]]
    weight = np.where((gi >= 0) & (gi == gj), p.same_group_weight, 1.0)
    if robot is not None:
        weight = np.where((pairs[:, 1] == n), 2.0, weight)
    stand_x = np.append(mode == STAND, False) if robot is not None else mode == STAND
    weight = np.where(stand_x[pairs[:, 0]] & stand_x[pairs[:, 1]] & (gi == gj), 0.0, weight)
    acc += forces.pair_repulsion(
        pos_x, look_x, rad_x, pairs, p.ped_strength, p.ped_range, p.anisotropy, weight
    )[:n]
    acc += forces.evasion(
        pos_x,
        look_x,
        vel_x,
        rad_x,
        pairs,
        np.where(moving, v0, 0.0) if robot is None else np.append(np.where(moving, v0, 0.0), 0.0),
        p.evasion_strength,
        p.evasion_range,
    )[:n]
    acc += forces.wall_repulsion(
        pos, radius, walls.a, walls.b, p.wall_strength, p.wall_range, p.wall_cutoff
    )
    wg = people.walking_groups()
    if (wg >= 0).any():
        acc += forces.group_gaze(pos, vel, e, wg, p.gaze, p.gaze_half_angle)
        acc += forces.group_attraction(pos, wg, p.attraction, p.attraction_reach)
        wg_x = np.append(wg, -1) if robot is not None else wg
        acc += forces.group_repulsion(
            pos_x, rad_x, wg_x, pairs, p.member_repulsion, p.member_margin
        )[:n]
    return acc


def random_crowd(rng, n, size=6.0):
    """``n`` people in a ``size`` m square: random modes, groups (some shared), headings,
    targets (some on the person: zero vectors), velocities (some zero)."""
    store = People()
    pos = rng.uniform(0, size, (n, 2))
    target = np.where(rng.random((n, 1)) < 0.1, pos, rng.uniform(0, size, (n, 2)))
    vel = rng.normal(0, 0.8, (n, 2)) * (rng.random((n, 1)) < 0.8)
    store.append(
        {
            "pid": store.new_ids(n),
            "v0": rng.uniform(0.5, 1.6, n),
            "radius": rng.uniform(0.15, 0.3, n),
            "height": np.full(n, 1.7),
            "mass": np.full(n, 70.0),
            "unit": np.full(n, -1),
            "group": rng.integers(-1, max(1, n // 3), n),
            "mode": rng.choice([WALK, APPROACH, STAND, QUEUE], n),
            "reach": np.full(n, 0.5),
            "heading": rng.uniform(-math.pi, math.pi, n),
            "sink": np.full(n, -1),
            "position": pos,
            "target": target,
            "velocity": vel,
        }
    )
    return store


WALLS = Walls([((0, 0), (6, 0)), ((0, 6), (6, 6)), ((3, 2), (3, 4)), ((1, 1), (1, 1.5))])


@pytest.mark.parametrize("seed", range(40))
def test_one_pass_accelerations_equal_the_composed_forces_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 40)) if seed % 4 else int(rng.integers(0, 4))  # include tiny crowds
    people = random_crowd(rng, n, size=float(rng.uniform(2, 10)))
    params = (
        SteeringParams()
        if seed % 3
        else SteeringParams(
            anisotropy=float(rng.uniform(0, 1)), member_margin=0.8, neighbour_cutoff=3.0
        )
    )
    walls = WALLS if seed % 2 else Walls([])
    robots = [
        None,
        RobotPose(*rng.uniform(0, 6, 2), float(rng.uniform(-3, 3)), *rng.normal(0, 1, 2)),
    ]
    for robot in robots:
        got = accelerations(people, walls, params, robot, 0.3 if robot is not None else 0.0)
        want = reference_accelerations(
            people, walls, params, robot, 0.3 if robot is not None else 0.0
        )
        assert got.shape == want.shape == (n, 2)
        assert got.tobytes() == want.tobytes(), np.abs(got - want).max()


def test_a_crowd_with_pairs_groups_and_a_robot_is_exercised():
    """The random crowds above do reach every branch: pairs, sidesteps, walking groups."""
    rng = np.random.default_rng(3)
    people = random_crowd(rng, 30, 4.0)
    assert (people.walking_groups() >= 0).sum() >= 4
    assert forces.neighbour_pairs(people.position, 2.0).shape[0] > 50
    robot = RobotPose(2.0, 2.0, 0.5, 0.3, 0.1)
    acc = accelerations(people, WALLS, SteeringParams(), robot, 0.3)
    assert (
        acc.tobytes()
        == reference_accelerations(people, WALLS, SteeringParams(), robot, 0.3).tobytes()
    )
    assert not np.allclose(acc, accelerations(people, WALLS, SteeringParams(), None))


def reference_update_heading(people, face, dt):
    """update_heading as computed for everybody, then selected."""
    from simcrowd.crowd.steering import (
        HEADING_MIN_SPEED,
        HEADING_SMOOTHING_TIME,
        TURN_TIME,
        wrap_angle,
    )

    people.heading_velocity += (people.velocity - people.heading_velocity) * min(
        1.0, dt / HEADING_SMOOTHING_TIME
    )
    hv = people.heading_velocity
    _, hs = forces.unit(hv)
    walk_h = np.arctan2(hv[:, 1], hv[:, 0])
    h = np.where(hs > HEADING_MIN_SPEED, walk_h, people.heading)
    fixed = ~np.isnan(face) & (hs < HEADING_MIN_SPEED)
    h = np.where(fixed, h + wrap_angle(np.nan_to_num(face) - h) * min(1.0, dt / TURN_TIME), h)
    people.heading = wrap_angle(h)


@pytest.mark.parametrize("seed", range(10))
def test_update_heading_equals_the_reference(seed):
    from simcrowd.crowd.steering import update_heading

    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 30))
    a = random_crowd(rng, n)
    a.heading_velocity = rng.normal(0, 0.4, (n, 2))
    b = copy.deepcopy(a)
    face = np.where(rng.random(n) < 0.5, rng.uniform(-4, 4, n), np.nan)
    for _ in range(3):
        update_heading(a, face, 1 / 30)
        reference_update_heading(b, face, 1 / 30)
        assert a.heading.tobytes() == b.heading.tobytes()
        assert a.heading_velocity.tobytes() == b.heading_velocity.tobytes()


def test_standing_spots_and_wander_equal_the_per_member_loop():
    from simcrowd.crowd.groups import StandingGroup, formation_spots
    from simcrowd.scenario import Formation

    spec = Formation(
        name="f",
        center=(3.0, -1.5),
        size=4,
        radius=None,
        idle=0.05,
        leave_rate=0.0,
        join_rate=0.0,
        max_size=6,
        exits=(),
    )
    sg = StandingGroup(spec, members=[4, 9, 2, 7], phase=0.7)
    ref_idle: dict = {}
    r1, r2 = np.random.default_rng(5), np.random.default_rng(5)
    a = math.exp(-0.1 / 2.0)
    s = spec.idle * math.sqrt(1 - a * a)
    for step in range(4):
        sg.wander(0.1, r1)
        noise = r2.normal(size=(len(sg.members), 2))
        for k, pid in enumerate(sg.members):
            ref_idle[pid] = a * ref_idle.get(pid, np.zeros(2)) + s * noise[k]
        k = len(sg.members)
        pts = formation_spots(sg.center, sg.phase + 2 * math.pi * np.arange(k) / k, sg.radius)
        want = np.array([pts[i] + ref_idle.get(pid, 0.0) for i, pid in enumerate(sg.members)])
        assert sg.spot_array().tobytes() == want.tobytes()
        assert {p: v.tobytes() for p, v in sg.idle.items()} == {
            p: v.tobytes() for p, v in ref_idle.items()
        }
        if step == 1:  # the ring is recomputed when the group changes
            sg.remove(9)
            ref_idle.pop(9)
            sg.add(11, np.array([3.0, 0.0]))
    assert len(sg.members) == 4 and 11 in sg.members


@pytest.mark.parametrize("seed", range(20))
def test_wall_repulsion_over_all_segments_equals_the_loop(seed):
    from simcrowd.crowd.steering import wall_repulsion

    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 15)) if seed else 1
    ends = rng.uniform(0, 8, (m, 2, 2))
    ends[: m // 3, 1] = ends[: m // 3, 0] + rng.choice([0.0, 1.0], (m // 3, 1)) * [
        0.0,
        2.0,
    ]  # points, verticals
    walls = Walls([(tuple(a), tuple(b)) for a, b in ends])
    n = int(rng.integers(0, 40))
    pos = rng.uniform(-1, 9, (n, 2))
    pos[: n // 4, 0] = ends[0, 0, 0] - 1.0  # on a bounding box edge grown by the cut-off
    radius = rng.uniform(0.15, 0.3, n)
    for cutoff in (1.0, 0.4):
        got = wall_repulsion(pos, radius, walls, 5.0, 0.1, cutoff)
        want = forces.wall_repulsion(pos, radius, walls.a, walls.b, 5.0, 0.1, cutoff)
        assert got.tobytes() == want.tobytes()
    assert (
        wall_repulsion(pos, radius, Walls([]), 5.0, 0.1, 1.0).tobytes()
        == np.zeros((n, 2)).tobytes()
    )


def reference_facing(behaviour):
    """:meth:`Behaviour.facing` as one loop over the standing groups and one over the queues."""
    people = behaviour.people
    face = np.full(people.n, np.nan)
    for sg in behaviour.standing:
        for pid in sg.members:
            row = people.row(pid)
            d = sg.center - people.position[row]
            face[row] = math.atan2(d[1], d[0])
    for q in behaviour.queues.values():
        for unit in q.units:
            for pid in unit:
                face[people.row(pid)] = math.atan2(-q.spec.direction[1], -q.spec.direction[0])
    return face


def test_facing_and_spots_over_all_standing_groups_at_once_equal_the_per_group_loop():
    from simcrowd.crowd.simulation import Simulation
    from simcrowd.scenario import parse_scenario

    sc = parse_scenario("""name: busy
duration: 60
world: {bounds: [0, 0, 20, 12]}
sinks: {west: [0, 0.5, 1, 11.5], east: [19, 0.5, 20, 11.5]}
queues:
  - {name: tickets, head: [10, 10.3], direction: [0, -1], spacing: 0.75, service_time: 2, exit: east}
formations:
  - {name: a, center: [5, 6], size: 4, join_rate: 0.8, leave_rate: 0.3, max_size: 6, exits: [west, east]}
  - {name: b, center: [15, 6], size: 3, join_rate: 0.8, leave_rate: 0.3, max_size: 6, exits: [east]}
sources:
  - {name: customers, area: [1.2, 2, 3, 6], rate: 0.3, initial: 3, route: [tickets], group_sizes: {1: 0.7, 2: 0.3}}
  - {name: past_w, area: [1.2, 1, 3, 3], rate: 0.6, route: [east]}
  - {name: past_e, area: [17, 1, 18.8, 3], rate: 0.6, route: [west]}
""")
    sim = Simulation(sc, 3)
    b = sim.behaviour
    standing_events = b._standing_events

    def checked_standing_events():  # every member's target is its spot, group by group
        standing_events()
        for sg in b.standing:
            for pid, spot in zip(sg.members, sg.spot_array()):
                assert b.people.target[b.people.row(pid)].tobytes() == spot.tobytes()

    b._standing_events = checked_standing_events
    memberships, queued = set(), 0
    for _ in range(600):
        sim.step()
        b = sim.behaviour
        assert b.facing().tobytes() == reference_facing(b).tobytes()
        memberships.add(tuple(tuple(sg.members) for sg in b.standing))
        queued += sum(len(u) for q in b.queues.values() for u in q.units)
    assert len(memberships) > 5 and queued > 0  # members came and went; people queued


def test_the_clip_ufunc_gives_np_clip_values_and_dtypes():
    rng = np.random.default_rng(0)
    x = rng.normal(0, 2, 200)
    x[::17] = np.nan
    x[::19] = -0.0
    for arr, lo, hi in ((x, -1.0, 1.0), (x.astype(np.float32), -1e3, 1e3), (x, 0.0, 1.0)):
        got, want = forces.clip_ufunc(arr, lo, hi), np.clip(arr, lo, hi)
        assert got.dtype == want.dtype and got.tobytes() == want.tobytes()
        out = arr.copy()
        forces.clip_ufunc(out, lo, hi, out=out)
        assert out.tobytes() == want.tobytes()
