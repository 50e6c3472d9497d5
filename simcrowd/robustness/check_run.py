"""Running scenario checks: simulate and sense a check's situation once, cut its windows,
predict every grouper's groups and judge the criterion (:func:`run_check`,
:func:`run_suite`; the suite format: :mod:`simcrowd.robustness.checks`, which re-exports
both)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .check_records import _MARGIN, Check, CheckResult, CheckSuite, Drop, People

__all__ = ["run_check", "run_suite"]


@dataclass(frozen=True, eq=False)
class _Situation:
    """A simulated and sensed check: its windows with person ids and ground truth."""

    samples: list  # groupdet Samples, in key-frame order, inside the time range
    persons: list  # int64[n] the person behind each window row (-1: nobody)
    truth: list  # int64[n] ground-truth group at the key frame (-1 alone or nobody)
    times: list  # key-frame time, s
    roles: dict  # person id -> set of role strings ("source:NAME", "formation:NAME")
    states: list  # the world's frames
    fps: float


_CACHE: dict[tuple, _Situation] = {}


def _roles(check: Check, states) -> dict[int, set[str]]:
    sc = check.scenario
    roles: dict[int, set[str]] = {}
    first = 0
    for f in sc.formations:
        for pid in range(first, first + f.size):
            roles.setdefault(pid, set()).add(f"formation:{f.name}")
        first += f.size
    seen: set[int] = set()
    for s in states:
        for pid, (x, y) in zip(s.ids.tolist(), s.position.tolist()):
            if pid in seen:
                continue
            seen.add(pid)
            if pid < first:
                continue
            for src in sc.sources:
                a = src.area
                if a.x0 - _MARGIN <= x <= a.x1 + _MARGIN and a.y0 - _MARGIN <= y <= a.y1 + _MARGIN:
                    roles.setdefault(pid, set()).add(f"source:{src.name}")
                    break
    return roles


def _situation(check: Check) -> _Situation:
    """Simulate, sense and cut the windows of ``check`` (cached per check: every model of a
    run sees the same windows)."""
    key = (id(check), check.name, check.seed)
    if key in _CACHE:
        return _CACHE[key]
    from ..datasets.record import simulate_and_sense
    from ..sensors.windows import recording_samples

    run = simulate_and_sense(check.scenario, check.seed, check.duration, noise=check.noise)
    rec = run.recording
    roles = _roles(check, run.states)
    if check.drop is not None and check.drop.fraction > 0:
        rec = _drop_boxes(rec, check.drop, roles, check.seed)
    samples = recording_samples(rec, check.boxes)
    gt_group = {
        (f, q): g
        for f, q, g in zip(rec.gt.frame.tolist(), rec.gt.person_id.tolist(), rec.gt.group.tolist())
    }
    det_person = {
        (f, t): q
        for f, t, q in zip(
            rec.detections.frame.tolist(),
            rec.detections.track_id.tolist(),
            rec.detections.person_id.tolist(),
        )
    }
    fps = float(rec.fps)
    kept, persons, truth, times = [], [], [], []
    for s in samples:
        w = s.window
        t = w.key_frame / fps
        if not (check.window_from - 1e-9 <= t <= check.window_to + 1e-9) or w.n == 0:
            continue
        ids = w.person_ids.tolist()
        pid = ids if check.boxes == "gt" else [det_person.get((w.key_frame, i), -1) for i in ids]
        kept.append(s)
        persons.append(np.asarray(pid, np.int64))
        truth.append(
            np.asarray(
                [gt_group.get((w.key_frame, q), -1) if q >= 0 else -1 for q in pid], np.int64
            )
        )
        times.append(t)
    sit = _Situation(kept, persons, truth, times, roles, run.states, fps)
    _CACHE.clear()  # one situation at a time: checks are run one after another
    _CACHE[key] = sit
    return sit


def _drop_boxes(rec, drop: Drop, roles: dict[int, set[str]], seed: int):
    """``rec`` without a ``drop.fraction`` share of the selected people's boxes (ground truth
    and detections of the same person at the same frame go together)."""
    from dataclasses import fields, replace

    gt = rec.gt
    rng = np.random.default_rng(
        [int(seed), 0x0D50]
    )  # a stream of its own, apart from the world's and the sensor's
    who = np.array(
        [
            _selected(drop.people, q, g, roles)
            for q, g in zip(gt.person_id.tolist(), gt.group.tolist())
        ],
        bool,
    )
    gone = who & (rng.random(len(gt)) < drop.fraction)
    lost = set(zip(gt.frame[gone].tolist(), gt.person_id[gone].tolist()))
    keep_gt = ~gone

    def subset(table, keep):
        return replace(table, **{f.name: getattr(table, f.name)[keep] for f in fields(table)})

    det = rec.detections
    keep_det = (
        np.array(
            [(f, q) not in lost for f, q in zip(det.frame.tolist(), det.person_id.tolist())], bool
        )
        if len(det)
        else np.ones(0, bool)
    )
    return replace(rec, gt=subset(gt, keep_gt), detections=subset(det, keep_det))


def _selected(who: People, person: int, group: int, roles: dict[int, set[str]]) -> bool:
    if person < 0:
        return False
    if who.role == "all":
        return True
    if who.role == "grouped":
        return group >= 0
    if who.role == "alone":
        return group < 0
    return f"{who.role}:{who.name}" in roles.get(person, ())


def _mask(who: People, persons: np.ndarray, truth: np.ndarray, roles) -> np.ndarray:
    return np.array(
        [_selected(who, q, g, roles) for q, g in zip(persons.tolist(), truth.tolist())], bool
    )


def _units(persons: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """A ground-truth unit per row: the group, or the person alone (negative, unique)."""
    return np.where(truth >= 0, truth, -2 - np.maximum(persons, 0) * 2 - (persons < 0))


def _predict(grouper, samples) -> list[np.ndarray]:
    windows = [s.window for s in samples]
    many = getattr(grouper, "predict_many", None)
    preds = many(windows) if callable(many) else [grouper.predict(w) for w in windows]
    out = []
    for w, pr in zip(windows, preds):
        labels = np.asarray(pr.labels)
        if labels.shape != (w.n,):
            raise ValueError(
                f"{getattr(grouper, 'name', grouper)}: predicted {labels.shape} labels for a window of {w.n} people"
            )
        out.append(labels)
    return out


def run_check(check: Check, grouper) -> CheckResult:
    """Run one check for one grouper.

    Args:
        check: a check of a suite (:func:`load_suite`).
        grouper: any :class:`groupdet.grouper.Grouper` (``predict(window)``; ``predict_many``
            is used when present), e.g. ``groupdet.registry.load_grouper("pretrained")``.

    Returns:
        :class:`CheckResult`; the simulation of the last check run is kept, so running the
        same check for several groupers one after another simulates it once.
    """
    sit = _situation(check)
    labels = _predict(grouper, sit.samples)
    crit = check.criterion
    if crit.kind == "together":
        value, judged, msg = _together(sit, labels, crit.people)
        passed = judged > 0 and value >= crit.threshold
    elif crit.kind == "apart":
        value, judged, msg = _apart(sit, labels, crit.between)
        passed = judged > 0 and value >= crit.threshold
    else:
        value, judged, msg = _relabel(sit, labels, crit.people)
        passed = judged > 0 and value <= crit.threshold
    return CheckResult(
        bool(passed),
        float(value),
        float(crit.threshold),
        msg,
        check.name,
        str(getattr(grouper, "name", type(grouper).__name__)),
        crit.describe(),
        judged,
    )


def run_suite(suite: CheckSuite | Sequence[Check], groupers: dict[str, Any]) -> list[CheckResult]:
    """Every check for every grouper (``{model name: grouper}``), check by check (each
    simulated once); results in check order, then model order, named by the dict's keys."""
    checks = suite.checks if isinstance(suite, CheckSuite) else tuple(suite)
    out = []
    for c in checks:
        for name, g in groupers.items():
            r = run_check(c, g)
            out.append(
                CheckResult(
                    r.passed, r.value, r.threshold, r.message, r.check, name, r.criterion, r.windows
                )
            )
    return out


