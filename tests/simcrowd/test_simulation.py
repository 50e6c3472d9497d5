import numpy as np

from simcrowd.crowd.simulation import STAND, WALK, Simulation
from simcrowd.datasets.realism import (
    abreast_fraction,
    corridor_speed,
    max_overlap,
    member_distances,
    wall_crossings,
    weidmann_speed,
)
from simcrowd.scenario import parse_scenario

OPEN = """name: open
duration: 30
world:
  bounds: [0, 0, 60, 30]
  walls:
    - [[0, 0], [60, 0]]
sinks:
  east: [58, 1, 60, 29]
sources:
  - {name: w, area: [1, 1, 30, 29], initial: GROUPS, route: [east]}
group_sizes: SIZES
"""


def _frames(text, seed, duration):
    return list(Simulation(parse_scenario(text), seed).frames(duration))


def test_free_walkers_speed_follows_configured_distribution():
    fr = _frames(
        OPEN.replace("GROUPS", "80").replace("SIZES", "{1: 1}")
        + "people:\n  speed: {mean: 1.2, std: 0.2, min: 0.6, max: 1.8}\n",
        0,
        6,
    )
    v = np.linalg.norm(fr[-1].velocity, axis=1)
    assert abs(v.mean() - 1.2) < 0.08 and 0.12 < v.std() < 0.28


def test_pairs_walk_abreast_and_group_spacing_is_realistic():
    fr = _frames(OPEN.replace("GROUPS", "30").replace("SIZES", "{2: 0.7, 3: 0.3}"), 1, 10)[45:]
    d = member_distances(fr)
    assert 0.7 <= np.median(d) <= 1.0
    frac, n = abreast_fraction(fr)
    assert n > 100 and frac > 0.8


def test_corridor_speed_density_close_to_weidmann():
    v, rho = corridor_speed(1.5, length=30.0, t0=3.0, t1=7.0)
    assert abs(v / weidmann_speed(rho) - 1) < 0.25


def test_dense_room_no_overlap_no_wall_crossing():
    text = """name: dense
duration: 10
world:
  bounds: [0, 0, 8, 6]
  walls: [[[0, 0], [8, 0], [8, 6], [0, 6], [0, 0]], [[4, 0], [4, 2.5]], [[4, 3.5], [4, 6]]]
sinks: {out: [7, 2.6, 7.9, 3.4]}
group_sizes: {1: 1}
"""
    sc = parse_scenario(text)
    sim = Simulation(sc, 0)
    # 3 persons/m^2 on the west half, everyone pushing to the door
    g = np.stack(np.meshgrid(np.arange(0.3, 3.8, 0.53), np.arange(0.3, 5.8, 0.53)), -1).reshape(
        -1, 2
    )
    for p in g:
        sim.add_unit(p[None], ("out",))
    assert sim.n / (4 * 6) >= 3.0
    fr = list(sim.frames(6))
    assert max(max_overlap(f) for f in fr) <= 0.05
    assert wall_crossings(fr, sc) == 0


def test_join_and_leave_change_membership():
    text = """name: join
duration: 30
world: {bounds: [0, 0, 20, 10]}
sinks: {east: [19, 0, 20, 10], west: [0, 0, 1, 10]}
sources: [{name: w, area: [1.5, 4, 3, 6], rate: 0.5, initial: 1, route: [east], group_sizes: {1: 1}}]
formations:
  - {name: f, center: [10, 7], size: 2, join_rate: 2.0, leave_rate: 0.08, exits: [west]}
"""
    sim = Simulation(parse_scenario(text), 3)
    sg = sim.standing[0]
    initial = set(sg.members)
    seen_sizes, left = set(), False
    for _ in sim.frames(25):
        seen_sizes.add(len(sg.members))
        stood = sim.modes == STAND
        # everyone standing in the formation carries its label (-1 once alone)
        assert set(sim.groups[stood].tolist()) <= {sg.group_id}
        left = left or not initial <= set(sg.members)
    assert max(seen_sizes) >= 3 and left


