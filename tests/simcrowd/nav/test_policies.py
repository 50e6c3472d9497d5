"""Navigation policies on hand-made GroupNav-v0 observations (the toy world of
``tests/helpers/nav_world.py``): each drives a robot from (0, 0) to a goal at (8, 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_world import Person, ToyWorld, drive

from simcrowd.nav.evaluate import run_episodes
from simcrowd.nav.policies import (
    POLICIES,
    GroupAwareSocialForce,
    PolicyError,
    SamplingMPC,
    SocialForce,
    StraightToGoal,
    discrete_actions,
    parse_observation,
    to_discrete,
)

KINDS = ("holonomic", "unicycle")


def standing_pair():
    """A standing pair straddling the line to the goal, members 0.8 m either side: the gap
    between the bodies (1.0 m) lets a 0.3 m robot through, the group space (extent 1.4 m)
    does not."""
    return [Person((4, 0.8), group=0), Person((4, -0.8), group=0)]


@pytest.mark.parametrize("kind", KINDS)
def test_straight_goes_to_the_goal_in_a_straight_line_at_full_speed(kind):
    w = ToyWorld(robot=(0, 0), goal=(8, 0), heading=0.0 if kind == "holonomic" else 0.5, kind=kind)
    r = drive(w, StraightToGoal(robot=kind), steps=60)
    assert r["reached"]
    if kind == "holonomic":
        assert np.allclose(r["path"][:, 1], 0, atol=1e-6)
        assert len(r["actions"]) == 32  # 8 m at 1 m/s in 0.25 s steps
    else:
        assert len(r["actions"]) <= 36


def test_straight_slows_down_in_the_last_step_instead_of_overshooting():
    a = StraightToGoal().act(ToyWorld(robot=(0, 0), goal=(0.1, 0)).obs())
    assert a == pytest.approx([0.4, 0.0])  # 0.1 m in 0.25 s


@pytest.mark.parametrize("kind", KINDS)
def test_social_force_steers_around_a_person_in_the_way(kind):
    people = [Person((3, 0.05))]
    straight = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=people, kind=kind), StraightToGoal(robot=kind)
    )
    assert straight["min_gap"] < 0  # the floor walks into them
    r = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=people, kind=kind), SocialForce(robot=kind)
    )
    assert r["reached"] and r["min_gap"] > 0.1
    assert np.abs(r["path"][:, 1]).max() > 0.3  # it went round, not through


@pytest.mark.parametrize("kind", KINDS)
def test_social_force_passes_a_person_walking_head_on(kind):
    people = [Person((6, 0.0), vel=(-0.8, 0))]
    r = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=people, kind=kind), SocialForce(robot=kind)
    )
    assert r["reached"] and r["min_gap"] > 0.05


def test_social_force_is_stable_at_dt_025_in_free_space():
    # No oscillation: from standing, the speed rises monotonically to v_max and stays there.
    r = drive(ToyWorld(robot=(0, 0), goal=(20, 0)), SocialForce(), steps=30, tol=0)
    speed = np.hypot(*r["actions"].T)
    assert np.all(np.diff(speed) >= -1e-9) and speed[-1] == pytest.approx(1.0)
    assert np.allclose(r["actions"][:, 1], 0, atol=1e-9)


@pytest.mark.parametrize("kind", KINDS)
def test_group_aware_goes_around_a_standing_group_the_plain_one_cuts_through(kind):
    plain = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=standing_pair(), kind=kind),
        SocialForce(robot=kind),
    )
    aware = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=standing_pair(), kind=kind),
        GroupAwareSocialForce(robot=kind),
    )
    assert plain["reached"] and plain["disc_gap"][0] < -1.0  # straight through the middle
    assert aware["reached"] and aware["disc_gap"][0] > 0.2
    assert len(aware["actions"]) < 1.5 * len(plain["actions"])  # a detour, not a wander


def test_group_aware_pushes_harder_from_a_standing_group_than_from_a_walking_one():
    def lateral(vel):
        people = [Person((2.5, 1.2), vel=vel, group=0), Person((2.5, 2.0), vel=vel, group=0)]
        o = ToyWorld(robot=(0, 0), goal=(8, 0), people=people, velocity=np.array([1.0, 0])).obs()
        o["humans_mask"][:] = 0  # group-space force only
        return GroupAwareSocialForce().act(o)[1]

    # Both push right (the group is on the left); the standing one more. (The walking one
    # moves along +x, so its anticipated centre is as far as the standing one's.)
    standing, walking = lateral((0, 0)), lateral((0.0001, 0.2))
    assert standing < walking < 0


def test_a_group_around_the_goal_does_not_keep_the_robot_out():
    # The goal lies 0.1 m from both bodies. The toy world's people do not see the robot, and
    # mpc's default personal-space weight for such people (w_personal_unseen, 2.0) holds it
    # off a pass that close; with the weight of people who see it the group's space does
    # not keep it out.
    people = [Person((7, 0.7), group=0), Person((7, -0.7), group=0)]
    for policy in (GroupAwareSocialForce(), SamplingMPC(seed=0, w_personal_unseen=None)):
        r = drive(ToyWorld(robot=(0, 0), goal=(7.2, 0), people=people), policy, steps=60)
        assert r["reached"], type(policy).__name__
    r = drive(ToyWorld(robot=(0, 0), goal=(7.2, 0), people=people), SamplingMPC(seed=0), 60)
    assert not r["reached"]


@pytest.mark.parametrize("kind", KINDS)
def test_mpc_avoids_a_group_between_robot_and_goal(kind):
    r = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=standing_pair(), kind=kind),
        SamplingMPC(robot=kind, seed=0),
    )
    assert r["reached"] and r["disc_gap"][0] > 0.2 and r["min_gap"] > 0.5


def test_mpc_avoids_a_walking_group_crossing_its_path():
    people = [Person((4, -3), vel=(0, 0.9), group=0), Person((4.6, -3), vel=(0, 0.9), group=0)]
    straight = drive(ToyWorld(robot=(0, 0), goal=(8, 0), people=people), StraightToGoal())
    mpc = drive(ToyWorld(robot=(0, 0), goal=(8, 0), people=people), SamplingMPC(seed=0))
    assert straight["disc_gap"][0] < 0
    assert mpc["reached"] and mpc["disc_gap"][0] > 0


def test_mpc_drives_onto_the_goal_before_an_oncoming_walker_arrives():
    """The episode ends on arrival, so what the rollout meets after it costs nothing: with
    the goal 0.6 m ahead and a walker 2 m ahead coming at 1 m/s, mpc drives straight on
    (arriving at 0.5 s, the walker still 1.2 m off); costing the points after arrival,
    as ``goal_ends=False`` does, it turns away."""

    def world():
        return ToyWorld(robot=(0, 0), goal=(0.6, 0), people=[Person((2.0, 0.0), vel=(-1.0, 0))])

    def mpc(**kw):  # (the personal-space weight of people who see the robot)
        return SamplingMPC(seed=0, w_personal_unseen=None, **kw)

    o = parse_observation(world().obs())
    on = np.array([[1.0, 0.0]])
    assert mpc().costs(o, on)[0] < 0.1
    assert mpc(goal_ends=False).costs(o, on)[0] > 25  # a contact after arrival
    assert mpc().act(world().obs()) == pytest.approx([1.0, 0.0])
    assert mpc(goal_ends=False).act(world().obs()) != pytest.approx([1.0, 0.0])
    r = drive(world(), mpc(), steps=4, tol=0.3)
    assert r["reached"] and r["min_gap"] > 0.5


def test_mpc_standing_margin_widens_the_margin_round_a_standing_person_blind_to_it():
    """A standing person whom the robot would pass 0.1 m off at the horizon's end: within
    half a walker's margin (0.5 x 0.3 m/s x 1 s) with ``standing_margin=0.5`` when they do
    not see the robot, so the pass costs a (late, graded) collision; none by default or
    when people see the robot."""
    o = parse_observation(ToyWorld(robot=(0, 0), goal=(3, 0), people=[Person((1.0, 0.7))]).obs())
    on = np.array([[1.0, 0.0]])
    half = SamplingMPC(seed=0, standing_margin=0.5).costs(o, on)[0]
    assert half - SamplingMPC(seed=0).costs(o, on)[0] > 10
    see = SamplingMPC(seed=0, standing_margin=0.5, people_see_robot=True)
    assert half - see.costs(o, on)[0] > 10
    with pytest.raises(PolicyError, match="standing_margin"):
        SamplingMPC(standing_margin=1.5)


def test_mpc_social_prediction_pushes_jammed_strangers_apart_and_leaves_groups_together():
    """Two strangers standing 0.5 m apart (bodies overlapping 0.1 m) who do not see the
    robot are foreseen pushed apart along the line between them (``predict="social"``, the
    default), symmetric; not moved with the constant-velocity prediction or when they see
    the robot; the same two as one group are not pushed."""
    people = [Person((2.0, 0.25)), Person((2.0, -0.25))]
    o = parse_observation(ToyWorld(robot=(0, 0), goal=(8, 0), people=people).obs())
    t = 0.125 * np.arange(1, 9)
    for still in (SamplingMPC(predict="constant"), SamplingMPC(people_see_robot=True)):
        assert np.allclose(still.predict_people(o, t), o.human_pos[None])
    q = SamplingMPC(seed=0).predict_people(o, t)
    spread = q[:, 0, 1] - q[:, 1, 1]
    assert np.all(np.diff(spread) > 0) and spread[-1] > 0.7  # 0.5 m at the start
    assert np.allclose(q[:, 0, 1], -q[:, 1, 1]) and np.allclose(q[..., 0], o.human_pos[0, 0])
    pair = [Person((2.0, 0.25), group=0), Person((2.0, -0.25), group=0)]
    og = parse_observation(ToyWorld(robot=(0, 0), goal=(8, 0), people=pair).obs())
    assert np.allclose(SamplingMPC(seed=0).predict_people(og, t), og.human_pos)
    with pytest.raises(PolicyError, match="predict"):
        SamplingMPC(predict="ballistic")
    with pytest.raises(PolicyError, match="push_range"):
        SamplingMPC(predict="social", push_range=0)


def test_mpc_prices_near_passes_by_w_personal_unseen_only_where_people_do_not_see_it():
    """A person standing 0.45 m beside the line to the goal: the personal-space cost of the
    straight candidate scales with ``w_personal_unseen`` where people do not see the robot
    and with ``w_personal`` where they do (``w_personal_unseen`` then changes nothing);
    None takes ``w_personal``; a negative weight is refused."""
    o = parse_observation(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=[Person((1.0, 0.45), vel=(0.0, 0.0))]).obs()
    )
    straight = np.array([[1.0, 0.0]])

    def cost(**kw):
        return float(SamplingMPC(seed=0, **kw).costs(o, straight)[0])

    base = cost(w_personal_unseen=0.0)
    near = cost(w_personal_unseen=1.0) - base  # one unit of the personal-space term
    assert near > 0.05
    assert cost(w_personal_unseen=4.0) - base == pytest.approx(4 * near)
    assert cost() - base == pytest.approx(2 * near)  # the default, 2.0
    assert cost(w_personal=1.0, w_personal_unseen=None) - base == pytest.approx(near)
    seen = dict(people_see_robot=True)
    assert cost(w_personal=1.0, w_personal_unseen=4.0, **seen) == cost(
        w_personal=1.0, w_personal_unseen=0.0, **seen
    )
    assert SamplingMPC(w_personal_unseen=None).w_personal_unseen == SamplingMPC().w_personal
    with pytest.raises(PolicyError, match="w_personal_unseen"):
        SamplingMPC(w_personal_unseen=-1.0)


def test_mpc_is_seeded():
    # (its speed, a few ms a step with 20 people, is measured by benchmarks/nav_env.py)
    o = ToyWorld(
        robot=(0, 0), goal=(8, 0), people=standing_pair() + [Person((2, -2), vel=(0.3, 0.5))] * 18
    ).obs()
    a, b, c = SamplingMPC(seed=1), SamplingMPC(seed=1), SamplingMPC(seed=2)
    assert np.array_equal(a.candidates(1.0), b.candidates(1.0)) and not np.array_equal(
        a.candidates(1.0), c.candidates(1.0)
    )
    a.reset(5), b.reset(5)
    assert np.array_equal(a.act(o), b.act(o))


def test_random_policy_is_seeded_and_within_the_speed_limit():
    from simcrowd.nav.policies import RandomPolicy

    o = ToyWorld(robot=(0, 0), goal=(8, 0), people=[]).obs()
    a, b, c = RandomPolicy(seed=3), RandomPolicy(seed=3), RandomPolicy(seed=4)
    xs = np.array([a.act(o) for _ in range(200)])
    assert np.array_equal(xs, np.array([b.act(o) for _ in range(200)]))
    assert not np.array_equal(xs, np.array([c.act(o) for _ in range(200)]))
    speed = np.hypot(xs[:, 0], xs[:, 1])
    assert speed.max() <= 1.0 + 1e-6 and speed.mean() > 0.5  # uniform on the disc: mean 2/3 v_max
    assert (xs[:, 0] < 0).mean() > 0.3  # not biased toward the goal


@pytest.mark.parametrize("name", list(POLICIES))
def test_unicycle_actions_stay_in_range(name):
    rng = np.random.default_rng(0)
    policy = POLICIES[name](robot="unicycle", v_max=1.2, w_max=0.8, seed=0)
    for _ in range(30):
        people = [
            Person(
                tuple(rng.uniform(-3, 3, 2)),
                vel=tuple(rng.uniform(-1, 1, 2)),
                group=int(rng.integers(-1, 3)),
            )
            for _ in range(int(rng.integers(0, 8)))
        ]
        w = ToyWorld(
            robot=(0, 0),
            goal=tuple(rng.uniform(-8, 8, 2)),
            heading=float(rng.uniform(-3, 3)),
            people=people,
            velocity=rng.uniform(-1, 1, 2),
            v_max=1.2,
        )
        a = policy.act(w.obs())
        assert a.dtype == np.float32 and a.shape == (2,)
        assert 0 <= a[0] <= 1.2 + 1e-6 and -0.8 - 1e-6 <= a[1] <= 0.8 + 1e-6


@pytest.mark.parametrize("name", list(POLICIES))
def test_holonomic_actions_stay_within_the_speed_limit(name):
    rng = np.random.default_rng(1)
    policy = POLICIES[name](robot="holonomic", seed=0)
    for _ in range(30):
        people = [
            Person(tuple(rng.uniform(-2, 2, 2)), group=int(rng.integers(-1, 2))) for _ in range(5)
        ]
        w = ToyWorld(
            robot=(0, 0),
            goal=tuple(rng.uniform(-8, 8, 2)),
            people=people,
            velocity=rng.uniform(-1, 1, 2),
            v_max=0.7,
        )
        a = policy.act(w.obs())
        assert a.dtype == np.float32 and np.hypot(*a) <= 0.7 + 1e-5


def test_the_discrete_table_has_81_actions_stop_first_speeds_up_to_v_max():
    t = discrete_actions("holonomic", 1.5, 1.0)
    assert t.shape == (81, 2) and np.all(t[0] == 0)
    speeds = np.hypot(*t[1:].T).reshape(5, 16)
    assert np.allclose(speeds, speeds[:, :1]) and speeds[-1, 0] == pytest.approx(1.5)
    assert np.all(np.diff(speeds[:, 0]) > 0)
    u = discrete_actions("unicycle", 1.0, 0.5)
    assert (
        np.all(u[1:, 0] > 0)
        and u[1:, 1].min() == pytest.approx(-0.5)
        and u[1:, 1].max() == pytest.approx(0.5)
    )


def test_to_discrete_picks_the_nearest_entry():
    assert to_discrete([0, 0], "holonomic", 1.0, 1.0) == 0
    i = to_discrete([0, 1.0], "holonomic", 1.0, 1.0)  # full speed to the left
    assert discrete_actions("holonomic", 1.0, 1.0)[i] == pytest.approx([0, 1.0], abs=1e-9)
    j = to_discrete([1.0, -0.5], "unicycle", 1.0, 0.5)
    assert discrete_actions("unicycle", 1.0, 0.5)[j] == pytest.approx([1.0, -0.5])


@pytest.mark.parametrize("name", list(POLICIES))
def test_discrete_policies_return_an_index(name):
    o = ToyWorld(robot=(0, 0), goal=(0, 5), people=standing_pair()).obs()
    a = POLICIES[name](discrete=True, seed=0).act(o)
    assert isinstance(a, int) and 0 <= a < 81


def test_padding_rows_and_masked_groups_are_ignored():
    o = ToyWorld(robot=(0, 0), goal=(8, 0), people=standing_pair()).obs()
    p = parse_observation(o)
    assert (
        p.human_pos.shape == (2, 2)
        and p.group_centre.shape == (1, 2)
        and list(p.human_group) == [0, 0]
    )
    o["groups_mask"][:] = 0
    p = parse_observation(o)
    assert p.group_centre.shape == (0, 2) and list(p.human_group) == [-1, -1]
    # Without its group row, the group-aware policy acts like the plain one.
    assert np.allclose(GroupAwareSocialForce().act(o), SocialForce().act(o))


def test_bad_observations_and_arguments_are_clear_errors():
    o = ToyWorld(robot=(0, 0), goal=(8, 0)).obs()
    del o["groups"]
    with pytest.raises(PolicyError, match="observation has no 'groups'"):
        StraightToGoal().act(o)
    o = ToyWorld(robot=(0, 0), goal=(8, 0)).obs()
    o["humans"] = o["humans"][:, :5]
    with pytest.raises(PolicyError, match=r"observation\['humans'\]: expected shape"):
        StraightToGoal().act(o)
    with pytest.raises(PolicyError, match="robot: expected one of holonomic, unicycle"):
        StraightToGoal(robot="diff")
    with pytest.raises(PolicyError, match="v_max"):
        SocialForce(v_max=0)


def test_a_unicycle_facing_away_from_the_goal_turns_on_the_spot_first():
    o = ToyWorld(robot=(0, 0), goal=(8, 0), heading=math.pi - 0.1, kind="unicycle").obs()
    v, omega = StraightToGoal(robot="unicycle", w_max=1.0).act(o)
    assert v == 0 and abs(omega) == pytest.approx(1.0)


@pytest.mark.parametrize("kind", KINDS)
def test_the_discrete_table_is_the_environments(kind):
    from simcrowd.nav.env import discrete_actions as env_table

    assert np.array_equal(discrete_actions(kind, 1.3, 0.9), env_table(kind, 1.3, 0.9))


def test_mpc_foresees_the_jam_at_the_circle_crossings_centre():
    # circle-crossing, seed 500022 (the first validation seed on which mpc collided when it
    # took people at constant velocity): a person jostled out of the jam at the centre walks
    # into the robot they do not see; with the push among people foreseen (the default) the
    # robot keeps clear and reaches the goal
    # (at the personal-space weight it was found with: the default 2.0 for people who do not
    # see the robot keeps it clear of that person either way)
    kwargs = {"scenario": "circle-crossing"}
    old = "w_personal_unseen=0.5"
    assert run_episodes(f"mpc?predict=constant&{old}", kwargs, [500022])[0]["collision"]
    assert run_episodes(f"mpc?{old}", kwargs, [500022])[0]["success"]
