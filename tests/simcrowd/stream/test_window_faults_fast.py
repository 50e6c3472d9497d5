"""The switches and the fragmentation of :mod:`simcrowd.sensors.window_faults` (all frames
and all people at once) against their frame-by-frame and person-by-person definitions: the
same arrays bit for bit and the same generator state after, on random crowded windows."""

from __future__ import annotations

import numpy as np
import pytest

from simcrowd.sensors.window_faults import WindowFaults, _fragment, _iou, _switch


def switch_by_frame(boxes, present, scores, f, rng) -> None:
    """Frame by frame: the pairs present at t, their overlaps and one draw each, then the
    swaps of the pairs that overlap and drew a switch."""
    n, T = present.shape
    if n < 2 or f.switch <= 0:
        return
    i, j = np.triu_indices(n, 1)
    for t in range(T - 1):
        both = present[i, t] & present[j, t]
        pi, pj = i[both], j[both]
        if pi.size == 0:
            continue
        near = _iou(boxes[pi, t], boxes[pj, t]) > f.switch_iou
        hit = rng.random(pi.size) < f.switch
        for a, b in zip(pi[near & hit].tolist(), pj[near & hit].tolist()):
            for arr in (boxes, present, scores):
                arr[[a, b], : t + 1] = arr[[b, a], : t + 1]


def fragment_by_person(present, frames, gap) -> None:
    for p in range(present.shape[0]):
        seen = np.flatnonzero(present[p])
        if seen.size < 2:
            continue
        steps = np.diff(frames[seen]) - 1
        long = np.flatnonzero(steps > gap)
        if long.size:
            present[p, : seen[long[-1] + 1]] = False


def crowd(rng, n, T):
    """Boxes of ``n`` people in a small area (many overlaps), some absent."""
    c = rng.uniform(0, 3, (n, 1, 2)) + np.cumsum(rng.normal(0, 0.1, (n, T, 2)), axis=1)
    boxes = np.concatenate([c - 0.3, c + 0.3], axis=-1)
    present = rng.random((n, T)) < rng.uniform(0.3, 1.0)
    boxes = np.where(present[..., None], boxes, 0.0)
    return boxes, present, rng.random((n, T))


@pytest.mark.parametrize("seed", range(30))
def test_switches_of_all_frames_at_once_equal_frame_by_frame(seed):
    rng = np.random.default_rng(seed)
    n, T = int(rng.integers(0, 25)), int(rng.integers(1, 17))
    boxes, present, scores = crowd(rng, n, T)
    f = WindowFaults(switch=float(rng.choice([0.0, 0.05, 0.5, 1.0])), switch_iou=0.1)
    got = [boxes.copy(), present.copy(), scores.copy()]
    want = [boxes.copy(), present.copy(), scores.copy()]
    r1, r2 = np.random.default_rng(seed + 1000), np.random.default_rng(seed + 1000)
    _switch(*got, f, r1)
    switch_by_frame(*want, f, r2)
    for g, w in zip(got, want):
        assert g.tobytes() == w.tobytes()
    assert r1.random() == r2.random()


@pytest.mark.parametrize("seed", range(30))
def test_fragmentation_of_all_people_at_once_equals_person_by_person(seed):
    rng = np.random.default_rng(seed)
    n, T = int(rng.integers(0, 25)), int(rng.integers(1, 17))
    present = rng.random((n, T)) < rng.uniform(0.2, 1.0)
    frames = np.cumsum(rng.integers(1, 4, T))
    gap = int(rng.integers(0, 5))
    got, want = present.copy(), present.copy()
    _fragment(got, frames, gap)
    fragment_by_person(want, frames, gap)
    assert got.tobytes() == want.tobytes()
