"""Scores for a grouping of people without boxes (ETH/UCY, the simulator): group match at
a threshold, G-MITRE, pairwise precision/recall and the adjusted Rand index.

A *grouping* is a list of groups, each a list of hashable person ids (singletons
allowed). Functions that take two groupings treat the union of their ids as the people of
the window: a person missing on one side is a singleton there. A person listed twice on
one side is an error.

:class:`GroupingScores` accumulates per-window scores from per-person labels and averages
P and R over windows, then takes F1 of the averages (the BIWI/UCY protocol).
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence
from itertools import combinations

import numpy as np

from ..errors import DataError
from ..params import Interval, check_value

__all__ = [
    "group_match",
    "gmitre",
    "pairwise_prf",
    "adjusted_rand_index",
    "f1",
    "labels_to_partition",
    "GroupingScores",
]

Grouping = Sequence[Iterable[Hashable]]


def f1(p: float, r: float) -> float:
    """Harmonic mean ``2 p r / (p + r)``; 0 when ``p + r == 0``."""
    return 0.0 if p + r == 0 else 2.0 * p * r / (p + r)


def _clean(groups: Grouping, side: str) -> list[frozenset]:
    out: list[frozenset] = []
    seen: set = set()
    for g in groups:
        members = list(g)
        s = frozenset(members)
        if len(s) != len(members) or seen & s:
            dup = next(x for x in members if x in seen or members.count(x) > 1)
            raise DataError(f"{side}: person {dup!r} appears more than once")
        seen |= s
        if s:
            out.append(s)
    return out


def _complete(
    pred: list[frozenset], gt: list[frozenset]
) -> tuple[list[frozenset], list[frozenset]]:
    """Add the people missing on one side as singletons there."""
    p_all = frozenset().union(*pred)
    g_all = frozenset().union(*gt)
    pred = pred + [frozenset([x]) for x in g_all - p_all]
    gt = gt + [frozenset([x]) for x in p_all - g_all]
    return pred, gt


def group_match(pred: Grouping, gt: Grouping, threshold: float) -> tuple[float, float]:
    """Group detection precision and recall at ``threshold`` (Setti et al. 2015, "F-formation
    detection: individuating free-standing conversational groups in images", PLoS ONE).

    Singletons are dropped on both sides. A GT group G is found if some predicted group D
    has ``|G & D| / max(|G|, |D|) >= threshold``; each G counts once. ``P = found / #pred``,
    ``R = found / #GT``. Edge cases: no groups on either side: ``(1, 1)``; no predicted
    groups: ``(1, 0)``; no GT groups: ``(0, 1)``.

    Args:
        pred, gt: groupings (lists of groups of person ids).
        threshold: T in (0, 1]; the usual values are 2/3 and 1 (exact match).
    """
    check_value(threshold, [Interval(float, 0, 1, closed="right")], "threshold")
    p = [s for s in _clean(pred, "pred") if len(s) >= 2]
    g = [s for s in _clean(gt, "gt") if len(s) >= 2]
    if not p and not g:
        return 1.0, 1.0
    if not p:
        return 1.0, 0.0
    if not g:
        return 0.0, 1.0
    eps = 1e-9
    found = sum(1 for G in g if any(len(G & D) >= threshold * max(len(G), len(D)) - eps for D in p))
    return found / len(p), found / len(g)


def _mitre_recall(truth: list[frozenset], pred_of: dict) -> float:
    num = 0
    den = 0
    for s in truth:
        num += len(s) - len({pred_of[x] for x in s})
        den += len(s) - 1
    return num / den


def gmitre(pred: Grouping, gt: Grouping) -> tuple[float, float]:
    """G-MITRE precision and recall (Solera, Calderara, Cucchiara 2016, "Socially Constrained
    Structural Learning for Groups Detection in Crowd", TPAMI).

    Each side is first augmented: a singleton ``{x}`` becomes ``{x, x'}``, and each member
    ``x`` of a larger group gets a fake singleton ``{x'}``. Then MITRE recall is
    ``sum_S (|S| - |p(S)|) / sum_S (|S| - 1)`` over GT clusters S, where ``p(S)`` is the set
    of **distinct** predicted clusters the members of S fall into; precision swaps the
    roles. Truth ``[[1, 2, 3]]``, prediction ``[[1, 3], [2]]`` gives recall 0.5. No people
    at all: ``(1, 1)``.
    """
    p, g = _complete(_clean(pred, "pred"), _clean(gt, "gt"))
    if not g:
        return 1.0, 1.0

    def augment(groups: list[frozenset]) -> list[frozenset]:
        out = []
        for s in groups:
            if len(s) == 1:
                (x,) = s
                out.append(frozenset([(0, x), (1, x)]))
            else:
                out.append(frozenset((0, x) for x in s))
                out.extend(frozenset([(1, x)]) for x in s)
        return out

    pa = augment(p)
    ga = augment(g)
    pred_of = {x: i for i, s in enumerate(pa) for x in s}
    gt_of = {x: i for i, s in enumerate(ga) for x in s}
    return _mitre_recall(pa, gt_of), _mitre_recall(ga, pred_of)


def _pairs(groups: list[frozenset]) -> set[frozenset]:
    return {frozenset(pair) for s in groups for pair in combinations(s, 2)}


def pairwise_prf(pred: Grouping, gt: Grouping) -> tuple[float, float]:
    """Precision and recall over same-group pairs of people.

    ``P = |pairs(pred) & pairs(gt)| / |pairs(pred)|``, ``R = ... / |pairs(gt)|``. Edge cases,
    as for :func:`group_match`: no pairs on either side (everyone alone, correctly):
    ``(1, 1)``; no predicted pairs: ``(1, 0)``; no GT pairs: ``(0, 1)``.
    """
    pp = _pairs(_clean(pred, "pred"))
    gp = _pairs(_clean(gt, "gt"))
    if not pp and not gp:
        return 1.0, 1.0
    if not pp:
        return 1.0, 0.0
    if not gp:
        return 0.0, 1.0
    both = len(pp & gp)
    return both / len(pp), both / len(gp)


def adjusted_rand_index(
    pred_labels: Sequence[int] | np.ndarray, gt_labels: Sequence[int] | np.ndarray
) -> float:
    """Adjusted Rand index (Hubert & Arabie 1985) of two labelings ``int[n]`` of the same n
    people, from the contingency table. Labels are arbitrary ints (-1 is a label like any
    other; see :func:`labels_to_partition`). Identical partitions give 1.0, also for
    ``n <= 1`` and the degenerate all-singletons / one-cluster cases (as scikit-learn)."""
    a = np.asarray(pred_labels).reshape(-1)
    b = np.asarray(gt_labels).reshape(-1)
    if a.shape != b.shape:
        raise DataError(f"labels: expected equal lengths, got {a.shape[0]} and {b.shape[0]}")
    n = a.shape[0]
    if n <= 1:
        return 1.0
    _, ai = np.unique(a, return_inverse=True)
    _, bi = np.unique(b, return_inverse=True)
    table = np.zeros((ai.max() + 1, bi.max() + 1), np.int64)
    np.add.at(table, (ai.reshape(-1), bi.reshape(-1)), 1)
    # Pair counts (Python ints: exact).
    sum_cells = int((table * (table - 1)).sum()) // 2
    rows = table.sum(axis=1)
    cols = table.sum(axis=0)
    sum_rows = int((rows * (rows - 1)).sum()) // 2
    sum_cols = int((cols * (cols - 1)).sum()) // 2
    total = n * (n - 1) // 2
    tp = sum_cells
    fp = sum_rows - sum_cells
    fn = sum_cols - sum_cells
    tn = total - tp - fp - fn
    if fp == 0 and fn == 0:
        return 1.0
    return float(2.0 * (tp * tn - fn * fp) / ((tp + fn) * (fn + tn) + (tp + fp) * (fp + tn)))


def labels_to_partition(labels: Sequence[int] | np.ndarray) -> np.ndarray:
    """Per-person labels ``int[n]`` with -1 meaning "alone" -> ``int64[n]`` labels where every
    -1 has become a fresh label of its own (for :func:`adjusted_rand_index`)."""
    lab = np.asarray(labels, np.int64).reshape(-1).copy()
    alone = lab < 0
    lab[alone] = lab.max(initial=-1) + 1 + np.arange(int(alone.sum()))
    return lab


def _label_groups(labels: np.ndarray) -> list[list[int]]:
    groups: dict[int, list[int]] = {}
    for i, lab in enumerate(labels.tolist()):
        groups.setdefault(lab, []).append(i)
    return list(groups.values())


_PR_KEYS = ("gm_23", "gm_1", "gmitre", "pairwise")


class GroupingScores:
    """Accumulates grouping scores over windows and averages them (BIWI/UCY protocol).

    Per window: group match P/R at T = 2/3 and T = 1, G-MITRE P/R, pairwise P/R and ARI.
    :meth:`summary` averages P and R over windows and takes F1 of the averages; ARI is
    averaged over windows.

    Example::

        scores = GroupingScores()
        for window, pred in zip(windows, predictions):
            scores.add(pred.labels, window.groups)
        scores.summary()                           # all windows
        scores.summary(labelled_groups_only=True)  # windows whose GT has a group of >= 2
    """

    def __init__(self) -> None:
        self._rows: dict[str, list[tuple[float, float]]] = {k: [] for k in _PR_KEYS}
        self._ari: list[float] = []
        self._has_group: list[bool] = []

    def __len__(self) -> int:
        return len(self._ari)

    def add(
        self, pred_labels: Sequence[int] | np.ndarray, gt_labels: Sequence[int] | np.ndarray
    ) -> None:
        """Score one window.

        Args:
            pred_labels: ``int[n]`` predicted group label per person.
            gt_labels: ``int[n]`` GT group label per person of the same window, in the same
                order; -1 means alone (a singleton). -1 in ``pred_labels`` also means alone.
        """
        pred = labels_to_partition(pred_labels)
        gt = labels_to_partition(gt_labels)
        if pred.shape != gt.shape:
            raise DataError(
                f"labels: expected equal lengths, got {pred.shape[0]} predicted and {gt.shape[0]} GT"
            )
        pg = _label_groups(pred)
        gg = _label_groups(gt)
        self._rows["gm_23"].append(group_match(pg, gg, 2.0 / 3.0))
        self._rows["gm_1"].append(group_match(pg, gg, 1.0))
        self._rows["gmitre"].append(gmitre(pg, gg))
        self._rows["pairwise"].append(pairwise_prf(pg, gg))
        self._ari.append(adjusted_rand_index(pred, gt))
        self._has_group.append(any(len(g) >= 2 for g in gg))

    def summary(self, labelled_groups_only: bool = False) -> dict:
        """The averaged scores.

        Args:
            labelled_groups_only: score only the windows whose GT has a group of size >= 2
                (in windows without one, "everyone alone" scores P = R = 1).

        Returns:
            ``{"group_match": {"2/3": {"precision", "recall", "f1"}, "1": {...}},
            "gmitre": {...}, "pairwise": {...}, "ari": float, "windows": int}``. With no
            window to score, every value is None and ``windows`` is 0.
        """
        sel = [i for i, h in enumerate(self._has_group) if h or not labelled_groups_only]

        def prf(key: str) -> dict[str, float | None]:
            if not sel:
                return {"precision": None, "recall": None, "f1": None}
            p = float(np.mean([self._rows[key][i][0] for i in sel]))
            r = float(np.mean([self._rows[key][i][1] for i in sel]))
            return {"precision": p, "recall": r, "f1": f1(p, r)}

        return {
            "group_match": {"2/3": prf("gm_23"), "1": prf("gm_1")},
            "gmitre": prf("gmitre"),
            "pairwise": prf("pairwise"),
            "ari": float(np.mean([self._ari[i] for i in sel])) if sel else None,
            "windows": len(sel),
        }
