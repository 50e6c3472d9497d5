"""A ground-plane people tracker for perceived observations: a constant-velocity Kalman
filter per person, global nearest-neighbour association and track management in seconds.

State per track ``[x, y, vx, vy]`` (world frame, m and m/s). Prediction over ``dt`` s with
the white-acceleration model (acceleration noise :attr:`TrackerSettings.accel_sigma`
m/s^2); a measurement is a position with its own ``2 x 2`` covariance (m^2: the range is
less sure than the bearing, see :mod:`simcrowd.nav.perception`). Each step:

1. every track is predicted to the current time;
2. detections and tracks are paired by the Hungarian assignment on the squared Mahalanobis
   distance of the innovation, pairs beyond :attr:`TrackerSettings.gate` left unpaired;
3. paired tracks are updated; an unpaired detection starts a new, tentative track
   (velocity 0 with :attr:`TrackerSettings.init_speed_sigma` m/s of uncertainty);
4. of two tracks nearer than :attr:`TrackerSettings.merge_distance`, the one with fewer
   detections is dropped (one person seen twice); a tentative track missed once is dropped; a track is *confirmed* once it has been seen
   at least twice over at least :attr:`TrackerSettings.birth_delay` s; a confirmed track
   unseen for more than :attr:`TrackerSettings.max_coast` s is dropped, until then it is
   reported at its predicted position with its *age* (s since its last detection).

Everything is numpy; one :class:`PeopleTracker` per episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["TrackerSettings", "PeopleTracker"]


@dataclass(frozen=True)
class TrackerSettings:
    """The tracker's parameters.

    Attributes:
        birth_delay: s; a track is reported once seen over at least this long (and at
            least twice). 0.25 s is one step of the environment's default 4 steps/s.
        max_coast: s a confirmed track is kept, predicted, without a detection.
        accel_sigma: m/s^2, the white-acceleration process noise.
        init_speed_sigma: m/s, the velocity uncertainty of a new track (per axis).
        gate: the squared Mahalanobis distance beyond which a detection and a track are not
            paired (9.21: the 99 % point of chi-square with 2 degrees of freedom).
        max_jump: m; a detection farther than this from a track's prediction is never paired
            with it, whatever the covariances say.
        merge_distance: m; two tracks nearer than this (closer than two bodies can stand)
            are one person: the one with fewer detections is dropped.
    """

    birth_delay: float = 0.25
    max_coast: float = 1.0
    accel_sigma: float = 1.0
    init_speed_sigma: float = 1.0
    gate: float = 9.21
    max_jump: float = 1.5
    merge_distance: float = 0.3


class PeopleTracker:
    """Constant-velocity Kalman tracks of people on the ground (see the module doc).

    Attributes (one row per live track):
        x: ``float64[n, 4]`` ``[x, y, vx, vy]``, m and m/s, world frame. P: ``float64[n, 4, 4]``.
        ids: ``int64[n]`` track ids (>= 1, in order of birth). hits: ``int64[n]`` detections.
        first_seen, last_seen: ``float64[n]`` s, time of the first and the last detection.
        person: ``int64[n]`` the identity behind the track's last detection (the sensor
            model's person id, -1 a false positive): for evaluation, never for tracking.
    """

    def __init__(self, settings: TrackerSettings | None = None):
        self.settings = settings or TrackerSettings()
        self._fq: tuple | None = None
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros((0, 4))
        self.P = np.zeros((0, 4, 4))
        self.ids = np.zeros(0, np.int64)
        self.hits = np.zeros(0, np.int64)
        self.first_seen = np.zeros(0)
        self.last_seen = np.zeros(0)
        self.person = np.zeros(0, np.int64)
        self.time = 0.0
        self._next_id = 1

    def __len__(self) -> int:
        return len(self.ids)

    # -------------------------------------------------------------- filter steps
    def _predict(self, dt: float) -> None:
        if not len(self) or dt <= 0:
            return
        F, Q = self._motion(dt)
        self.x = self.x @ F.T
        self.P = F @ self.P @ F.T + Q

    def _motion(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The constant-velocity transition ``F`` and process noise ``Q`` (``float64[4, 4]``)
        over ``dt`` s; the last ones kept (the env steps at one ``dt``)."""
        key = (dt, self.settings.accel_sigma)
        if self._fq is None or self._fq[0] != key:
            F = np.eye(4)
            F[0, 2] = F[1, 3] = dt
            q = self.settings.accel_sigma**2
            g = np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]]) * q
            Q = np.zeros((4, 4))
            Q[np.ix_([0, 2], [0, 2])] = g
            Q[np.ix_([1, 3], [1, 3])] = g
            F.setflags(write=False)
            Q.setflags(write=False)
            self._fq = (key, F, Q)
        return self._fq[1], self._fq[2]

    def step(
        self, time: float, z: np.ndarray, R: np.ndarray, person: np.ndarray | None = None
    ) -> np.ndarray:
        """Advance to ``time`` (s) and take this frame's detections.

        Args:
            time: s, not before the last step's. z: ``float[k, 2]`` measured positions (m,
                world). R: ``float[k, 2, 2]`` their covariances (m^2). person: ``int[k]``
                the identities behind them (evaluation only), or None.

        Returns:
            ``int64[k]``: the row (in the tracker's arrays after the step) of the track each
            detection went to.
        """
        s = self.settings
        z = np.asarray(z, np.float64).reshape(-1, 2)
        R = np.asarray(R, np.float64).reshape(-1, 2, 2)
        k = len(z)
        person = np.full(k, -1, np.int64) if person is None else np.asarray(person, np.int64)
        self._predict(time - self.time)
        self.time = float(time)
        n = len(self)
        det_track = np.full(k, -1, np.int64)
        if n and k:
            S = self.P[:, None, :2, :2] + R[None]  # [n, k, 2, 2]
            innov = z[None] - self.x[:, None, :2]
            d2 = np.einsum("nki,nkij,nkj->nk", innov, np.linalg.inv(S), innov)
            far = (d2 > s.gate) | (np.hypot(innov[..., 0], innov[..., 1]) > s.max_jump)
            cost = np.where(far, 1e6, d2)
            rows, cols = linear_sum_assignment(cost)
            ok = ~far[rows, cols]
            rows, cols = rows[ok], cols[ok]
            if rows.size:
                P = self.P[rows]
                Sm = S[rows, cols]
                K = P[:, :, :2] @ np.linalg.inv(Sm)  # [m, 4, 2]
                self.x[rows] += np.einsum("mij,mj->mi", K, innov[rows, cols])
                KH = np.zeros((rows.size, 4, 4))
                KH[:, :, :2] = K
                self.P[rows] = (np.eye(4) - KH) @ P
                self.P[rows] = 0.5 * (self.P[rows] + self.P[rows].transpose(0, 2, 1))
                self.hits[rows] += 1
                self.last_seen[rows] = time
                self.person[rows] = person[cols]
                det_track[cols] = rows
        # tracks to drop: tentative ones missed now, confirmed ones unseen too long
        seen = self.last_seen == time
        keep = np.where(self.confirmed(), time - self.last_seen <= s.max_coast + 1e-9, seen)
        new = np.flatnonzero(det_track < 0)
        remap = np.full(n, -1, np.int64)
        remap[keep] = np.arange(int(keep.sum()))
        det_track[det_track >= 0] = remap[det_track[det_track >= 0]]
        self._take(keep)
        keep = self._unmerged()
        if not keep.all():
            remap = np.full(len(keep), -1, np.int64)
            remap[keep] = np.arange(int(keep.sum()))
            det_track[det_track >= 0] = remap[det_track[det_track >= 0]]
            self._take(keep)
        if new.size:
            m = new.size
            x0 = np.zeros((m, 4))
            x0[:, :2] = z[new]
            P0 = np.zeros((m, 4, 4))
            P0[:, :2, :2] = R[new]
            P0[:, 2, 2] = P0[:, 3, 3] = s.init_speed_sigma**2
            det_track[new] = len(self) + np.arange(m)
            self.x = np.concatenate([self.x, x0])
            self.P = np.concatenate([self.P, P0])
            self.ids = np.concatenate([self.ids, self._next_id + np.arange(m)])
            self._next_id += m
            self.hits = np.concatenate([self.hits, np.ones(m, np.int64)])
            self.first_seen = np.concatenate([self.first_seen, np.full(m, time)])
            self.last_seen = np.concatenate([self.last_seen, np.full(m, time)])
            self.person = np.concatenate([self.person, person[new]])
        return det_track

    def _unmerged(self) -> np.ndarray:
        """``bool[n]``: tracks to keep when duplicates (nearer than ``merge_distance``) go:
        of each such pair, the one with more detections (the older at a tie) stays."""
        n = len(self)
        keep = np.ones(n, bool)
        if n < 2:
            return keep
        d = np.hypot(*(self.x[:, None, :2] - self.x[None, :, :2]).transpose(2, 0, 1))
        i, j = np.nonzero(np.triu(d < self.settings.merge_distance, 1))
        for a, b in zip(i.tolist(), j.tolist()):
            if keep[a] and keep[b]:
                worse = b if (self.hits[a], -a) >= (self.hits[b], -b) else a
                keep[worse] = False
        return keep

    def _take(self, keep: np.ndarray) -> None:
        for name in ("x", "P", "ids", "hits", "first_seen", "last_seen", "person"):
            setattr(self, name, getattr(self, name)[keep])

    # -------------------------------------------------------------- reading
    def confirmed(self) -> np.ndarray:
        """``bool[n]``: tracks seen at least twice over at least ``birth_delay`` s."""
        span = self.last_seen - self.first_seen
        return (self.hits >= 2) & (span >= self.settings.birth_delay - 1e-9)

    def age(self) -> np.ndarray:
        """``float64[n]`` s since each track's last detection (0: seen now)."""
        return self.time - self.last_seen
