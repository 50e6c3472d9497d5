"""Simulate, then sense: the one library function generate, demo and render call."""

from __future__ import annotations

import numpy as np
import pytest

from simcrowd.crowd.simulation import simulate
from simcrowd.datasets.record import sense_frames, sequence_name, simulate_and_sense
from simcrowd.errors import ScenarioError
from simcrowd.scenario import open_scenario, parse_scenario
from simcrowd.sensors import sense, sensor_rng


def test_simulate_and_sense_is_simulate_then_sense_with_the_seed():
    sc = open_scenario("campus")
    run = simulate_and_sense(sc, seed=3, duration=2.0, noise="harsh")
    assert (
        run.seed == 3
        and len(run.states) == 31
        and run.recording.sequence == f"{sc.name}_0003" == sequence_name(sc.name, 3)
    )
    states = list(simulate(sc, seed=3, duration=2.0))
    np.testing.assert_array_equal(run.states[-1].position, states[-1].position)
    want = sense(states, sc.sensor.with_noise("harsh"), sensor_rng(3), fps=15.0)
    assert run.recording.config.noise.name == "harsh" and run.recording.fps == 15.0
    for name in ("frame", "track_id", "boxes", "score", "person_id"):
        np.testing.assert_array_equal(
            getattr(run.recording.detections, name), getattr(want.detections, name)
        )
    # Another noise draws differently; the default seed is the scenario's.
    other = simulate_and_sense(sc, seed=3, duration=2.0)
    assert other.recording.config.noise.name == sc.sensor.noise.name == "jrdb-like"
    assert not np.array_equal(other.recording.detections.score, run.recording.detections.score)
    assert simulate_and_sense(sc, duration=0.5).seed == sc.seed


def test_a_sensor_that_cannot_see_the_run_is_a_scenario_error():
    text = """name: t
duration: 2
world: {bounds: [0, 0, 10, 10]}
robot: {path: [[1, 1], [9, 9]]}
sensor: {camera: {mount: world}}
"""
    sc = parse_scenario(text, "t.yaml")
    with pytest.raises(
        ScenarioError, match=r"^t\.yaml: sensor: PanoramaCamera: mount='world' needs a pose"
    ):
        simulate_and_sense(sc, duration=0.5)
    states = list(simulate(sc, duration=0.5))
    with pytest.raises(ScenarioError):
        sense_frames(states, sc, 0)
