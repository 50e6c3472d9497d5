"""Sensors: cameras, visibility, detector and tracker noise, track windows.

The data flow: world states (:class:`~simcrowd.crowd.state.FrameState`) -> a camera
(:mod:`.cameras`) -> visibility (:mod:`.visibility`) -> detector and tracker models
(:mod:`.noise`), run together by :func:`sense` (:mod:`.pipeline`) into a
:class:`Recording` (:mod:`.records`); from there :func:`recording_samples` gives detector
windows in-process and :mod:`simcrowd.datasets.dataset` writes JRDB-Act and MOTChallenge files.
Every setting is a record of :mod:`.config`, the bottom of the package (a scenario holds
a parsed :class:`SensorConfig`). See ``docs/sensors.md``.
"""

from .config import (
    PRESETS,
    DetectorNoise,
    NoiseConfig,
    OverheadCamera,
    PanoramaCamera,
    PinholeCamera,
    SensorConfig,
    TrackerNoise,
    VisibilityConfig,
    noise_from_dict,
    preset,
    sensor_config_from_dict,
)

# The models are imported when first asked for, so that loading a scenario (which holds a
# parsed SensorConfig) loads only the configuration records.
_LAZY = {
    "Projection": "cameras",
    "camera_pose": "cameras",
    "project": "cameras",
    "project_rows": "cameras",
    "project_state": "cameras",
    "to_image": "cameras",
    "OCCLUSION_TAGS": "visibility",
    "visibility": "visibility",
    "sense": "pipeline",
    "sensor_rng": "pipeline",
    "Recording": "records",
    "GroundTruthBoxes": "records",
    "DetectionBoxes": "records",
    "recording_samples": "windows",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "PanoramaCamera",
    "PinholeCamera",
    "OverheadCamera",
    "Projection",
    "camera_pose",
    "project",
    "project_rows",
    "project_state",
    "to_image",
    "VisibilityConfig",
    "visibility",
    "OCCLUSION_TAGS",
    "DetectorNoise",
    "TrackerNoise",
    "NoiseConfig",
    "PRESETS",
    "preset",
    "noise_from_dict",
    "SensorConfig",
    "sensor_config_from_dict",
    "sensor_rng",
    "sense",
    "Recording",
    "GroundTruthBoxes",
    "DetectionBoxes",
    "recording_samples",
]