def _together(sit: _Situation, labels, who: People) -> tuple[float, int, str]:
    judged = good = 0
    for q, g, lab in zip(sit.persons, sit.truth, labels):
        sel = _mask(who, q, g, sit.roles) & (g >= 0)
        groups = [k for k in np.unique(g[sel]) if (g[sel] == k).sum() >= 2]
        if not groups:
            continue
        judged += 1
        good += all(len(np.unique(lab[sel & (g == k)])) == 1 for k in groups)
    if not judged:
        return math.nan, 0, f"no window shows two or more of {who} in a group"
    return good / judged, judged, f"together in {good} of {judged} windows"


def _apart(sit: _Situation, labels, between) -> tuple[float, int, str]:
    judged = good = 0
    a_who, b_who = between
    for q, g, lab in zip(sit.persons, sit.truth, labels):
        a, b = _mask(a_who, q, g, sit.roles), _mask(b_who, q, g, sit.roles)
        unit = _units(q, g)
        pairs = a[:, None] & b[None, :] & (unit[:, None] != unit[None, :])
        if not pairs.any():
            continue
        judged += 1
        good += not (pairs & (lab[:, None] == lab[None, :])).any()
    if not judged:
        return math.nan, 0, f"no window shows {a_who} and {b_who} together"
    return good / judged, judged, f"apart in {good} of {judged} windows"


def _relabel(sit: _Situation, labels, who: People) -> tuple[float, int, str]:
    # the first leave event in the world's frames: a selected person's group turns to -1
    prev: dict[int, int] = {}
    event = None
    for s in sit.states:
        now = dict(zip(s.ids.tolist(), s.group.tolist()))
        for pid, g in now.items():
            g0 = prev.get(pid, -1)
            if g0 >= 0 and g < 0 and _selected(who, pid, g0, sit.roles):
                mates = {q for q, h in prev.items() if h == g0 and q != pid}
                event = (pid, s.time, mates)
                break
        if event is not None:
            break
        prev = now
    if event is None:
        return math.nan, 0, f"no one of {who} leaves a group within the run"
    pid, t0, mates = event
    verdicts = []  # (time, apart) of the judged windows after the leave
    for q, lab, t in zip(sit.persons, labels, sit.times):
        if t < t0 - 1e-9:
            continue
        rows = q.tolist()
        if pid not in rows:
            continue
        i = rows.index(pid)
        others = [j for j, r in enumerate(rows) if r in mates]
        if not others:
            continue
        verdicts.append((t, all(lab[j] != lab[i] for j in others)))
    if not verdicts:
        return (
            math.nan,
            0,
            f"no window after the leave (t = {t0:.1f} s) shows person {pid} with an old mate",
        )
    settle = None
    for t, apart in reversed(verdicts):
        if not apart:
            break
        settle = t
    if settle is None:
        return (
            math.inf,
            len(verdicts),
            f"person {pid} leaves at {t0:.1f} s and is still predicted with an old mate at {verdicts[-1][0]:.1f} s",
        )
    return (
        settle - t0,
        len(verdicts),
        f"person {pid} leaves at {t0:.1f} s, predicted apart from {settle:.1f} s on",
    )
