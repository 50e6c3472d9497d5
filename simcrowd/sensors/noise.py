"""Detector and tracker models: what a perception stack makes of the true boxes.

**Detector** (per frame, per visible person; every draw from the passed
``numpy.random.Generator``):

* *Miss.* A person is missed with probability
  ``p = miss_base + miss_occlusion * (1 - visible) + miss_truncation * (1 - in_image)
  + miss_distance * max(0, range - miss_distance_start)``, clipped to [0, 1]; always if
  ``visible < min_visible``.
* *Box noise.* The centre moves by ``N(0, center_sigma)`` times the box width / height; the
  size scales by ``exp(N(0, scale_sigma))`` and the aspect ratio by
  ``exp(N(0, aspect_sigma))`` (width and height by the square root each way).
* *Score.* ``iou(noisy, true) * (score_floor + (1 - score_floor) * visible) + N(0, score_sigma)``
  clipped to [0.01, 1]: confidence tracks localisation quality and visibility.
* *False positives.* New ghosts appear at ``fp_rate`` per frame (Poisson), each a static,
  person-sized phantom on the ground within the camera's range that lives a geometric
  number of frames (mean ``fp_length``); they are projected, jittered like people and
  scored ``Uniform(0.05, fp_score_max)``.

**Tracker** (turns detections of true people and ghosts into track ids):

* *Delayed birth.* The first ``birth_delay`` detections of a track are not reported.
* *Fragmentation.* A track unseen for more than ``max_gap`` frames dies; when its person is
  detected again a new track id starts (``max_gap=None``: never).
* *Identity switches.* Two confirmed tracks whose boxes overlap with IoU above
  ``switch_iou`` swap ids with probability ``switch_prob`` per frame.

Presets (:data:`PRESETS`): ``clean`` (the true boxes of everyone visible, scores 1, no
tracker errors), ``jrdb-like`` (roughly a modern detector and tracker on JRDB), ``harsh``.
:func:`noise_from_dict` overrides any parameter from a plain mapping (a scenario's
``sensor:`` section) and names the offending key on error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Mapping

import numpy as np

__all__ = [
    "DetectorNoise",
    "TrackerNoise",
    "NoiseConfig",
    "PRESETS",
    "preset",
    "noise_from_dict",
    "ConfigError",
    "box_iou",
    "jitter_boxes",
    "Tracker",
]


class ConfigError(ValueError):
    """A sensor configuration value is invalid; the message names the key."""


def _check(obj: Any, name: str, lo: float, hi: float, integer: bool = False) -> None:
    value = getattr(obj, name)
    ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type or not (lo <= value <= hi):
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"{name}: expected {kind} in [{lo}, {hi}], got {value!r}")


@dataclass(frozen=True)
class DetectorNoise:
    """Detector error model (see the module docstring). Fractions are unitless."""

    center_sigma: float = 0.0
    scale_sigma: float = 0.0
    aspect_sigma: float = 0.0
    miss_base: float = 0.0
    miss_occlusion: float = 0.0
    miss_truncation: float = 0.0
    miss_distance: float = 0.0  # per meter beyond miss_distance_start
    miss_distance_start: float = 10.0  # meters
    min_visible: float = 0.0
    fp_rate: float = 0.0  # new ghosts per frame
    fp_length: float = 1.0  # mean ghost lifetime, frames
    fp_score_max: float = 0.6
    score_sigma: float = 0.0
    score_floor: float = 1.0

    def __post_init__(self) -> None:
        _check(self, "center_sigma", 0, 1)
        _check(self, "scale_sigma", 0, 1)
        _check(self, "aspect_sigma", 0, 1)
        for name in ("miss_base", "miss_occlusion", "miss_truncation", "min_visible", "score_floor"):
            _check(self, name, 0, 1)
        _check(self, "miss_distance", 0, 1)
        _check(self, "miss_distance_start", 0, math.inf)
        _check(self, "fp_rate", 0, 100)
        _check(self, "fp_length", 1, math.inf)
        _check(self, "fp_score_max", 0.05, 1)
        _check(self, "score_sigma", 0, 1)


@dataclass(frozen=True)
class TrackerNoise:
    """Tracker error model (see the module docstring). ``max_gap`` and ``birth_delay`` in frames."""

    switch_prob: float = 0.0
    switch_iou: float = 0.3
    max_gap: int | None = None
    birth_delay: int = 0

    def __post_init__(self) -> None:
        _check(self, "switch_prob", 0, 1)
        _check(self, "switch_iou", 0, 1)
        if self.max_gap is not None:
            _check(self, "max_gap", 0, math.inf, integer=True)
        _check(self, "birth_delay", 0, math.inf, integer=True)


@dataclass(frozen=True)
class NoiseConfig:
    """A detector and a tracker model; ``name`` records the preset it started from."""

    name: str = "clean"
    detector: DetectorNoise = field(default_factory=DetectorNoise)
    tracker: TrackerNoise = field(default_factory=TrackerNoise)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "detector": {f.name: getattr(self.detector, f.name) for f in fields(DetectorNoise)},
            "tracker": {f.name: getattr(self.tracker, f.name) for f in fields(TrackerNoise)},
        }


PRESETS: dict[str, NoiseConfig] = {
    "clean": NoiseConfig(name="clean", detector=DetectorNoise(min_visible=0.1)),
    "jrdb-like": NoiseConfig(
        name="jrdb-like",
        detector=DetectorNoise(
            center_sigma=0.04,
            scale_sigma=0.06,
            aspect_sigma=0.05,
            miss_base=0.05,
            miss_occlusion=0.6,
            miss_truncation=0.3,
            miss_distance=0.015,
            miss_distance_start=8.0,
            min_visible=0.1,
            fp_rate=0.1,
            fp_length=6.0,
            fp_score_max=0.6,
            score_sigma=0.08,
            score_floor=0.5,
        ),
        tracker=TrackerNoise(switch_prob=0.01, switch_iou=0.3, max_gap=15, birth_delay=3),
    ),
    "harsh": NoiseConfig(
        name="harsh",
        detector=DetectorNoise(
            center_sigma=0.1,
            scale_sigma=0.15,
            aspect_sigma=0.12,
            miss_base=0.2,
            miss_occlusion=0.8,
            miss_truncation=0.5,
            miss_distance=0.03,
            miss_distance_start=5.0,
            min_visible=0.25,
            fp_rate=0.5,
            fp_length=10.0,
            fp_score_max=0.8,
            score_sigma=0.15,
            score_floor=0.3,
        ),
        tracker=TrackerNoise(switch_prob=0.05, switch_iou=0.2, max_gap=4, birth_delay=5),
    ),
}


def preset(name: str) -> NoiseConfig:
    """The named preset (``clean``, ``jrdb-like``, ``harsh``)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError(f"noise preset: expected one of {sorted(PRESETS)}, got {name!r}") from None


