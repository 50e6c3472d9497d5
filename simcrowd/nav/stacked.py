"""The end of a step of many :class:`~simcrowd.nav.env.GroupNavEnv`\\ s at once: collisions,
group spaces, reward, metrics and observations computed over the stacked rows of every
episode (:func:`finish_many`, what :mod:`simcrowd.nav.vector` runs after the simulations).

Each episode's result is bit for bit what its own :meth:`GroupNavEnv.finish_step` gives:
every element-wise operation is the single environment's, applied to the episodes' rows
stacked (people of episode 0, then of episode 1, ...); sums, sorts and label indexes are
taken per episode in the same order (bincounts over labels offset per episode, stable sorts
keyed by episode first); the 2 x 2 rotations (BLAS matrix products, whose rounding depends
on the shape) run as stacked products of the same per-episode shapes. What stays per
episode: the robot's pymunk position, the few group spaces near the robot's step, the reward
terms and the info dicts, the episode recorder, and perception (perceived observations).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..crowd.agents import APPROACH, QUEUE, STAND, WALK
from ..crowd.forces import clip_ufunc as _clip
from .features import BIG, EXTENT_MARGIN, ObservationLayout, group_rows
from .groupspace import GroupSpace
from .outcome import step_outcome

__all__ = ["begin_many", "finish_many", "build_many", "stackable", "STACK_MIN"]

#: Fewest episodes :mod:`simcrowd.nav.vector` steps through :func:`begin_many` and
#: :func:`finish_many` (with fewer, each env's own methods are cheaper than the stacked
#: passes).
STACK_MIN = 3


def stackable(envs: Sequence) -> bool:
    """Whether ``envs`` share what :func:`finish_many` takes from the first: the observation
    layout, the walls, the margin, the comfort distance and the observation kind."""
    first = envs[0]
    for e in envs[1:]:
        if (
            e._layout != first._layout
            or e.margin != first.margin
            or e.observation_kind != first.observation_kind
            or not all(
                np.array_equal(getattr(e, w).a, getattr(first, w).a)
                and np.array_equal(getattr(e, w).b, getattr(first, w).b)
                for w in ("_walls", "_seen_walls")
            )
        ):
            return False
    return True


def _segments(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts ``int64[E]`` of each episode's rows in the stacked rows and each row's episode."""
    starts = np.zeros(len(counts), np.int64)
    np.cumsum(counts[:-1], out=starts[1:])
    return starts, np.repeat(np.arange(len(counts)), counts)


def begin_many(envs: Sequence, actions: Sequence) -> None:
    """:meth:`GroupNavEnv.begin_step` of every env of ``envs`` with its action of
    ``actions``, already checked (:func:`~simcrowd.nav.actions.check_box_action` or the index
    :func:`~simcrowd.nav.actions.check_discrete_action` gave): the robots driven, the goal
    distances before the step taken over the stacked positions."""
    for e in envs:
        if e.sim is None:
            raise RuntimeError("call reset() before step()")
    before = np.array([e.sim.world._robot.position for e in envs], np.float64).reshape(-1, 2)
    goal = np.array([e.goal for e in envs]).reshape(-1, 2) - before
    goal_before = np.hypot(goal[:, 0], goal[:, 1]).tolist()
    for k, e in enumerate(envs):
        vx, vy = e._command(actions[k])
        e.sim.set_robot_velocity(vx, vy, e.yaw)
        e._pending = (before[k].copy(), goal_before[k], vx, vy)


