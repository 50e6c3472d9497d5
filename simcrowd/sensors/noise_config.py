"""Noise configuration records: the detector and tracker error models, their presets and
their parsing from a scenario's ``sensor.noise`` (a preset name or ``{preset: NAME,
detector: {...}, tracker: {...}}``).

Part of the sensor configuration (:mod:`simcrowd.sensors.config`, which re-exports every
name here); what the models do with the fields: :mod:`simcrowd.sensors.noise`. Fractions
are unitless, rates per frame unless a field says otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

from groupdet.errors import ConfigError, did_you_mean
from groupdet.params import Interval, Validated, check_keys

__all__ = [
    "DetectorNoise",
    "TrackerNoise",
    "NoiseConfig",
    "PRESETS",
    "preset",
    "noise_from_dict",
]

_FRACTION = [Interval(float, 0, 1)]


@dataclass(frozen=True)
class DetectorNoise(Validated):
    """Detector error model (see :mod:`simcrowd.sensors.noise`). Fractions are unitless."""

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

    constraints: ClassVar = {
        "center_sigma": _FRACTION,
        "scale_sigma": _FRACTION,
        "aspect_sigma": _FRACTION,
        "miss_base": _FRACTION,
        "miss_occlusion": _FRACTION,
        "miss_truncation": _FRACTION,
        "min_visible": _FRACTION,
        "score_floor": _FRACTION,
        "miss_distance": _FRACTION,
        "miss_distance_start": [Interval(float, 0, math.inf)],
        "fp_rate": [Interval(float, 0, 100)],
        "fp_length": [Interval(float, 1, math.inf)],
        "fp_score_max": [Interval(float, 0.05, 1)],
        "score_sigma": _FRACTION,
    }


@dataclass(frozen=True)
class TrackerNoise(Validated):
    """Tracker error model (see :mod:`simcrowd.sensors.noise`). ``max_gap`` and
    ``birth_delay`` in frames (``max_gap=None``: tracks never fragment)."""

    switch_prob: float = 0.0
    switch_iou: float = 0.3
    max_gap: int | None = None
    birth_delay: int = 0

    constraints: ClassVar = {
        "switch_prob": _FRACTION,
        "switch_iou": _FRACTION,
        "max_gap": [Interval(int, 0, math.inf), None],
        "birth_delay": [Interval(int, 0, math.inf)],
    }


@dataclass(frozen=True)
class NoiseConfig:
    """A detector and a tracker model.

    Attributes:
        name: the preset it started from, ``"<preset>+custom"`` when a ``detector`` or
            ``tracker`` mapping overrode parameters.
        detector, tracker: the models.
        overrides: ``(("detector" | "tracker", field, value), ...)``: the single
            parameters set over the preset, kept so that :meth:`with_preset` can apply
            them over another preset (not part of the comparison or of :meth:`to_dict`).
    """

    name: str = "clean"
    detector: DetectorNoise = field(default_factory=DetectorNoise)
    tracker: TrackerNoise = field(default_factory=TrackerNoise)
    overrides: tuple[tuple[str, str, Any], ...] = field(default=(), compare=False, repr=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "detector": {f.name: getattr(self.detector, f.name) for f in fields(DetectorNoise)},
            "tracker": {f.name: getattr(self.tracker, f.name) for f in fields(TrackerNoise)},
        }

    def with_preset(self, name: str) -> NoiseConfig:
        """The preset ``name`` with this configuration's single-parameter overrides on top
        (the command line's ``--noise PRESET``).

        Raises:
            ConfigError: ``name`` is not a preset.
        """
        base = preset(name)
        det = {k: v for part, k, v in self.overrides if part == "detector"}
        trk = {k: v for part, k, v in self.overrides if part == "tracker"}
        custom = self.name.endswith("+custom")
        return replace(
            self,
            name=f"{base.name}+custom" if custom else base.name,
            detector=replace(base.detector, **det),
            tracker=replace(base.tracker, **trk),
        )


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
    """The named preset (``clean``, ``jrdb-like``, ``harsh``).

    Raises:
        ConfigError: at key ``preset``, with a "did you mean" hint.
    """
    if isinstance(name, str) and name in PRESETS:
        return PRESETS[name]
    raise ConfigError("preset", f"unknown noise preset {name!r}; {did_you_mean(name, PRESETS)}")


def _override(base: Any, values: Any, where: str) -> Any:
    if not isinstance(values, Mapping):
        raise ConfigError(where, f"expected a mapping, got {type(values).__name__}")
    check_keys(values, [f.name for f in fields(base)], where)
    try:
        return replace(base, **dict(values))
    except ConfigError as exc:
        # The records name themselves ("DetectorNoise.miss_base"); in a file the key path counts.
        key = exc.key.split(".", 1)[1] if exc.key.startswith(type(base).__name__ + ".") else exc.key
        raise ConfigError(key, exc.message, exc.unknown_key).within(where) from None


def noise_from_dict(
    values: Mapping[str, Any] | None, base: NoiseConfig | str = "clean", where: str = "noise"
) -> NoiseConfig:
    """A :class:`NoiseConfig` from a mapping ``{preset?, detector?: {...}, tracker?: {...}}``.

    ``preset`` (a name from :data:`PRESETS`) replaces ``base``; the ``detector`` and
    ``tracker`` mappings override single parameters (recorded in ``overrides``). Errors
    name the key as ``<where>.detector.miss_base`` and say what was expected.
    """
    cfg = preset(base) if isinstance(base, str) else base
    if values is None:
        return cfg
    if not isinstance(values, Mapping):
        raise ConfigError(
            where,
            f"expected a preset name or a mapping {{preset, detector, tracker}}, got {type(values).__name__}",
        )
    check_keys(values, ("preset", "detector", "tracker"), where)
    if "preset" in values:
        try:
            cfg = preset(values["preset"])
        except ConfigError as exc:
            raise ConfigError(f"{where}.preset", exc.message) from None
    name = cfg.name if set(values) <= {"preset"} else f"{cfg.name}+custom"
    det_values = values.get("detector", {})
    trk_values = values.get("tracker", {})
    det = _override(cfg.detector, det_values, f"{where}.detector")
    trk = _override(cfg.tracker, trk_values, f"{where}.tracker")
    overrides = tuple(("detector", k, v) for k, v in det_values.items()) + tuple(
        ("tracker", k, v) for k, v in trk_values.items()
    )
    return NoiseConfig(name=name, detector=det, tracker=trk, overrides=overrides)