def _override(base: Any, values: Mapping[str, Any], where: str) -> Any:
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(values).__name__}")
    names = {f.name for f in fields(base)}
    for key in values:
        if key not in names:
            raise ConfigError(f"{where}.{key}: unknown key; expected one of {sorted(names)}")
    try:
        return replace(base, **dict(values))
    except ConfigError as exc:
        raise ConfigError(f"{where}.{exc}") from None


def noise_from_dict(values: Mapping[str, Any] | None, base: NoiseConfig | str = "clean", where: str = "noise") -> NoiseConfig:
    """A :class:`NoiseConfig` from a mapping ``{preset?, detector?: {...}, tracker?: {...}}``.

    ``preset`` (a name from :data:`PRESETS`) replaces ``base``; the ``detector`` and
    ``tracker`` mappings override single parameters. Errors name the key as
    ``<where>.detector.miss_base`` and say what was expected.
    """
    cfg = preset(base) if isinstance(base, str) else base
    if values is None:
        return cfg
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(values).__name__}")
    unknown = set(values) - {"preset", "detector", "tracker"}
    if unknown:
        raise ConfigError(f"{where}.{sorted(unknown)[0]}: unknown key; expected preset, detector or tracker")
    if "preset" in values:
        try:
            cfg = preset(values["preset"])
        except ConfigError as exc:
            raise ConfigError(f"{where}.preset: {exc}") from None
    name = cfg.name if set(values) <= {"preset"} else f"{cfg.name}+custom"
    det = _override(cfg.detector, values.get("detector", {}), f"{where}.detector")
    trk = _override(cfg.tracker, values.get("tracker", {}), f"{where}.tracker")
    return NoiseConfig(name=name, detector=det, tracker=trk)