def finish_many(
    envs: Sequence, group_batch: bool = False
) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, list]:
    """:meth:`GroupNavEnv.finish_step` of every env of ``envs`` (each after its
    :meth:`~GroupNavEnv.begin_step` and its simulation steps; they must be
    :func:`stackable`): ``(obs, rewards float64[E], terminated bool[E], truncated bool[E],
    infos)``, ``obs`` the observations batched (a leading ``E`` axis), each row bit for bit
    the env's own.

    ``group_batch`` (perceived observations): the grouper reads the windows of all
    episodes in one ``predict_many`` call instead of one ``predict`` per episode; faster, but
    a learned grouper's batched forward pass is not bit for bit its per-window one (BLAS
    rounding depends on the batch; affinities about 1e-6 apart), so a group label or
    confidence may differ from the single env's."""
    E = len(envs)
    first = envs[0]
    pend = [e._pending for e in envs]
    before = np.array([p[0] for p in pend])
    goal_before = [p[1] for p in pend]
    after = np.empty((E, 2))
    for k, e in enumerate(envs):
        e.steps += 1
        e.velocity = np.array([pend[k][2], pend[k][3]])
        after[k] = e.sim.world._robot.position
    goal = np.array([e.goal for e in envs])
    gd = goal - after
    goal_after = np.hypot(gd[:, 0], gd[:, 1]).tolist()
    md = after - before
    moved = np.hypot(md[:, 0], md[:, 1]).tolist()
    radius = np.array([e.radius for e in envs])

    stores = [e.sim.people for e in envs]
    counts = np.array([p.n for p in stores], np.int64)
    starts, env_of = _segments(counts)
    cat = np.concatenate
    pos = cat([p.position for p in stores])
    vel = cat([p.velocity for p in stores])
    rad = cat([p.radius for p in stores])
    mode = cat([p.mode for p in stores])
    group = cat([p.group for p in stores])
    v0 = cat([p.v0 for p in stores])
    # distances robot-people (np.hypot(*(pos - after).T) - rad - radius per episode)
    rel = pos - after[env_of]
    centre = np.hypot(rel[:, 0], rel[:, 1])
    d_people = centre - rad - radius[env_of]
    d_min = np.full(E, math.inf)
    has = counts > 0
    if has.any():
        d_min[has] = np.minimum.reduceat(d_people, starts[has])
    hit_wall = _walls_hit(first._walls, after, radius)
    standing = (mode == STAND) | (mode == QUEUE)
    walking = (mode == WALK) | (mode == APPROACH)
    near_groups = _nearby_groups(pos, rad, group, env_of, starts, before, after, first.margin)
    # people_slowdown over the stacked rows (its sum per episode, as there)
    near = np.array([e.near for e in envs])
    sel = walking & (centre <= near[env_of])
    slow_n = np.bincount(env_of[sel], minlength=E)
    sv = vel[sel]
    slow_v = np.maximum(0.0, 1.0 - np.hypot(sv[:, 0], sv[:, 1]) / np.maximum(v0[sel], 1e-9))
    slow_at = np.zeros(E + 1, np.int64)
    np.cumsum(slow_n, out=slow_at[1:])

    rewards = np.zeros(E)
    terminated = np.zeros(E, bool)
    truncated = np.zeros(E, bool)
    infos: list = []
    inputs: list = []
    later: list = []  # (perceived, group_batch) episodes whose grouping waits
    for k, e in enumerate(envs):
        n = int(counts[k])
        a, b = int(starts[k]), int(starts[k]) + n
        ax, ay = float(after[k, 0]), float(after[k, 1])
        dmin = float(d_min[k])
        collision = (dmin < 0.0) or bool(hit_wall[k])
        x0, y0, x1, y1 = e._bounds
        outside = (not collision) and not (x0 <= ax <= x1 and y0 <= ay <= y1)
        success = (not collision) and (not outside) and goal_after[k] < e.radius
        ended = collision or outside or success
        timeout = (not ended) and e.steps >= e._max_steps
        p, st = stores[k], standing[a:b]
        spaces = (
            GroupSpace.of(
                int(g),
                p.position[idx],
                p.radius[idx],
                bool(np.mean(st[idx]) > 0.5),
                e.margin,
            )
            for g in near_groups[k]
            for idx in (np.flatnonzero(p.group == g),)
        )
        s0, s1 = int(slow_at[k]), int(slow_at[k + 1])
        slowdown = (float(slow_v[s0:s1].sum()), s1 - s0) if s1 > s0 else (0.0, 0)
        rewards[k], info = step_outcome(
            e,
            spaces,
            before[k],
            after[k],
            collision=collision,
            outside=outside,
            success=success,
            timeout=timeout,
            d_min=dmin,
            goal_before=goal_before[k],
            goal_after=goal_after[k],
            moved=moved[k],
            slowdown=slowdown,
        )
        rxy = after[k].copy()
        if e.observation_kind == "ground_truth":
            p = stores[k]
            inputs.append(
                (p.position, p.velocity, p.radius, p.group, standing[a:b], None, rxy, None)
            )
        elif group_batch:  # (grouped below, every episode's window in one call)
            e._record_frame(rxy)
            tracks = e._perception.observe_tracks(e._frames[-1], e._sensor_rng)
            later.append((k, rxy, standing[a:b], tracks, info))
            inputs.append(None)
            info["truth"] = None  # (its place among the keys)
        else:
            e._record_frame(rxy)
            seen, truth = e._perceive(rxy, standing[a:b])
            inputs.append((*seen.people(), rxy, seen.age))
            info["truth"] = truth
        terminated[k] = bool(collision or success or outside)
        truncated[k] = bool(timeout)
        if terminated[k] or truncated[k]:
            e.recorder.finish(success, collision, timeout, outside)
            info["episode_metrics"] = e.recorder.metrics()
        infos.append(info)
    if later:
        _group_together(envs, later, inputs)
    obs = build_many(first._layout, envs, inputs)
    return obs, rewards, terminated, truncated, infos