def test_queue_serves_and_robot_moves():
    text = """name: q
duration: 40
world: {bounds: [0, 0, 20, 12]}
sinks: {east: [19, 0.5, 20, 11.5]}
queues: [{name: t, head: [10, 10], direction: [0, -1], service_time: 2, exit: east}]
sources: [{name: c, area: [1, 2, 3, 6], initial: 3, route: [t], group_sizes: {1: 1}}]
robot: {path: [[2, 1], [18, 1]], speed: 1.0}
"""
    sim = Simulation(parse_scenario(text), 0)
    frames = list(sim.frames(40))
    assert frames[0].n == 3 and frames[-1].n == 0  # all served and gone
    assert frames[-1].robot.x > 17.5 and abs(frames[100].robot.vx - 1.0) < 1e-6
    assert sim.people.issued == 3 and sim.n == 0 and sim.queues["t"].units == []


def test_robot_driven_from_outside_leaves_its_path():
    text = """name: nav
duration: 10
world: {bounds: [0, 0, 20, 12]}
sinks: {east: [19, 0.5, 20, 11.5]}
robot: {path: [[5, 5], [18, 5]], speed: 1.0}
"""
    sim = Simulation(parse_scenario(text), 0)
    for _ in range(30):
        sim.set_robot_velocity(0.0, 0.5, yaw=1.0)
        sim.step()
    pose = sim.robot_pose()
    assert (pose.x, pose.vy, pose.yaw) == (5.0, 0.5, 1.0) and abs(pose.y - 5.5) < 1e-9


_WALKING_LEAVERS = """name: walking-leavers
duration: 12
world: {{bounds: [0, 0, 30, 12]}}
sinks: {{east: [29, 3, 30, 9], north: [12, 11, 18, 12]}}
sources:
  - {{name: trio, area: [1, 4, 4, 8], initial: 1, route: [east], group_sizes: {{3: 1}}{extra}}}
"""


def test_walking_group_members_leave_mid_walk_and_are_alone_at_once():
    sc = parse_scenario(_WALKING_LEAVERS.format(extra=", leave_rate: 0.25, exits: [north]"))
    sim = Simulation(sc, 1)
    gid = int(sim.groups[0])
    assert gid >= 0 and (sim.groups == gid).all()
    leavers: dict[int, int] = {}  # person id -> 1 when walking to the exit
    for _ in sim.frames():
        p = sim.people
        for row in range(p.n):
            pid = int(p.pid[row])
            if p.group[row] == -1 and pid not in leavers:
                assert sim.modes[row] == WALK  # alone, still walking
                leavers[pid] = int(p.target[row][1] > 11)  # to the exit, not the group's sink
    assert leavers, "nobody left the walking group"
    # a group left with one member is dissolved: its last member is alone too, and walks on
    # to the group's sink
    assert len(leavers) in (1, 3)
    assert sum(leavers.values()) == (1 if len(leavers) == 1 else 2)


def test_walking_groups_without_a_leave_rate_stay_together():
    sim = Simulation(parse_scenario(_WALKING_LEAVERS.format(extra="")), 1)
    gid = int(sim.groups[0])
    for _ in sim.frames():
        assert (sim.groups == gid).all()


def test_walking_leave_rate_needs_exits_that_are_sinks():
    import pytest

    from simcrowd.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"sources\[0\]\.leave_rate: .*exits"):
        parse_scenario(_WALKING_LEAVERS.format(extra=", leave_rate: 0.25"))
    with pytest.raises(ScenarioError, match=r"sources\[0\]\.exits\[0\]: no sink named 'nort'"):
        parse_scenario(_WALKING_LEAVERS.format(extra=", leave_rate: 0.25, exits: [nort]"))
    with pytest.raises(ScenarioError, match=r"sources\[0\]\.leave_rate"):
        parse_scenario(_WALKING_LEAVERS.format(extra=", leave_rate: -1, exits: [north]"))


