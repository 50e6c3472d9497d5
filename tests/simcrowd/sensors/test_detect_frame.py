"""``detect_frame``, the robot's one-frame sensor, against the sequence sensor ``sense``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from simcrowd.nav.env import GroupNavEnv, load_nav_scenario
from simcrowd.sensors.config import PRESETS, TrackerNoise
from simcrowd.sensors.pipeline import detect_frame, sense


def _frames(scenario: str, steps: int = 25):
    env = GroupNavEnv(scenario=scenario, observation="perceived", grouper="baseline:proximity")
    env.reset(seed=3)
    env.action_space.seed(3)
    out = []
    for _ in range(steps):
        env.step(env.action_space.sample())
        out.append(env._frames[-1])
    return out


@pytest.mark.parametrize("preset", ["clean", "jrdb-like", "harsh"])
def test_detect_frame_is_sense_of_one_frame(preset):
    frames = _frames("plaza")
    noise = PRESETS[preset]
    noise = replace(noise, detector=replace(noise.detector, fp_rate=0.0), tracker=TrackerNoise())
    sensor = replace(load_nav_scenario("plaza").sensor, noise=noise)
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    seen = 0
    for f in frames:
        det = sense([f], sensor, a, sequence="nav", fps=4.0).detections
        boxes, score, person = detect_frame(f, sensor, b)
        np.testing.assert_array_equal(boxes, det.boxes)
        np.testing.assert_array_equal(score, det.score)
        np.testing.assert_array_equal(person, det.person_id)
        seen += len(person)
    assert seen > 3 * len(frames)  # people were seen, some missed (jrdb-like, harsh)
    assert a.random() == b.random()  # the same draws


def test_detect_frame_refuses_what_it_does_not_model():
    frames = _frames("plaza", steps=1)
    sensor = load_nav_scenario("plaza").sensor
    fp = replace(sensor.noise, tracker=TrackerNoise())
    fp = replace(fp, detector=replace(fp.detector, fp_rate=0.5))
    with pytest.raises(ValueError, match="false positives"):
        detect_frame(frames[0], replace(sensor, noise=fp), np.random.default_rng(0))
    sw = replace(sensor.noise, tracker=TrackerNoise(switch_prob=0.1))
    sw = replace(sw, detector=replace(sw.detector, fp_rate=0.0))
    with pytest.raises(ValueError, match="tracker"):
        detect_frame(frames[0], replace(sensor, noise=sw), np.random.default_rng(0))
