"""Sensor configuration records: presets, overrides, parsing from a mapping, --noise."""

from __future__ import annotations

import dataclasses
import json

import pytest

from groupdet.errors import ConfigError
from simcrowd.crowd.state import RobotPose
from simcrowd.sensors.config import PinholeCamera, noise_from_dict, preset, sensor_config_from_dict


def test_presets_are_frozen_and_get_harsher():
    clean, mid, harsh = preset("clean"), preset("jrdb-like"), preset("harsh")
    with pytest.raises(dataclasses.FrozenInstanceError):
        mid.detector.miss_base = 0.5
    for f in ("center_sigma", "miss_base", "miss_occlusion", "fp_rate"):
        assert getattr(clean.detector, f) <= getattr(mid.detector, f) < getattr(harsh.detector, f)
    assert clean.tracker.switch_prob <= mid.tracker.switch_prob < harsh.tracker.switch_prob


def test_noise_overrides_and_errors_name_the_key():
    cfg = noise_from_dict(
        {"preset": "harsh", "detector": {"miss_base": 0.0}, "tracker": {"max_gap": None}}
    )
    assert (
        cfg.detector.miss_base == 0.0 and cfg.detector.fp_rate == preset("harsh").detector.fp_rate
    )
    assert cfg.tracker.max_gap is None and cfg.name == "harsh+custom"
    with pytest.raises(ConfigError, match=r"noise\.detector\.miss_bse: unknown key"):
        noise_from_dict({"detector": {"miss_bse": 0.1}})
    with pytest.raises(
        ConfigError, match=r"noise\.detector\.miss_base: expected a number in \[0, 1\], got 2"
    ):
        noise_from_dict({"detector": {"miss_base": 2}})
    with pytest.raises(ConfigError, match=r"noise\.tracker\.birth_delay: expected an integer"):
        noise_from_dict({"tracker": {"birth_delay": 1.5}})
    with pytest.raises(
        ConfigError,
        match=r"noise\.preset: unknown noise preset 'nope'; expected one of 'clean', 'harsh', 'jrdb-like'",
    ):
        noise_from_dict({"preset": "nope"})
    with pytest.raises(ConfigError, match=r"noise\.preset: .*did you mean 'harsh'\?"):
        noise_from_dict({"preset": "harsch"})


def test_sensor_config_from_dict_validates_camera_and_visibility():
    cfg = sensor_config_from_dict(
        {
            "camera": {"type": "pinhole", "fx": 600, "pose": [1, 2, 0.5], "mount": "world"},
            "noise": "harsh",
        }
    )
    assert isinstance(cfg.camera, PinholeCamera) and cfg.camera.pose == RobotPose(1, 2, 0.5)
    assert cfg.noise.name == "harsh"
    json.dumps(cfg.to_dict())  # the manifest records it
    with pytest.raises(
        ConfigError, match=r"sensor\.camera\.type: unknown camera type 'fisheye'; expected one of"
    ):
        sensor_config_from_dict({"camera": {"type": "fisheye"}})
    with pytest.raises(ConfigError, match=r"sensor\.camera\.focal: unknown key"):
        sensor_config_from_dict({"camera": {"focal": 3}})
    with pytest.raises(
        ConfigError, match=r"sensor\.visibility\.max_range: expected a number > 0, got -1"
    ):
        sensor_config_from_dict({"visibility": {"max_range": -1}})
    with pytest.raises(ConfigError, match=r"sensor\.lidar: unknown key"):
        sensor_config_from_dict({"lidar": {}})


def test_camera_fields_are_checked_and_whole_numbers_become_floats():
    cfg = sensor_config_from_dict({"camera": {"mount_height": 2}, "visibility": {"max_range": 20}})
    assert type(cfg.camera.mount_height) is float and type(cfg.visibility.max_range) is float
    with pytest.raises(
        ConfigError, match=r"sensor\.camera\.mount_height: expected a finite number >= 0, got -1"
    ):
        sensor_config_from_dict({"camera": {"mount_height": -1}})
    with pytest.raises(ConfigError, match=r"sensor\.camera\.pose: expected \[x, y, yaw\]"):
        sensor_config_from_dict({"camera": {"pose": [1, 2]}})
    with pytest.raises(ConfigError, match=r"sensor\.camera\.homography: required"):
        sensor_config_from_dict({"camera": {"type": "overhead"}})
    with pytest.raises(ConfigError, match=r"sensor\.camera\.homography: singular"):
        sensor_config_from_dict(
            {"camera": {"type": "overhead", "homography": [[1, 0, 0], [0, 1, 0], [0, 0, 0]]}}
        )
    with pytest.raises(
        ConfigError,
        match=r"sensor\.visibility\.fully_visible: expected fully_visible > mostly_visible",
    ):
        sensor_config_from_dict({"visibility": {"mostly_visible": 0.95}})


def test_with_noise_is_a_replace_that_keeps_camera_and_overrides():
    cfg = sensor_config_from_dict(
        {
            "camera": {"mount_height": 1.3},
            "noise": {"preset": "jrdb-like", "detector": {"miss_base": 0.15}},
        }
    )
    harsh = cfg.with_noise("harsh")
    assert harsh.camera is cfg.camera and harsh.visibility is cfg.visibility
    assert harsh.noise.name == "harsh+custom" and harsh.noise.detector.miss_base == 0.15
    assert harsh.noise.detector.fp_rate == preset("harsh").detector.fp_rate
    assert harsh.noise.tracker == preset("harsh").tracker
    # the same as writing the preset into the section
    written = sensor_config_from_dict(
        {
            "camera": {"mount_height": 1.3},
            "noise": {"preset": "harsh", "detector": {"miss_base": 0.15}},
        }
    )
    assert harsh.to_dict() == written.to_dict()
    plain = sensor_config_from_dict({"noise": "jrdb-like"}).with_noise("clean")
    assert plain.noise == preset("clean") and plain.noise.name == "clean"
    assert cfg.with_noise(None) is cfg
    with pytest.raises(ConfigError, match="unknown noise preset 'nope'"):
        cfg.with_noise("nope")


def test_a_pinhole_camera_refuses_an_infinite_pitch():
    with pytest.raises(ConfigError, match="pitch.*finite number"):
        sensor_config_from_dict({"camera": {"type": "pinhole", "pitch": float("inf")}})
    cfg = sensor_config_from_dict({"camera": {"type": "pinhole", "pitch": 0.1}})
    assert cfg.camera.pitch == 0.1


@pytest.mark.parametrize(
    "camera,key",
    [
        ({"type": "pinhole", "fx": float("inf")}, "fx"),
        ({"type": "pinhole", "fy": float("inf")}, "fy"),
        ({"type": "pinhole", "near": float("inf")}, "near"),
        ({"type": "panorama", "mount_height": float("inf")}, "mount_height"),
        ({"type": "panorama", "min_range": float("inf")}, "min_range"),
    ],
)
def test_camera_lengths_refuse_infinity(camera, key):
    """A focal length, a height or a range of inf would only give NaN projections."""
    with pytest.raises(ConfigError, match=f"{key}.*finite number"):
        sensor_config_from_dict({"camera": camera})
