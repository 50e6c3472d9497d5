"""Sensors: cameras, visibility, detector and tracker noise, track windows.

The data flow: world states (:class:`~simcrowd.state.FrameState`) -> a camera
(:mod:`.cameras`) -> visibility (:mod:`.visibility`) -> detector and tracker models
(:mod:`.noise`), run together by :func:`sense` into a :class:`Recording`; from there
:func:`recording_samples` gives detector windows in-process and :mod:`simcrowd.dataset`
writes JRDB-Act and MOTChallenge files. See ``docs/sensors.md``.
"""

from .cameras import OverheadCamera, PanoramaCamera, PinholeCamera, Projection
from .noise import PRESETS, ConfigError, DetectorNoise, NoiseConfig, TrackerNoise, noise_from_dict, preset
from .pipeline import DetectionBoxes, GroundTruthBoxes, Recording, SensorConfig, sense, sensor_config_from_dict, sensor_rng
from .visibility import OCCLUSION_TAGS, VisibilityConfig, visibility
from .windows import recording_samples

__all__ = [
    "PanoramaCamera",
    "PinholeCamera",
    "OverheadCamera",
    "Projection",
    "VisibilityConfig",
    "visibility",
    "OCCLUSION_TAGS",
    "DetectorNoise",
    "TrackerNoise",
    "NoiseConfig",
    "PRESETS",
    "preset",
    "noise_from_dict",
    "ConfigError",
    "SensorConfig",
    "sensor_config_from_dict",
    "sensor_rng",
    "sense",
    "Recording",
    "GroundTruthBoxes",
    "DetectionBoxes",
    "recording_samples",
]
