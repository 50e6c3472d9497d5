"""Deterministic baselines every learned group detector must beat.

All four implement :class:`groupdet.grouper.Grouper` and work on any
:class:`~groupdet.tracks.TrackWindow`: pixels (including the wrapping JRDB panorama, where
x differences are taken around the seam) or meters. Distances are measured in **body
widths** (bw): a centre distance at frame t is divided by the mean width of the two boxes
at t, and a velocity difference by the mean of the two people's mean box widths, so one
set of thresholds serves pixels and meters alike (in the ETH/UCY ``world`` mode a box is
0.6 m wide, so 1 bw = 0.6 m). Velocities are finite differences between a person's
consecutive boxes in the window, divided by the time between them (``frames / fps``
seconds; frame steps when ``fps`` is unknown), in bw per second.

========== ======================================================================= =========
name       method                                                                  clustering
========== ======================================================================= =========
giou       time-averaged OSPA(2)-GIoU track distance d (the paper's graph edges),   spectral,
           affinity ``sigmoid((threshold - d) / slope)`` - what the authors'        eigengap k
           released model effectively computes (``docs/detector.md``)
proximity  mean centre distance over the frames both are present (bw)              average
                                                                                   linkage
coherent   coherent filtering (Zhou, Tang & Wang, ECCV 2012): invariant K nearest  connected
           neighbours whose velocities correlate                                   components
threshold  mean centre distance + lambda x mean velocity difference (bw), the      connected
           strong threshold baseline of the ETH/UCY protocol (``docs/metrics.md``) components
========== ======================================================================= =========

Defaults were tuned on the bundled UCY scenes (``docs/baselines.md`` has the procedure and
the figures).

**Confidence per person** (``GroupPrediction.scores``): the key-frame box score times the
grouping confidence of :func:`person_confidence` - for a member of a group of two or more,
the mean affinity to the other members; for a person alone, one minus the largest affinity
to anyone else (the same definition as the learned detector's).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.sparse.csgraph import connected_components

from .clustering import spectral_clustering
from .distance import track_distance
from .errors import ConfigError, SpecError, did_you_mean
from .grouper import GroupPrediction, person_confidence
from .params import Interval, Options, Validated, check_keys, value_from_text
from .tracks import TrackWindow, canonical_labels

__all__ = [
    "BASELINES",
    "TUNING_GRIDS",
    "GIoUBaseline",
    "ProximityBaseline",
    "CoherentBaseline",
    "ThresholdBaseline",
    "PairStats",
    "pair_stats",
    "person_confidence",
    "make_baseline",
]


# ----------------------------------------------------------------------------- helpers
def _times(window: TrackWindow) -> np.ndarray:
    """``float64[T]``: frame times in seconds (frame steps when fps is unknown)."""
    t = window.frames.astype(np.float64)
    return t / window.fps if window.fps else t


def _dx_wrapped(dx: np.ndarray, window: TrackWindow) -> np.ndarray:
    """x differences taken the short way around a panorama (unchanged otherwise)."""
    if not window.wrap:
        return dx
    W = window.image_size[0]
    return dx - W * np.round(dx / W)


@dataclass(frozen=True, eq=False)
class PairStats:
    """Pairwise motion statistics of one window (all ``float64[n, n]``, symmetric).

    Attributes:
        co_frames: number of frames both people are present (int64).
        distance: mean centre distance over those frames, body widths; inf where none.
        velocity_difference: mean ``|v_i - v_j|`` over the frames where both velocities are
            known, body widths per second; NaN where none.
        velocity_frames: number of such frames (int64).
        centers: ``float64[n, T, 2]`` box centres (NaN where absent), window units.
        velocity: ``float64[n, T, 2]`` velocities in window units per second (NaN where
            unknown: absent, or no earlier box in the window).
        width: ``float64[n, T]`` box widths, window units (NaN where absent).
    """

    co_frames: np.ndarray
    distance: np.ndarray
    velocity_difference: np.ndarray
    velocity_frames: np.ndarray
    centers: np.ndarray
    velocity: np.ndarray
    width: np.ndarray


def pair_distance(window: TrackWindow) -> np.ndarray:
    """``float64[n, n]``: :attr:`PairStats.distance` alone (the mean centre distance over the
    frames both people are present, in body widths; inf where none, 0 on the diagonal), bit
    for bit, without the velocities :func:`pair_stats` also computes."""
    return _mean_distance(window)[0]


def _mean_distance(window: TrackWindow) -> tuple[np.ndarray, np.ndarray]:
    """``(distance float64[n, n], co_frames int[n, n])`` of :class:`PairStats`: every frame's
    centre distance of each pair in body widths (0 unless both are present), averaged over
    the frames both are present."""
    b = window.boxes.astype(np.float64)
    present = window.present.T  # [T, n]
    cx = ((b[..., 0] + b[..., 2]) / 2).T  # [T, n]
    cy = ((b[..., 1] + b[..., 3]) / 2).T
    wt = (b[..., 2] - b[..., 0]).T
    dx = _dx_wrapped(cx[:, :, None] - cx[:, None, :], window)
    dy = cy[:, :, None] - cy[:, None, :]
    scale = np.add(wt[:, :, None], wt[:, None, :])
    scale *= 0.5  # exactly the sum / 2
    with np.errstate(invalid="ignore"):
        dist = np.hypot(dx, dy, out=dy)
        dist /= scale
    both = present[:, :, None] & present[:, None, :]
    dist[~both] = 0.0
    co = both.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_dist = np.where(co > 0, dist.sum(axis=0) / np.maximum(co, 1), np.inf)
    np.fill_diagonal(mean_dist, 0.0)
    return mean_dist, co


def pair_stats(window: TrackWindow) -> PairStats:
    """Centre distances and velocity differences between every pair of people.

    Args:
        window: n people over T frames, pixels (wrap handled) or meters.

    Returns:
        :class:`PairStats`. Vectorized over pairs and frames (``[T, n, n]`` arrays).
    """
    n, T = window.n, window.T
    b = window.boxes.astype(np.float64)
    present = window.present
    c = np.stack([(b[..., 0] + b[..., 2]) / 2, (b[..., 1] + b[..., 3]) / 2], axis=-1)  # [n, T, 2]
    width = b[..., 2] - b[..., 0]  # [n, T]

    # Velocities from each box to the previous box of the same person in the window.
    t = _times(window)
    idx = np.where(present, np.arange(T), -1)
    prev = np.concatenate([np.full((n, 1), -1), np.maximum.accumulate(idx, axis=1)[:, :-1]], axis=1)
    has_v = present & (prev >= 0)
    pi = np.maximum(prev, 0)
    c_prev = np.take_along_axis(c, pi[..., None], axis=1)
    dpos = c - c_prev
    dpos[..., 0] = _dx_wrapped(dpos[..., 0], window)
    dt = t[None, :] - t[pi]
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.where(has_v[..., None], dpos / np.where(has_v, dt, 1.0)[..., None], np.nan)

    mean_dist, co = _mean_distance(window)

    vt = np.transpose(v, (1, 0, 2))  # [T, n, 2]
    vboth = has_v.T[:, :, None] & has_v.T[:, None, :]
    dv = np.where(
        vboth,
        np.hypot(vt[:, :, None, 0] - vt[:, None, :, 0], vt[:, :, None, 1] - vt[:, None, :, 1]),
        0.0,
    )
    vco = vboth.sum(axis=0)
    mean_w = np.nanmean(np.where(present, width, np.nan), axis=1) if n else np.zeros(0)
    pair_w = (mean_w[:, None] + mean_w[None, :]) / 2
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_dv = np.where(vco > 0, dv.sum(axis=0) / np.maximum(vco, 1) / pair_w, np.nan)
    np.fill_diagonal(mean_dv, 0.0)
    return PairStats(
        co_frames=co.astype(np.int64),
        distance=mean_dist,
        velocity_difference=mean_dv,
        velocity_frames=vco.astype(np.int64),
        centers=c,
        velocity=v,
        width=width,
    )


def _affinity(affinity: np.ndarray) -> np.ndarray:
    """A baseline's affinity as its predictions carry it: ``float64[n, n]`` clipped to [0, 1],
    1 on the diagonal."""
    affinity = np.clip(np.asarray(affinity, np.float64), 0.0, 1.0)
    if affinity.size:
        np.fill_diagonal(affinity, 1.0)
    return affinity


def _prediction(window: TrackWindow, labels: np.ndarray, affinity: np.ndarray) -> GroupPrediction:
    labels = canonical_labels(labels) if labels.size else labels.astype(np.int64)
    affinity = _affinity(affinity)
    scores = person_confidence(affinity, labels) * window.key_scores.astype(np.float32)
    return GroupPrediction(
        labels=labels.astype(np.int64),
        scores=scores.astype(np.float32),
        affinity=affinity.astype(np.float32),
    )


#: A finite number > 0 (``math.inf`` is outside the open interval).
_POSITIVE = [Interval(float, 0, math.inf, closed="neither")]
#: A finite number >= 0.
_NON_NEGATIVE = [Interval(float, 0, math.inf, closed="left")]


class _Base(Validated):
    """predict_many for the per-window baselines; parameters checked by ``constraints``
    (:mod:`groupdet.params`): an invalid one raises :class:`~groupdet.errors.ConfigError`
    naming the class and field."""

    name: ClassVar[str]

    def predict(self, window: TrackWindow) -> GroupPrediction:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict_many(self, windows: Iterable[TrackWindow]) -> list[GroupPrediction]:
        """Groups for many windows, one at a time (same results as :meth:`predict`)."""
        return [self.predict(w) for w in windows]


# ----------------------------------------------------------------------------- giou
@dataclass(frozen=True)
class GIoUBaseline(_Base):
    """Track distance -> logistic affinity -> spectral clustering with an eigengap k.

    Attributes:
        threshold: track distance d at which the affinity is 0.5 (unitless, in [0, 1]).
        slope: logistic scale in units of d: ``affinity = 1 / (1 + exp((d - threshold) / slope))``.
        max_k: upper bound for the eigengap's k (None: n).
    """

    threshold: float = 0.775
    slope: float = 0.01
    max_k: int | None = None
    name: ClassVar[str] = "baseline:giou"

    constraints: ClassVar = {
        "threshold": [Interval(float, 0, 1)],
        "slope": _POSITIVE,
        "max_k": [None, Interval(int, 1, None)],
    }

    def affinity(self, window: TrackWindow) -> np.ndarray:
        """``float64[n, n]`` in (0, 1): the logistic of the track distance."""
        d = track_distance(window).astype(np.float64)
        z = np.clip((d - self.threshold) / self.slope, -60.0, 60.0)
        return 1.0 / (1.0 + np.exp(z))

    def predict(self, window: TrackWindow) -> GroupPrediction:
        a = self.affinity(window)
        labels = spectral_clustering(a, k=None, max_k=self.max_k)
        return _prediction(window, labels, a)


# ----------------------------------------------------------------------------- proximity
@dataclass(frozen=True)
class ProximityBaseline(_Base):
    """Mean centre distance (body widths) -> agglomerative clustering cut at a threshold.

    The pair distance is the mean, over the frames both people are present, of the centre
    distance divided by the mean width of the two boxes (see the module docstring). It is
    clustered by ``scipy.cluster.hierarchy.linkage`` (``linkage``: ``"average"``,
    ``"single"``, ``"complete"``) and cut where the merge distance exceeds ``threshold``.

    Attributes:
        threshold: cut distance in body widths.
        linkage: the linkage method.

    ``affinity = 0.5 ** (distance / threshold)`` (0.5 at the threshold).
    """

    threshold: float = 2.0
    linkage: str = "average"
    name: ClassVar[str] = "baseline:proximity"

    constraints: ClassVar = {
        "threshold": _POSITIVE,
        "linkage": [Options("average", "single", "complete")],
    }

    def predict(self, window: TrackWindow) -> GroupPrediction:
        n = window.n
        if n <= 1:
            return _prediction(window, np.zeros(n, np.int64), np.ones((n, n)))
        d = self._distance(window)
        iu = np.triu_indices(n, 1)
        z = linkage(d[iu], method=self.linkage)
        labels = fcluster(z, t=self.threshold, criterion="distance") - 1
        return _prediction(window, labels, 0.5 ** (d / self.threshold))

    def affinity(self, window: TrackWindow) -> np.ndarray:
        """``float32[n, n]``: :meth:`predict`'s ``affinity``, bit for bit, without the
        clustering (what a blend reads; :func:`groupdet.blend.top_view_affinity`)."""
        n = window.n
        a = np.ones((n, n)) if n <= 1 else 0.5 ** (self._distance(window) / self.threshold)
        return _affinity(a).astype(np.float32)

    def _distance(self, window: TrackWindow) -> np.ndarray:
        # Pairs never present together can't be linked: a distance far above any cut.
        return np.minimum(pair_distance(window), 1e6 * self.threshold)


# ----------------------------------------------------------------------------- coherent
@dataclass(frozen=True)
class CoherentBaseline(_Base):
    """Coherent filtering (Zhou, Tang & Wang, "Coherent Filtering: Detecting Coherent
    Motions from Crowd Clutters", ECCV 2012), adapted to short tracks with gaps.

    1. In every frame, each present person's ``k`` nearest neighbours among the people
       present in that frame (centre distance, around the seam on a panorama).
    2. Invariant neighbours: j is an invariant neighbour of i if j is among i's (or i
       among j's) k nearest neighbours in at least ``persistence`` of the frames both are
       present (the paper: in all of d consecutive frames; the fraction copes with gaps).
    3. Velocity correlation: the mean, over the frames both velocities are known, of
       ``cos(v_i, v_j)``; a person slower than ``min_speed`` (bw/s) counts as standing: two
       standing people correlate 1, a standing and a walking one 0.
    4. Invariant neighbours whose correlation exceeds ``min_correlation`` and whose mean
       distance is below ``max_distance`` (bw; ``inf`` = no gate, as in the paper) are
       joined; groups are the connected components.

    Pairs without a frame in which both velocities are known are never joined (no
    evidence of coherent motion).

    Attributes:
        k: nearest neighbours per frame.
        persistence: fraction in (0, 1].
        min_correlation: the velocity correlation threshold lambda, in [-1, 1).
        min_speed: bw/s.
        max_distance: bw.

    ``affinity``: the velocity correlation mapped to [0, 1] (``(1 + c) / 2``) for invariant
    neighbours within ``max_distance``, else 0.
    """

    k: int = 1
    persistence: float = 0.6
    min_correlation: float = 0.0
    min_speed: float = 0.3
    max_distance: float = 2.25
    name: ClassVar[str] = "baseline:coherent"

    constraints: ClassVar = {
        "k": [Interval(int, 1, None)],
        "persistence": [Interval(float, 0, 1, closed="right")],
        "min_correlation": [Interval(float, -1, 1, closed="left")],
        "min_speed": _NON_NEGATIVE,
        "max_distance": [Interval(float, 0, None, closed="neither")],  # inf: no gate
    }

    def predict(self, window: TrackWindow) -> GroupPrediction:
        n = window.n
        if n <= 1:
            return _prediction(window, np.zeros(n, np.int64), np.ones((n, n)))
        st = pair_stats(window)
        present = window.present
        # 1. k nearest neighbours per frame (self and absent people excluded).
        ct = np.transpose(st.centers, (1, 0, 2))
        dx = _dx_wrapped(ct[:, :, None, 0] - ct[:, None, :, 0], window)
        dist = np.hypot(dx, ct[:, :, None, 1] - ct[:, None, :, 1])
        both = present.T[:, :, None] & present.T[:, None, :]
        eye = np.eye(n, dtype=bool)[None]
        dist = np.where(both & ~eye, dist, np.inf)
        k = min(self.k, n - 1)
        kth = np.partition(dist, k - 1, axis=2)[..., k - 1 : k]  # [T, n, 1]
        knn = (dist <= kth) & np.isfinite(dist)
        knn = knn | np.transpose(knn, (0, 2, 1))
        # 2. invariant neighbours.
        co = st.co_frames
        with np.errstate(invalid="ignore", divide="ignore"):
            frac = knn.sum(axis=0) / np.maximum(co, 1)
        invariant = (co > 0) & (frac >= self.persistence - 1e-9)
        # 3. velocity correlation.
        v = st.velocity  # [n, T, 2]
        mean_w = np.nanmean(np.where(present, st.width, np.nan), axis=1)
        speed = np.hypot(v[..., 0], v[..., 1]) / mean_w[:, None]  # bw/s, NaN where unknown
        known = np.isfinite(speed)
        moving = known & (speed >= self.min_speed)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(moving[..., None], v / np.hypot(v[..., 0], v[..., 1])[..., None], 0.0)
        ut = np.transpose(unit, (1, 0, 2))  # [T, n, 2]
        cos = ut[:, :, None, 0] * ut[:, None, :, 0] + ut[:, :, None, 1] * ut[:, None, :, 1]
        mt, kt = moving.T, known.T
        standing = kt & ~mt
        cos = np.where(standing[:, :, None] & standing[:, None, :], 1.0, cos)
        vboth = kt[:, :, None] & kt[:, None, :]
        nv = vboth.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = np.where(nv > 0, np.where(vboth, cos, 0.0).sum(axis=0) / np.maximum(nv, 1), -1.0)
        # 4. join and take components.
        near = st.distance < self.max_distance
        join = invariant & near & (nv > 0) & (corr > self.min_correlation)
        np.fill_diagonal(join, False)
        _, labels = connected_components(join, directed=False)
        affinity = np.where(invariant & near & (nv > 0), (1.0 + corr) / 2.0, 0.0)
        return _prediction(window, labels, affinity)


# ----------------------------------------------------------------------------- threshold
@dataclass(frozen=True)
class ThresholdBaseline(_Base):
    """Connected components of the pairs whose ``mean distance + velocity_weight x mean
    velocity difference`` (body widths) is below ``threshold``.

    The threshold baseline of the ETH/UCY protocol (``docs/metrics.md``: strong there): the
    mean centre distance over the frames both people are present, plus lambda (seconds)
    times the mean velocity difference over the frames both velocities are known (0 where
    none is).

    Attributes:
        threshold: body widths.
        velocity_weight: lambda, seconds (0 = distance only).

    ``affinity = 0.5 ** (cost / threshold)`` (0.5 at the threshold).
    """

    threshold: float = 2.25
    velocity_weight: float = 1.0
    name: ClassVar[str] = "baseline:threshold"

    constraints: ClassVar = {
        "threshold": _POSITIVE,
        "velocity_weight": _NON_NEGATIVE,
    }

    def cost(self, window: TrackWindow) -> np.ndarray:
        """``float64[n, n]`` pair cost in body widths (inf for pairs never present together)."""
        st = pair_stats(window)
        dv = np.nan_to_num(st.velocity_difference, nan=0.0)
        return st.distance + self.velocity_weight * dv

    def predict(self, window: TrackWindow) -> GroupPrediction:
        n = window.n
        if n <= 1:
            return _prediction(window, np.zeros(n, np.int64), np.ones((n, n)))
        c = self.cost(window)
        join = c < self.threshold
        np.fill_diagonal(join, False)
        _, labels = connected_components(join, directed=False)
        return _prediction(window, labels, 0.5 ** (c / self.threshold))


# ----------------------------------------------------------------------------- registry
BASELINES: dict[str, type] = {
    "giou": GIoUBaseline,
    "proximity": ProximityBaseline,
    "coherent": CoherentBaseline,
    "threshold": ThresholdBaseline,
}


def _steps(start: float, stop: float, step: float, digits: int) -> list[float]:
    """``start, start + step, ..., stop`` (inclusive), rounded to ``digits``."""
    return [round(start + i * step, digits) for i in range(int(round((stop - start) / step)) + 1)]


#: The parameter grid each baseline is tuned over (``docs/baselines.md``, "Tuning"): the
#: grid points are the product of the values. Used by ``benchmarks/tune_baselines.py`` and
#: ``benchmarks/sim_to_real.py``; a baseline added to :data:`BASELINES` needs an entry.
TUNING_GRIDS: dict[str, dict[str, list]] = {
    "giou": {"threshold": _steps(0.5, 0.9, 0.025, 3), "slope": [0.003, 0.01, 0.03, 0.1]},
    "proximity": {"threshold": _steps(1.0, 5.0, 0.25, 2), "linkage": ["average", "single"]},
    "threshold": {
        "threshold": _steps(1.0, 5.0, 0.25, 2),
        "velocity_weight": [0.0, 0.25, 0.5, 1.0, 1.5, 2.0],
    },
    "coherent": {
        "k": [1, 2, 3],
        "persistence": [0.6, 0.7, 0.8, 1.0],
        "min_correlation": [-0.5, 0.0, 0.5],
        "min_speed": [0.3],
        "max_distance": [1.75, 2.0, 2.25, 3.0],
    },
}


def make_baseline(name: str, params: dict[str, str] | None = None):
    """A baseline by name, with parameters given as text (``{"threshold": "1.5"}``), each
    read the way the field's constraints say (:func:`groupdet.params.value_from_text`).

    Raises:
        SpecError: unknown name or parameter (with a "did you mean" hint), or an invalid
            value (the message names the parameter and the expected values).
    """
    cls = BASELINES.get(name)
    if cls is None:
        raise SpecError(
            f"unknown baseline {name!r}; {did_you_mean(name, BASELINES, 'valid baselines:')}"
        )
    params = params or {}
    try:
        check_keys(params, [f.name for f in fields(cls)], where=cls.name)
        kwargs: dict[str, Any] = {
            k: value_from_text(v, cls.constraints[k], f"{cls.name}.{k}") for k, v in params.items()
        }
        return cls(**kwargs)
    except ConfigError as exc:
        raise SpecError(str(exc)) from None