def test_hard_pairs_counts_close_same_way_strangers_and_far_members():
    from groupdet.tracks import TrackWindow
    from simcrowd.datasets.realism import hard_pairs

    frames = np.arange(0, 150, 10)  # 15 steps of 0.4 s at 25 fps
    t = frames / 25.0

    def track(x, y, vx, vy):  # at (x, y) at the key frame, at (vx, vy) m/s
        c = np.stack([x + vx * (t - t[-1]), y + vy * (t - t[-1])], 1)
        return np.concatenate([c - 0.3, c + 0.3], 1)

    boxes = np.stack(
        [
            track(0, 0, 1.0, 0.0),  # a: stranger to b, 1 m from it, the same way
            track(0, 1.0, 1.0, 0.2),  # b
            track(0, 5, 1.0, 0.0),  # c and d: one group, 2 m apart
            track(0, 7, 1.0, 0.0),
            track(0, -1.2, -1.0, 0.0),  # e: close to a, the other way
            track(1, 6, 0.1, 0.0),  # f: close to c and d, standing
        ]
    ).astype(np.float32)
    w = TrackWindow(
        boxes=boxes,
        present=np.ones(boxes.shape[:2], bool),
        person_ids=np.arange(6),
        frames=frames,
        groups=np.array([0, 1, 2, 2, 3, 4]),
        units="meters",
        fps=25.0,
    )
    h = hard_pairs([w])
    assert (h.key_frames, h.people, h.in_pairs, h.in_far) == (1, 6, 1, 1)
    assert h.out_pairs == 14 and h.out_hard == 1  # a-b only
    # a-b, a-e, f-c and f-d at 1.41 m; e-b at 2.2 m does not count
    assert h.out_close == 4
    assert h.out_hard_share == 1 / 14 and h.in_far_share == 1.0


def test_a_person_walking_alone_near_a_walking_group_joins_it():
    text = """name: walking-joiner
duration: 10
world: {bounds: [0, 0, 30, 12]}
sinks: {east: [29, 3, 30, 9], north: [12, 11, 18, 12]}
sources:
  - {name: pair, area: [1, 4, 4, 6], initial: 1, route: [east], group_sizes: {2: 1}, join_rate: 2.0}
  - {name: friend, area: [1, 6.6, 3, 7.6], initial: 1, route: [east], group_sizes: {1: 1}}
  - {name: far, area: [20, 0.5, 22, 2], initial: 1, route: [north], group_sizes: {1: 1}}
"""
    sim = Simulation(parse_scenario(text), 2)
    p = sim.people
    gid = int(p.group[0])
    friend, far = int(p.pid[2]), int(p.pid[3])
    assert p.group[2] == -1
    joined_at = None
    for f, _ in enumerate(sim.frames()):
        if joined_at is None and p.group[p.row(friend)] == gid:
            joined_at = f
            row = p.row(friend)
            # takes the group's route and speed at once
            assert (p.target[row] == p.target[p.row(int(p.pid[0]))]).all()
            assert p.v0[row] == p.v0[p.row(int(p.pid[0]))]
        if far in p:
            assert p.group[p.row(far)] == -1  # too far to join
    assert joined_at is not None and joined_at < 30
    # drawn in: walking with the group at the end
    d = np.linalg.norm(p.position[p.row(friend)] - p.position[p.group == gid].mean(axis=0))
    assert (p.group == gid).sum() == 3 and d < 1.5


def test_a_sources_spacing_widens_its_walking_groups_only():
    text = """name: spacing
duration: 14
world: {{bounds: [0, 0, 40, 16]}}
sinks: {{east: [39, 0, 40, 16]}}
sources:
  - {{name: tight, area: [1, 2, 4, 6], initial: 1, route: [east], group_sizes: {{3: 1}}}}
  - {{name: loose, area: [1, 9, 4, 14], initial: 1, route: [east], group_sizes: {{3: 1}}, spacing: {s}}}
"""
    spread = {}
    for s in (1.0, 1.8):
        sim = Simulation(parse_scenario(text.format(s=s)), 4)
        frames = list(sim.frames())[-60:]  # the last 4 s, after the start
        for name, rows in (("tight", [0, 1, 2]), ("loose", [3, 4, 5])):
            d = [
                np.linalg.norm(f.position[rows][:, None] - f.position[rows][None], axis=2).max()
                for f in frames
            ]
            spread[name, s] = float(np.mean(d))
    assert abs(spread["tight", 1.0] - spread["tight", 1.8]) < 0.1  # the other group: as it was
    assert spread["loose", 1.8] > spread["loose", 1.0] + 0.3