# ----------------------------------------------------------------------------- detector


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes ``a`` and ``b`` (``float[..., 4]`` xyxy), broadcast; 0 where the union is empty."""
    ix = np.clip(np.minimum(a[..., 2], b[..., 2]) - np.maximum(a[..., 0], b[..., 0]), 0, None)
    iy = np.clip(np.minimum(a[..., 3], b[..., 3]) - np.maximum(a[..., 1], b[..., 1]), 0, None)
    inter = ix * iy
    union = (a[..., 2] - a[..., 0]) * (a[..., 3] - a[..., 1]) + (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1]) - inter
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(union > 0, inter / union, 0.0)


def jitter_boxes(boxes: np.ndarray, det: DetectorNoise, rng: np.random.Generator) -> np.ndarray:
    """Noisy copies of ``boxes`` (``float64[m, 4]`` xyxy px): centre jitter, scale and aspect noise.

    Draws ``4 * m`` normals from ``rng`` (always, so the stream does not depend on the values).
    """
    m = boxes.shape[0]
    z = rng.standard_normal((4, m))
    w = boxes[:, 2] - boxes[:, 0]
    h = boxes[:, 3] - boxes[:, 1]
    cx = (boxes[:, 0] + boxes[:, 2]) / 2 + det.center_sigma * w * z[0]
    cy = (boxes[:, 1] + boxes[:, 3]) / 2 + det.center_sigma * h * z[1]
    s = np.exp(det.scale_sigma * z[2])
    a = np.exp(0.5 * det.aspect_sigma * z[3])
    w2 = w * s * a / 2
    h2 = h * s / a / 2
    return np.stack([cx - w2, cy - h2, cx + w2, cy + h2], axis=1)


def miss_probability(visible: np.ndarray, in_image: np.ndarray, range_m: np.ndarray, det: DetectorNoise) -> np.ndarray:
    """Miss probability ``float64[m]`` per person (see the module docstring)."""
    p = (
        det.miss_base
        + det.miss_occlusion * (1 - visible)
        + det.miss_truncation * (1 - in_image)
        + det.miss_distance * np.clip(range_m - det.miss_distance_start, 0, None)
    )
    p = np.clip(p, 0.0, 1.0)
    return np.where(visible < det.min_visible, 1.0, p)


def detection_scores(noisy: np.ndarray, true: np.ndarray, visible: np.ndarray, det: DetectorNoise, rng: np.random.Generator) -> np.ndarray:
    """Confidence ``float64[m]`` in [0.01, 1] from IoU with the true box and visibility."""
    q = box_iou(noisy, true) * (det.score_floor + (1 - det.score_floor) * visible)
    return np.clip(q + det.score_sigma * rng.standard_normal(q.shape[0]), 0.01, 1.0)


# ----------------------------------------------------------------------------- tracker


class Tracker:
    """Assigns track ids to detections of known identities, with the errors of :class:`TrackerNoise`.

    Identities are dense non-negative ints (``key``): true people and false-positive ghosts.
    Call :meth:`step` once per frame in increasing frame order. Track ids start at 1.
    """

    def __init__(self, config: TrackerNoise, capacity: int = 64):
        self.config = config
        self._track = np.full(capacity, -1, np.int64)
        self._hits = np.zeros(capacity, np.int64)
        self._last = np.full(capacity, -(10**9), np.int64)
        self._next = 1

    def _grow(self, size: int) -> None:
        if size <= self._track.shape[0]:
            return
        cap = max(size, 2 * self._track.shape[0])
        extra = cap - self._track.shape[0]
        self._track = np.r_[self._track, np.full(extra, -1, np.int64)]
        self._hits = np.r_[self._hits, np.zeros(extra, np.int64)]
        self._last = np.r_[self._last, np.full(extra, -(10**9), np.int64)]

    def step(self, frame: int, keys: np.ndarray, boxes: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Track the detections of one frame.

        Args:
            frame: frame index (increasing over calls).
            keys: ``int64[m]`` distinct identities of this frame's detections.
            boxes: ``float64[m, 4]`` their (noisy) boxes, for identity switches.
            rng: random source for identity switches.

        Returns:
            ``(report bool[m], track_ids int64[m])``: which detections the tracker reports
            (confirmed tracks) and their track ids (valid where reported).
        """
        cfg = self.config
        keys = np.asarray(keys, np.int64)
        if keys.size:
            self._grow(int(keys.max()) + 1)
        gap = frame - self._last[keys] - 1
        alive = self._track[keys] >= 0
        if cfg.max_gap is not None:
            alive &= gap <= cfg.max_gap
        born = keys[~alive]
        self._track[born] = self._next + np.arange(born.size)
        self._next += born.size
        self._hits[born] = 0
        self._hits[keys] += 1
        self._last[keys] = frame
        confirmed = self._hits[keys] > cfg.birth_delay
        if cfg.switch_prob > 0 and confirmed.sum() > 1:
            idx = np.flatnonzero(confirmed)
            b = boxes[idx]
            iou = box_iou(b[:, None, :], b[None, :, :])
            ii, jj = np.nonzero(np.triu(iou > cfg.switch_iou, 1))
            if ii.size:
                draws = rng.random(ii.size) < cfg.switch_prob
                used: set[int] = set()
                for a, c in zip(ii[draws].tolist(), jj[draws].tolist()):
                    if a in used or c in used:
                        continue
                    used.update((a, c))
                    ka, kc = keys[idx[a]], keys[idx[c]]
                    self._track[[ka, kc]] = self._track[[kc, ka]]
                    self._hits[[ka, kc]] = self._hits[[kc, ka]]
        return confirmed, self._track[keys].copy()
