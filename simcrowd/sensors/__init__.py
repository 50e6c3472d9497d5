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


def __getattr__(name: str):
    # The window builder needs groupdet (and scipy); import it only when asked for, so that
    # loading a scenario (which validates its sensor section) stays light.
    if name == "recording_samples":
        from .windows import recording_samples

        return recording_samples
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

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
