"""The stacked end of a batched step (:mod:`simcrowd.nav.stacked`): every episode's
observation, reward, flags, info and metrics bit for bit its own ``finish_step``'s, where
the robots meet people, group spaces, walls and the bounds; the stacked observation rows
against :meth:`ObservationLayout.build` on made-up people (ties, more people and groups than
rows, confidences, ages, empty episodes); and the crowd's stacked parts
(:func:`simcrowd.crowd.groups.wander_all`)."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest
from test_vector import _same, _singles

from simcrowd.crowd.groups import StandingGroup, wander_all
from simcrowd.nav.env import GroupNavEnv
from simcrowd.nav.features import ObservationLayout
from simcrowd.nav.stacked import build_many, finish_many, stackable
from simcrowd.nav.vector import GroupNavVectorEnv
from simcrowd.scenario import Formation


def _toward(env, target, speed=1.0):
    """A holonomic action (robot frame) toward ``target`` (world), at ``speed`` m/s."""
    rx, ry = env._robot_xy()
    d = np.asarray(target, float) - (rx, ry)
    c, s = np.cos(env.yaw), np.sin(env.yaw)
    fwd = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    n = np.hypot(*fwd)
    return (fwd / max(n, 1e-9) * speed).astype(np.float32)


def _target(env, k, step):
    """Where robot ``k`` drives: the nearest group's centre (through group spaces, into
    people), a wall or out of the world, by turns."""
    p = env.sim.people
    if k % 3 == 0 and (p.group >= 0).any():
        lab = p.group[p.group >= 0]
        g = lab[step % len(lab)]
        return p.position[p.group == g].mean(axis=0)
    x0, y0, x1, y1 = env._bounds
    if k % 3 == 1:  # the nearest edge of the world, past it (a wall or the bounds)
        rx, ry = env.start
        edges = [(rx - x0, (x0 - 5, ry)), (x1 - rx, (x1 + 5, ry))]
        edges += [(ry - y0, (rx, y0 - 5)), (y1 - ry, (rx, y1 + 5))]
        return min(edges)[1]
    return env.goal


@pytest.mark.parametrize(
    "kw",
    [
        dict(scenario="nav-plaza", time_limit=8.0),
        dict(scenario="nav-corridor", time_limit=6.0, robot_visible=False),
        dict(scenario="nav-campus", time_limit=15.0, reward={"progress": 2.0}),
        dict(scenario="nav-crossing", time_limit=15.0, max_humans=4, max_groups=1, max_walls=2),
    ],
)
def test_finish_many_is_each_envs_finish_step(kw):
    n = 6
    envs = [GroupNavEnv(**kw) for _ in range(n)]
    twins = [GroupNavEnv(**kw) for _ in range(n)]
    assert stackable(envs)
    for k in range(n):
        _same(envs[k].reset(seed=40 + k), twins[k].reset(seed=40 + k))
    seen = dict.fromkeys(("collision", "out_of_bounds", "cut_through", "intrusion"), False)
    live = list(range(n))
    for step in range(60):
        if not live:
            break
        acts = {k: _toward(envs[k], _target(envs[k], k, step)) for k in live}
        for k in live:
            envs[k].begin_step(acts[k])
            twins[k].begin_step(acts[k])
            for _ in range(envs[k].substeps):
                envs[k].sim.step()
                twins[k].sim.step()
        obs, rew, term, trunc, infos = finish_many([envs[k] for k in live])
        for j, k in enumerate(live):
            o, r, te, tr, info = twins[k].finish_step()
            _same({key: v[j] for key, v in obs.items()}, o)
            _same((float(rew[j]), bool(term[j]), bool(trunc[j]), infos[j]), (r, te, tr, info))
            for ev in seen:
                seen[ev] |= info["events"][ev]
        live = [k for j, k in enumerate(live) if not (term[j] or trunc[j])]
    if kw["scenario"] == "nav-plaza":
        assert seen["cut_through"] and seen["intrusion"]  # group spaces were met
    assert seen["collision"] or seen["out_of_bounds"]


def test_perceived_and_truth_parts_through_the_batched_env():
    kw = dict(
        scenario="nav-plaza",
        observation="perceived",
        grouper="baseline:proximity",
        perceived_truth=("missed", "grouping"),
        time_limit=2.0,
    )
    batched, singles = GroupNavVectorEnv(3, **kw), _singles(3, **kw)
    rng = np.random.default_rng(5)
    _same(batched.reset(seed=1), singles.reset(seed=1))
    for _ in range(12):  # across an autoreset (8 steps an episode)
        a = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        _same(batched.step(a), singles.step(a))
    batched.close()
    singles.close()


def _people(rng, n, labels):
    pos = rng.uniform(-6, 6, (n, 2))
    if n >= 4:
        pos[1] = pos[0]  # equal distances: the stable order decides
        pos[3] = -pos[2] + 2 * np.array([0.3, -0.2])
    vel = rng.normal(0, 1, (n, 2))
    radius = rng.uniform(0.2, 0.3, n)
    group = rng.choice(labels, n).astype(np.int64)
    standing = rng.random(n) < 0.5
    return pos, vel, radius, group, standing


def test_envs_with_other_walls_or_listed_walls_are_not_stacked():
    # finish_many takes the walls (collisions) and the listed walls (observation rows) from
    # the first env: envs that differ in either must step one by one.
    corridor = GroupNavEnv(scenario="nav-corridor")
    assert stackable([corridor, GroupNavEnv(scenario="nav-corridor")])
    assert not stackable([corridor, GroupNavEnv(scenario="nav-campus", max_walls=8)])
    # same collision walls, other listed walls
    assert not stackable([corridor, GroupNavEnv(scenario="nav-corridor", bounds_in_walls=False)])


@pytest.mark.parametrize("seed", range(6))
def test_build_many_rows_equal_the_single_build(seed):
    rng = np.random.default_rng(seed)
    layout = ObservationLayout(max_humans=6, max_groups=2, max_walls=3, wall_range=4.0)
    walls = GroupNavEnv(scenario="nav-corridor")._seen_walls
    envs, inputs = [], []
    for k in range(7):
        n = [0, 1, 3, 9, 9, 14, 5][k]
        pos, vel, radius, group, standing = _people(rng, n, [-1, -1, 0, 2, 3, 7, 40])
        conf = rng.random(n) if k % 2 else None
        age = rng.uniform(0, 2e3, n) if k % 3 == 1 else None
        rxy = rng.uniform(0, 10, 2) * np.array([3.0, 0.5])
        env = SimpleNamespace(
            yaw=float(rng.uniform(-3.2, 3.2)),
            goal=rng.uniform(0, 20, 2),
            velocity=rng.normal(0, 1, 2),
            radius=0.3,
            v_max=1.0,
            _seen_walls=walls,
        )
        envs.append(env)
        inputs.append((pos, vel, radius, group, standing, conf, rxy, age))
    got = build_many(layout, envs, inputs)
    for k, (env, x) in enumerate(zip(envs, inputs)):
        want = layout.build(
            *x[:7],
            yaw=env.yaw,
            goal=env.goal,
            velocity=env.velocity,
            robot_radius=env.radius,
            v_max=env.v_max,
            walls=walls,
            age=x[7],
        )
        _same({key: v[k] for key, v in got.items()}, want, f"episode {k}")


@pytest.mark.parametrize("idles", [(0.05, 0.05, 0.0, 0.2, 0.1), (0.05,) * 5])
def test_wander_all_draws_and_moves_as_each_group_in_turn(idles):
    def groups():
        out = []
        for k, (size, idle) in enumerate(zip((3, 0, 4, 2, 1), idles)):
            spec = Formation(
                name=f"f{k}",
                center=(k, 0.0),
                size=max(size, 1),
                radius=None,
                join_rate=0.0,
                leave_rate=0.0,
                max_size=8,
                exits=("out",),
                idle=idle,
            )
            out.append(StandingGroup(spec, members=list(range(10 * k, 10 * k + size))))
        return out

    a, b = groups(), groups()
    ra, rb = np.random.default_rng(3), np.random.default_rng(3)
    for step in range(4):
        for g in a:
            g.wander(0.125, ra)
        wander_all(b, 0.125, rb)
        if step == 1:  # a member leaves: the offsets are rebuilt from the dict
            a[0].remove(1)
            b[0].remove(1)
        for ga, gb in zip(a, b):
            assert ga.spot_array().tobytes() == gb.spot_array().tobytes()
            assert {p: v.tobytes() for p, v in ga.idle.items()} == {
                p: v.tobytes() for p, v in gb.idle.items()
            }
    assert ra.random() == rb.random()  # the same number of draws
    copy.deepcopy(b)  # (the groups stay plain data)


def _keys_and_dtypes(d):
    out = []
    for k, v in d.items():
        out.append(k)
        out.append(_keys_and_dtypes(v) if isinstance(v, dict) else (v.dtype.str, v.shape))
    return out


def test_vector_infos_are_gymnasiums_add_info():
    env = GroupNavVectorEnv(4, scenario="nav-courtyard", time_limit=1.0, autoreset_mode="SameStep")
    env.reset(seed=[0, 1, 2, 3])
    rng = np.random.default_rng(0)
    ended = 0
    for step in range(6):
        a = rng.uniform(-1, 1, (4, 2)).astype(np.float32)
        *_, infos = env.step_arrays(a)
        infos[step % 4] = {**infos[step % 4], "note": "text", "extra": np.arange(3)}
        slow: dict = {}
        for i, info in enumerate(infos):
            slow = env._add_info(slow, info, i)
        fast = env._infos(infos)
        assert _keys_and_dtypes(fast) == _keys_and_dtypes(slow)
        _same(fast, slow)
        ended += int(fast["_final_obs"].sum()) if "final_obs" in fast else 0
    assert ended == 4  # every episode ended once (4 steps each), with its metrics
    env.close()