def _group_together(envs: Sequence, later: Sequence, inputs: list) -> None:
    """The grouping and the rest of the perception of the episodes ``later`` holds
    (``(episode, robot xy, standing, tracks, info)``, ``tracks`` what
    :meth:`~simcrowd.nav.perception.Perception.observe_tracks` gave): the windows of the
    episodes of one grouper in one ``predict_many`` call; their inputs and truths filled in."""
    from .perception import Perceived

    waiting: dict[int, list] = {}
    for j, (k, _, _, tracks, _) in enumerate(later):
        if not isinstance(tracks, Perceived):
            waiting.setdefault(id(envs[k]._perception.grouper), []).append(j)
    preds: dict[int, object] = {}
    for js in waiting.values():
        grouper = envs[later[js[0]][0]]._perception.grouper
        got = grouper.predict_many([later[j][3][0] for j in js])
        preds.update(zip(js, got))
    for j, (k, rxy, st, tracks, info) in enumerate(later):
        e = envs[k]
        if j in preds:
            tracks = e._perception.grouped(tracks, preds[j])
        seen, truth = e._perceive(rxy, st, seen=tracks)
        inputs[k] = (*seen.people(), rxy, seen.age)
        info["truth"] = truth


def _walls_hit(walls, after: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """``bool[E]``: ``walls.nearest(x, y) < radius`` for each robot (its operations, stacked)."""
    if not len(walls):
        return np.zeros(len(after), bool)
    walls.nearest(0.0, 0.0)  # (fills its cached columns)
    ux, uy, ll, ax, ay = walls._ab
    qx = after[:, 0:1] - ax
    qy = after[:, 1:2] - ay
    t = _clip((qx * ux + qy * uy) / ll, 0.0, 1.0)
    dx = qx - t * ux
    dy = qy - t * uy
    return ~(np.sqrt(dx * dx + dy * dy).min(axis=1) >= radius)


def _nearby_groups(pos, rad, group, env_of, starts, before, after, margin) -> list[list[int]]:
    """Per episode, the labels of the groups :func:`~simcrowd.nav.groupspace.nearby_group_spaces`
    keeps for the robot's step ``before -> after`` (its cull, over the stacked rows)."""
    E = len(before)
    out: list[list[int]] = [[] for _ in range(E)]
    sel = np.flatnonzero(group >= 0)
    if not sel.size:
        return out
    g = group[sel].astype(np.int64)
    span = int(g.max()) + 1
    key = env_of[sel] * span + g
    keys, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    pair = counts >= 2
    if not pair.any():
        return out
    L = len(keys)
    p = pos[sel]
    cen = np.empty((L, 2))
    cen[:, 0] = np.bincount(inv, p[:, 0], L)
    cen[:, 1] = np.bincount(inv, p[:, 1], L)
    cen /= counts[:, None]
    reach = np.zeros(L)
    d = p - cen[inv]
    np.maximum.at(reach, inv, np.hypot(d[:, 0], d[:, 1]) + rad[sel])
    genv = keys // span
    a = before[genv]
    ab_e = after - before
    denom = np.maximum(ab_e[:, 0] * ab_e[:, 0] + ab_e[:, 1] * ab_e[:, 1], 1e-18)
    ab = ab_e[genv]
    ap = cen - a
    t = _clip((ap[:, 0] * ab[:, 0] + ap[:, 1] * ab[:, 1]) / denom[genv], 0.0, 1.0)
    dx = cen[:, 0] - (a[:, 0] + t * ab[:, 0])
    dy = cen[:, 1] - (a[:, 1] + t * ab[:, 1])
    dist = np.sqrt(dx * dx + dy * dy)
    near = pair & (dist <= reach + margin + 1e-9)
    for k in np.flatnonzero(near).tolist():
        out[int(genv[k])].append(int(keys[k] % span))
    return out


def build_many(layout: ObservationLayout, envs: Sequence, inputs: Sequence) -> dict:
    """:meth:`ObservationLayout.build` of every episode at once: ``inputs[k]`` is ``(pos,
    vel, radius, group, standing, confidence, rxy, age)`` of ``envs[k]`` (its yaw, goal,
    velocity, radius, v_max and walls come from the env); returns the observations batched
    (``E`` rows per key), each row bit for bit the single build's."""
    E = len(envs)
    m, G = layout.max_humans, layout.max_groups
    cs = [(math.cos(e.yaw), math.sin(e.yaw)) for e in envs]
    rot = np.array([[[c, s], [-s, c]] for c, s in cs])  # world -> robot frame
    rot_t = rot.transpose(0, 2, 1)
    robot = np.empty((E, 9), np.float32)
    for k, e in enumerate(envs):
        r = rot[k]
        gvec = r @ (e.goal - inputs[k][6])
        vr = r @ e.velocity
        c, s = cs[k]
        robot[k] = (gvec[0], gvec[1], math.hypot(*gvec), vr[0], vr[1], c, s, e.radius, e.v_max)
    humans = np.zeros((E, m, 7), np.float32)
    hmask = np.zeros((E, m), np.int8)
    groups = np.zeros((E, G, 8), np.float32)
    gmask = np.zeros((E, G), np.int8)
    hgroup = np.full((E, m), -1, np.int64)
    hage = np.zeros((E, m), np.float32)
    counts = np.array([len(x[0]) for x in inputs], np.int64)
    if counts.sum():
        _people_rows(inputs, counts, rot_t, m, G, humans, hmask, groups, gmask, hgroup, hage)
    _clip(humans, -BIG, BIG, out=humans)
    _clip(groups, -BIG, BIG, out=groups)
    walls, wmask = _wall_rows(envs[0]._seen_walls, np.array([x[6] for x in inputs]), cs, layout)
    return {
        "robot": _clip(robot, -BIG, BIG),
        "humans": humans,
        "humans_mask": hmask,
        "groups": groups,
        "groups_mask": gmask,
        "human_group": hgroup,
        "walls": walls,
        "walls_mask": wmask,
        "humans_age": hage,
    }


def _rotated(rows: np.ndarray, counts: np.ndarray, starts: np.ndarray, rot_t) -> np.ndarray:
    """Each episode's block of the stacked ``rows`` (``float64[N, 2]``, ``counts[k]`` rows
    from ``starts[k]``) times its ``rot_t[k]``: one stacked product per row count, so that
    each episode's product has the shape of its own (``float64[n_k, 2] @ [2, 2]``)."""
    out = np.empty_like(rows)
    by_n: dict[int, list[int]] = {}
    for k, n in enumerate(counts.tolist()):
        if n:
            by_n.setdefault(n, []).append(k)
    for n, ks in by_n.items():
        idx = (starts[ks][:, None] + np.arange(n)).ravel()
        got = rows[idx].reshape(len(ks), n, 2) @ rot_t[ks]
        out[idx] = got.reshape(-1, 2)
    return out


def _people_rows(inputs, counts, rot_t, m, G, humans, hmask, groups, gmask, hgroup, hage):
    E = len(inputs)
    starts, env_of = _segments(counts)
    cat = np.concatenate
    rxy = np.array([x[6] for x in inputs], np.float64).reshape(-1, 2)
    pos = cat([np.asarray(x[0], np.float64).reshape(-1, 2) for x in inputs])
    vel = cat([np.asarray(x[1], np.float64).reshape(-1, 2) for x in inputs])
    rel = _rotated(pos - rxy[env_of], counts, starts, rot_t)
    vrel = _rotated(vel, counts, starts, rot_t)
    radius = cat([np.asarray(x[2], np.float64) for x in inputs])
    group = cat([np.asarray(x[3]).astype(np.int64, copy=False) for x in inputs])
    standing = cat([np.asarray(x[4]) for x in inputs])
    dist = np.hypot(rel[:, 0], rel[:, 1])
    # nearest first per episode (stable), the nearest m kept
    order = np.lexsort((dist, env_of))
    rank = np.arange(order.size) - starts[env_of[order]]
    keep = rank < m
    order, rank = order[keep], rank[keep]
    oe = env_of[order]
    # group labels per episode: (episode, label) keys; -1 (alone) keys too, as the single
    # build indexes every label
    lo = int(group.min())
    span = int(group.max()) - lo + 1
    key = env_of * span + (group - lo)
    keys, inv, gcount = np.unique(key, return_inverse=True, return_counts=True)
    label = keys % span + lo
    gsize = np.where(group >= 0, gcount[inv], 1)
    humans[oe, rank, 0:2] = rel[order]
    humans[oe, rank, 2:4] = vrel[order]
    humans[oe, rank, 4] = radius[order]
    humans[oe, rank, 5] = dist[order]
    humans[oe, rank, 6] = gsize[order]
    hmask[oe, rank] = 1
    if any(x[7] is not None for x in inputs):
        age = cat(
            [np.zeros(len(x[0])) if x[7] is None else np.asarray(x[7], np.float64) for x in inputs]
        )
        hage[oe, rank] = np.minimum(age[order], BIG)
    real = np.flatnonzero((label >= 0) & (gcount >= 2))
    if not real.size:
        return
    L = len(keys)
    cen, gv, ext, stand = group_rows(inv, gcount, rel, vrel, radius, standing)
    # confidences (an episode without any: all 1, which the mean of ones is exactly)
    conf_in = cat([np.ones(len(x[0])) if x[5] is None else np.asarray(x[5]) for x in inputs])
    conf = np.bincount(inv, conf_in.astype(np.float64, copy=False), L) / gcount
    genv = keys[real] // span
    gdist = np.hypot(cen[real, 0], cen[real, 1])
    gord = np.lexsort((gdist, genv))
    gstart = np.searchsorted(genv, np.arange(E))
    grank = np.arange(gord.size) - gstart[genv[gord]]
    ok = grank < G
    idx, grank = real[gord[ok]], grank[ok]
    ge = genv[gord[ok]]
    groups[ge, grank, 0:2] = cen[idx]
    groups[ge, grank, 2:4] = gv[idx]
    groups[ge, grank, 4] = gcount[idx]
    groups[ge, grank, 5] = ext[idx] + EXTENT_MARGIN
    groups[ge, grank, 6] = ~stand[idx]
    groups[ge, grank, 7] = conf[idx]
    gmask[ge, grank] = 1
    row_of_label = np.full(L, -1, np.int64)
    row_of_label[idx] = grank
    hgroup[oe, rank] = row_of_label[inv[order]]


def _wall_rows(walls, rxy: np.ndarray, cs, layout: ObservationLayout):
    """:func:`~simcrowd.nav.features.wall_features` of every robot (``rxy`` ``float64[E, 2]``,
    headings ``cs`` ``[(cos, sin)]``): ``float32[E, max_walls, 4]`` and ``int8[E, max_walls]``."""
    E, W, R = len(rxy), layout.max_walls, layout.wall_range
    rows = np.zeros((E, W, 4), np.float32)
    mask = np.zeros((E, W), np.int8)
    if not len(walls.a):
        return rows, mask
    rot_t = np.array([[[c, -s], [s, c]] for c, s in cs])  # row vectors: v @ rot_t
    ra = (walls.a[None] - rxy[:, None]) @ rot_t
    rb = (walls.b[None] - rxy[:, None]) @ rot_t
    d = rb - ra
    dd = np.maximum(np.einsum("eij,eij->ei", d, d), 1e-12)
    ad = np.einsum("eij,eij->ei", ra, d)
    t_close = _clip(-ad / dd, 0.0, 1.0)
    close = ra + t_close[..., None] * d
    dist = np.hypot(close[..., 0], close[..., 1])
    kept = dist <= R
    if not kept.any():
        return rows, mask
    order = np.where(kept, dist, np.inf).argsort(axis=1, kind="stable")[:, :W]
    k_e = np.minimum(kept.sum(axis=1), W)
    sel = np.arange(order.shape[1])[None] < k_e[:, None]
    e_i, r_i = np.nonzero(sel)
    s_i = order[e_i, r_i]
    ra, d, dd, ad = ra[e_i, s_i], d[e_i, s_i], dd[e_i, s_i], ad[e_i, s_i]
    disc = np.maximum(ad * ad - dd * (np.einsum("ij,ij->i", ra, ra) - R**2), 0.0)
    root = np.sqrt(disc)
    t0 = _clip((-ad - root) / dd, 0.0, 1.0)
    t1 = _clip((-ad + root) / dd, 0.0, 1.0)
    rows[e_i, r_i, 0:2] = ra + t0[:, None] * d
    rows[e_i, r_i, 2:4] = ra + t1[:, None] * d
    _clip(rows, -R, R, out=rows)
    mask[e_i, r_i] = 1
    return rows, mask
