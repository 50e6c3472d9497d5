"""The environment's fast paths equal, bit for bit, the computations they replaced (kept here
as references) on random worlds: the label index, the group-space cull, the observation,
the wall distance and the action clipping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simcrowd.crowd.steering import Walls
from simcrowd.nav.env import EXTENT_MARGIN, GroupNavEnv, wall_features
from simcrowd.nav.groupspace import (
    GroupSpace,
    label_index,
    label_sizes,
    nearby_group_spaces,
    point_segment_distance,
)
from simcrowd.nav.metrics import people_slowdown

_BIG = 1e3


def reference_nearby_group_spaces(position, radius, group, standing, a, b, margin):
    group = np.asarray(group)
    sel = group >= 0
    if not sel.any():
        return []
    labels, inv, counts = np.unique(group[sel], return_inverse=True, return_counts=True)
    L = len(labels)
    pos = position[sel]
    cen = (
        np.stack([np.bincount(inv, pos[:, 0], L), np.bincount(inv, pos[:, 1], L)], 1)
        / counts[:, None]
    )
    reach = np.zeros(L)
    np.maximum.at(reach, inv, np.hypot(*(pos - cen[inv]).T) + radius[sel])
    d = point_segment_distance(
        cen, np.asarray(a, np.float64)[None], np.asarray(b, np.float64)[None]
    )
    near = (counts >= 2) & (d <= reach + margin + 1e-9)
    out = []
    for g in labels[near]:
        idx = np.flatnonzero(group == g)
        out.append(
            GroupSpace.of(
                int(g), position[idx], radius[idx], bool(np.mean(standing[idx]) > 0.5), margin
            )
        )
    return out


def reference_build(env, pos, vel, radius, group, standing, confidence):
    """The observation as GroupNavEnv._build made it with np.unique and np.stack."""
    m, G = env.max_humans, env.max_groups
    rxy = env._robot_xy()
    c, s = math.cos(env.yaw), math.sin(env.yaw)
    rot = np.array([[c, s], [-s, c]])
    gvec = rot @ (env.goal - rxy)
    vr = rot @ env.velocity
    robot = np.array(
        [gvec[0], gvec[1], math.hypot(*gvec), vr[0], vr[1], c, s, env.radius, env.v_max], np.float32
    )
    humans = np.zeros((m, 7), np.float32)
    hmask = np.zeros(m, np.int8)
    groups = np.zeros((G, 8), np.float32)
    gmask = np.zeros(G, np.int8)
    hgroup = np.full(m, -1, np.int64)
    n = len(pos)
    if n:
        rel = (pos - rxy) @ rot.T
        vrel = vel @ rot.T
        dist = np.hypot(rel[:, 0], rel[:, 1])
        order = np.argsort(dist, kind="stable")[:m]
        k = len(order)
        labels, inv, counts = np.unique(group, return_inverse=True, return_counts=True)
        gsize = np.where(group >= 0, counts[inv], 1)
        humans[:k, 0:2] = rel[order]
        humans[:k, 2:4] = vrel[order]
        humans[:k, 4] = radius[order]
        humans[:k, 5] = dist[order]
        humans[:k, 6] = gsize[order]
        hmask[:k] = 1
        real = (labels >= 0) & (counts >= 2)
        if real.any():
            L = len(labels)
            cen = (
                np.stack([np.bincount(inv, rel[:, 0], L), np.bincount(inv, rel[:, 1], L)], 1)
                / counts[:, None]
            )
            gv = (
                np.stack([np.bincount(inv, vrel[:, 0], L), np.bincount(inv, vrel[:, 1], L)], 1)
                / counts[:, None]
            )
            reach = np.hypot(*(rel - cen[inv]).T) + radius
            ext = np.zeros(L)
            np.maximum.at(ext, inv, reach)
            stand = np.bincount(inv, standing.astype(np.float64), L) / counts > 0.5
            conf = (
                (np.bincount(inv, confidence, L) / counts) if confidence is not None else np.ones(L)
            )
            idx = np.flatnonzero(real)
            idx = idx[np.argsort(np.hypot(*cen[idx].T), kind="stable")][:G]
            j = len(idx)
            groups[:j, 0:2] = cen[idx]
            groups[:j, 2:4] = gv[idx]
            groups[:j, 4] = counts[idx]
            groups[:j, 5] = ext[idx] + EXTENT_MARGIN
            groups[:j, 6] = ~stand[idx]
            groups[:j, 7] = conf[idx]
            gmask[:j] = 1
            row_of_label = np.full(L, -1, np.int64)
            row_of_label[idx] = np.arange(j)
            hgroup[:k] = row_of_label[inv[order]]
    np.clip(humans, -_BIG, _BIG, out=humans)
    np.clip(groups, -_BIG, _BIG, out=groups)
    walls, wmask = wall_features(
        env._seen_walls.a, env._seen_walls.b, rxy, env.yaw, env.max_walls, env.wall_range
    )
    return {
        "robot": np.clip(robot, -_BIG, _BIG),
        "humans": humans,
        "humans_mask": hmask,
        "groups": groups,
        "groups_mask": gmask,
        "human_group": hgroup,
        "walls": walls,
        "walls_mask": wmask,
        "humans_age": np.zeros(m, np.float32),  # no ages given: everybody seen now
    }


def random_people(rng, n, size=20.0):
    pos = rng.uniform(0, size, (n, 2))
    # clustered groups: members near a group centre, some labels large, some alone
    labels = rng.integers(-1, max(1, n // 2), n) * int(rng.choice([1, 7]))
    for g in np.unique(labels[labels >= 0]):
        idx = np.flatnonzero(labels == g)
        pos[idx] = pos[idx[0]] + rng.normal(0, 0.6, (len(idx), 2))
    return pos, rng.normal(0, 1, (n, 2)), rng.uniform(0.15, 0.3, n), labels, rng.random(n) < 0.5


@pytest.mark.parametrize("seed", range(30))
def test_label_index_is_np_unique(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 60))
    cases = [
        rng.integers(-1, 8, n),
        rng.integers(-1, 10**6, n),
        rng.integers(-5, 3, n),
        rng.integers(0, 4, n).astype(np.uint8),
        np.full(n, -1),
        rng.integers(-1, 3, n).astype(np.int32),
    ]
    for labels in cases:
        got, want = label_index(labels), np.unique(labels, return_inverse=True, return_counts=True)
        for g, w in zip(got, want):
            assert g.dtype == w.dtype and g.shape == w.shape and np.array_equal(g, w)


@pytest.mark.parametrize("seed", range(30))
def test_nearby_group_spaces_equals_the_reference(seed):
    rng = np.random.default_rng(seed)
    pos, _, rad, group, standing = random_people(rng, int(rng.integers(0, 40)))
    for _ in range(5):
        a, b = rng.uniform(0, 20, 2), rng.uniform(0, 20, 2)
        if rng.random() < 0.3:
            b = a.copy()
        got = nearby_group_spaces(pos, rad, group, standing, a, b, 0.3)
        want = reference_nearby_group_spaces(pos, rad, group, standing, a, b, 0.3)
        assert [g.label for g in got] == [w.label for w in want]
        for g, w in zip(got, want):
            assert g.standing == w.standing and g.inflate == w.inflate and g.radius == w.radius
            for f in ("members", "centre", "hull"):
                assert getattr(g, f).tobytes() == getattr(w, f).tobytes()


def test_the_cull_keeps_some_and_drops_some():
    rng = np.random.default_rng(4)
    pos, _, rad, group, standing = random_people(rng, 30)
    kept = [
        len(
            nearby_group_spaces(
                pos, rad, group, standing, rng.uniform(0, 20, 2), rng.uniform(0, 20, 2), 0.3
            )
        )
        for _ in range(40)
    ]
    assert min(kept) == 0 and max(kept) >= 2


@pytest.fixture(scope="module")
def env():
    e = GroupNavEnv(scenario="nav-corridor")
    e.reset(seed=0)
    return e


@pytest.mark.parametrize("seed", range(25))
def test_observation_equals_the_reference(env, seed):
    rng = np.random.default_rng(seed)
    for _ in range(3):
        env.step(env.action_space.sample())
    env.yaw = float(rng.uniform(-math.pi, math.pi))
    env.velocity = rng.normal(0, 1, 2)
    pos, vel, rad, group, standing = random_people(rng, int(rng.integers(0, 45)), size=12.0)
    conf = rng.random(len(pos)) if seed % 2 else None
    got = env._build(pos, vel, rad, group, standing, conf, env._robot_xy())
    want = reference_build(env, pos, vel, rad, group, standing, conf)
    assert got.keys() == want.keys()
    for k in got:
        assert got[k].dtype == want[k].dtype and got[k].tobytes() == want[k].tobytes(), k
    if len(pos) > 10:
        assert got["groups_mask"].any()


@pytest.mark.parametrize("seed", range(10))
def test_nearest_wall_is_the_distance_matrix_minimum(seed):
    rng = np.random.default_rng(seed)
    segs = [
        ((rng.uniform(-5, 5), rng.uniform(-5, 5)), (rng.uniform(-5, 5), rng.uniform(-5, 5)))
        for _ in range(int(rng.integers(1, 12)))
    ]
    segs[0] = (segs[0][0], segs[0][0])  # a point
    walls = Walls(segs)
    for x, y in rng.uniform(-6, 6, (50, 2)):
        assert walls.nearest(float(x), float(y)) == float(
            walls.distance(np.array([[x, y]]))[0].min()
        )
    assert Walls([]).nearest(0.0, 0.0) == math.inf


@pytest.mark.parametrize("robot", ["holonomic", "unicycle"])
def test_action_clipping_is_np_clip(robot):
    e = GroupNavEnv(scenario="nav-plaza", robot=robot)
    e.reset(seed=1)
    rng = np.random.default_rng(0)
    actions = list(rng.uniform(-3, 3, (200, 2))) + [
        np.array(v)
        for v in (
            [-0.0, 0.0],
            [0.0, -0.0],
            [1.0, -1.0],
            [e.v_max, -e.w_max],
            [np.nan, 0.2],
            [np.inf, -np.inf],
            [-np.inf, np.inf],
        )
    ]
    for a in actions:
        yaw = float(rng.uniform(-math.pi, math.pi))
        e.yaw = yaw
        got = e._command(a)
        got_yaw = e.yaw
        e.yaw = yaw
        want = reference_command(e, a)
        assert np.array([*got, got_yaw]).tobytes() == np.array([*want, e.yaw]).tobytes(), a


def reference_command(env, action):
    a = np.asarray(action, np.float64).reshape(2)
    if env.robot_kind == "holonomic":
        vf, vl = (float(np.clip(x, -env.v_max, env.v_max)) for x in a)
        sp = math.hypot(vf, vl)
        if sp > env.v_max:
            vf, vl = vf * env.v_max / sp, vl * env.v_max / sp
        c, s = math.cos(env.yaw), math.sin(env.yaw)
        vx, vy = c * vf - s * vl, s * vf + c * vl
        if math.hypot(vx, vy) > 1e-6:
            env.yaw = math.atan2(vy, vx)
    else:
        v = float(np.clip(a[0], 0.0, env.v_max))
        w = float(np.clip(a[1], -env.w_max, env.w_max))
        env.yaw = float((env.yaw + w * env.dt + math.pi) % (2 * math.pi) - math.pi)
        vx, vy = v * math.cos(env.yaw), v * math.sin(env.yaw)
    return vx, vy


def test_label_index_kept_results_follow_the_labels():
    """A kept label index is only reused for equal labels (dtype, shape and values)."""
    labels = np.array([3, -1, 3, 0, 0, -1, 7])
    first = label_index(labels)
    labels[0] = 5  # the same array, changed in place
    for arr in (labels, labels.astype(np.int32), labels[::-1].copy()):
        got, want = label_index(arr), np.unique(arr, return_inverse=True, return_counts=True)
        for g, w in zip(got, want):
            assert g.dtype == w.dtype and np.array_equal(g, w)
    again = label_index(np.array([3, -1, 3, 0, 0, -1, 7]))
    assert all(np.array_equal(g, w) for g, w in zip(again, first))
    with pytest.raises(ValueError):
        again[1][0] = 9  # shared results are read-only


@pytest.mark.parametrize("seed", range(20))
def test_nearby_group_spaces_with_any_negative_labels(seed):
    """Labels below -1 count as alone too, as in the reference (``group >= 0``)."""
    rng = np.random.default_rng(100 + seed)
    pos, _, rad, _, standing = random_people(rng, int(rng.integers(1, 40)))
    for group in (
        rng.integers(-4, 5, len(pos)),
        rng.integers(0, 5, len(pos)).astype(np.uint8),
        np.full(len(pos), -1),
    ):
        for _ in range(3):
            a, b = rng.uniform(0, 20, 2), rng.uniform(0, 20, 2)
            got = nearby_group_spaces(pos, rad, group, standing, a, b, 3.0)
            want = reference_nearby_group_spaces(pos, rad, group, standing, a, b, 3.0)
            assert [g.label for g in got] == [w.label for w in want]
            for g, w in zip(got, want):
                assert g.members.tobytes() == w.members.tobytes() and g.standing == w.standing


@pytest.mark.parametrize("seed", range(10))
def test_label_sizes_are_the_unique_counts(seed):
    rng = np.random.default_rng(200 + seed)
    n = int(rng.integers(0, 50))
    for labels in (
        rng.integers(-1, 9, n),
        rng.integers(-3, 4, n),
        rng.integers(0, 3, n).astype(np.uint16),
        np.full(n, -1),
    ):
        lab, inv, counts, size, real = label_sizes(labels)
        want = np.unique(labels, return_inverse=True, return_counts=True)
        assert all(np.array_equal(g, w) for g, w in zip((lab, inv, counts), want))
        assert size.dtype == np.int64 and size.tolist() == [
            int((labels == v).sum()) if v >= 0 else 1 for v in labels.tolist()
        ]
        assert real.tolist() == [
            i
            for i, (v, c) in enumerate(zip(want[0].tolist(), want[2].tolist()))
            if v >= 0 and c >= 2
        ]


@pytest.mark.parametrize("seed", range(10))
def test_people_slowdown_with_given_distances(seed):
    rng = np.random.default_rng(300 + seed)
    n = int(rng.integers(0, 30))
    pos, vel = rng.uniform(0, 10, (n, 2)), rng.normal(0, 1, (n, 2))
    v0, walking, robot = rng.uniform(0.5, 1.5, n), rng.random(n) < 0.7, rng.uniform(0, 10, 2)
    dist = np.hypot(*(pos - robot).T)
    want = people_slowdown(robot, pos, vel, v0, walking, 3.0)
    assert people_slowdown(robot, pos, vel, v0, walking, 3.0, dist) == want
    if n:
        assert want[1] > 0 or not (walking & (dist <= 3.0)).any()
