"""How far apart a scene's people stand, and test-time adaptation of that spacing.

Scenes differ in how much room their groups keep: on the bundled UCY scenes the median
distance between members of a group is about 0.97 m on zara01 and 0.75 m on zara02 and
students03 (``docs/training-data.md``). A detector, learned or hand-made, carries the spacing
of the data it was trained or tuned on. :func:`adapt_spacing` is the test-time remedy that
needs no label: every box centre of a metric scene is multiplied by one factor, box sizes
kept, so that the scene's :func:`median_spacing` (the median distance from each person to
the nearest other at the key frame) becomes a target, for example the training data's.

The statistic reads no group label, so it can be computed on the scene a detector is run
on; it is close to the members' distance in crowds where most people walk with someone (a
group member is usually the nearest person) and larger in sparse crowds of people alone.

Positions are scaled about the world origin, the same factor for every window of the scene,
so tracks stay continuous from one window to the next; every detector of the project reads
positions relative to the window (translation does not matter). Ground-truth boxes of the
samples are moved the same way, so the JRDB AP matches them as before.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from .errors import DataError
from .tracks import KeyFrameBoxes, Sample, TrackWindow

__all__ = [
    "nearest_distances",
    "co_moving_distances",
    "median_spacing",
    "scale_window",
    "scale_sample",
    "adapt_spacing",
    "SpacingAdaptation",
]


def _metric(window: TrackWindow) -> None:
    if window.units != "meters":
        raise DataError(
            f"sequence {window.sequence!r}, key frame {window.key_frame}: spacing needs windows in meters, got "
            f"{window.units!r} (read ETH/UCY scenes in world mode, e.g. ucy:zara01 or biwi:DIR:world)"
        )


def _centres(boxes: np.ndarray) -> np.ndarray:
    b = np.asarray(boxes, np.float64)
    return (b[..., :2] + b[..., 2:]) * 0.5


def _key_distances(window: TrackWindow) -> np.ndarray:
    """``float64[n, n]``, meters: key-frame centre distances, the diagonal infinite."""
    c = _centres(window.key_boxes)
    d = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])
    np.fill_diagonal(d, np.inf)
    return d


def nearest_distances(windows: Iterable[TrackWindow]) -> np.ndarray:
    """``float64[m]``, meters: for every window and every person at its key frame, the
    distance from their box centre to the nearest other person's; windows of fewer than two
    people add nothing.

    Raises:
        DataError: a window not in meters (names the sequence and key frame).
    """
    out = []
    for w in windows:
        _metric(w)
        if w.n < 2:
            continue
        out.append(_key_distances(w).min(axis=1))
    return np.concatenate(out) if out else np.zeros(0)


def _velocities(window: TrackWindow) -> np.ndarray:
    """``float64[n, 2]``, meters per second: each person's mean velocity over the window, from
    their first to their last observed frame; NaN for one observed frame or no frame rate."""
    c = _centres(window.boxes)
    present = window.present
    T = window.T
    first = np.argmax(present, axis=1)
    last = T - 1 - np.argmax(present[:, ::-1], axis=1)
    idx = np.arange(window.n)
    dt = (
        np.asarray(window.frames, np.float64)[last] - np.asarray(window.frames, np.float64)[first]
    ) / (window.fps or np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (c[idx, last] - c[idx, first]) / dt[:, None]
    v[last <= first] = np.nan
    return v


def co_moving_distances(windows: Iterable[TrackWindow], max_speed_difference: float) -> np.ndarray:
    """``float64[m]``, meters: for every window and every person at its key frame, the
    distance to the nearest other person whose mean velocity over the window differs from
    theirs by at most ``max_speed_difference`` m/s (:func:`nearest_distances` restricted to
    people who move together, a label-free stand-in for the distance between group members;
    standing people count as moving together). People without such a neighbour, or seen at
    one frame only, add nothing. On simulated crowds it follows the members' distance no
    better than :func:`nearest_distances` does (``benchmarks/spacing_statistics.py``, log
    E29), so :func:`adapt_spacing` uses the plain nearest neighbour.

    Raises:
        DataError: a window not in meters.
    """
    out = []
    for w in windows:
        _metric(w)
        if w.n < 2:
            continue
        v = _velocities(w)
        dv = np.hypot(v[:, None, 0] - v[None, :, 0], v[:, None, 1] - v[None, :, 1])
        near = np.where(dv <= max_speed_difference, _key_distances(w), np.inf).min(
            axis=1
        )  # NaN velocities compare False
        out.append(near[np.isfinite(near)])
    return np.concatenate(out) if out else np.zeros(0)


def median_spacing(windows: Iterable[TrackWindow]) -> float:
    """Meters: the median of :func:`nearest_distances` over ``windows``.

    Raises:
        DataError: no window with two people or more (nothing to measure), or a window not
            in meters.
    """
    d = nearest_distances(windows)
    if d.size == 0:
        raise DataError("spacing: no key frame with two people or more; nothing to measure")
    return float(np.median(d))


def _scaled_boxes(boxes: np.ndarray, factor: float, about: np.ndarray | None = None) -> np.ndarray:
    b = np.asarray(boxes, np.float64)
    c = _centres(b) * factor if about is None else (_centres(b) - about) * factor + about
    half = (b[..., 2:] - b[..., :2]) * 0.5
    return np.concatenate([c - half, c + half], axis=-1).astype(np.float32)


def scale_window(
    window: TrackWindow, factor: float, about: np.ndarray | None = None
) -> TrackWindow:
    """``window`` with every box centre multiplied by ``factor`` about the world origin, or
    about the point ``about`` (``float64[2]``, meters), box widths and heights unchanged;
    absent frames stay NaN.

    Raises:
        DataError: the window is not in meters.
        ValueError: ``factor`` is not a positive finite number.
    """
    _metric(window)
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"spacing factor: expected a positive finite number, got {factor!r}")
    return replace(window, boxes=_scaled_boxes(window.boxes, factor, about))


def scale_sample(sample: Sample, factor: float) -> Sample:
    """``sample`` with its window and its ground-truth boxes scaled by ``factor``
    (:func:`scale_window`)."""
    gt: KeyFrameBoxes = replace(sample.gt, boxes=_scaled_boxes(sample.gt.boxes, factor))
    return replace(sample, window=scale_window(sample.window, factor), gt=gt)


class SpacingAdaptation(NamedTuple):
    """What :func:`adapt_spacing` returns."""

    samples: list[Sample]  #: the scaled samples
    measured: float  #: meters: the input's median spacing
    target: float  #: meters: the spacing asked for
    factor: float  #: target / measured, the factor applied

    def as_dict(self) -> dict[str, float]:
        return {"measured_m": self.measured, "target_m": self.target, "factor": self.factor}


def adapt_spacing(samples: Sequence[Sample], target: float) -> SpacingAdaptation:
    """Scale every sample of a scene by one factor so that its :func:`median_spacing` becomes
    ``target`` meters (:func:`scale_sample`; the median of the scaled scene equals ``target``
    up to rounding to float32).

    Raises:
        ValueError: ``target`` is not a positive finite number of meters.
        DataError: the samples hold no key frame with two people, or are not in meters.
    """
    if not (isinstance(target, (int, float)) and np.isfinite(target) and target > 0):
        raise ValueError(f"spacing target: expected a positive number of meters, got {target!r}")
    measured = median_spacing(s.window for s in samples)
    factor = float(target) / measured
    return SpacingAdaptation(
        [scale_sample(s, factor) for s in samples], measured, float(target), factor
    )
