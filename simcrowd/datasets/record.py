"""Simulate, then sense: a scenario and a seed in, the world's frames and a
:class:`~simcrowd.sensors.records.Recording` out.

The one place that joins the world (:mod:`simcrowd.crowd.simulation`) and the sensor
(:mod:`simcrowd.sensors`); ``simcrowd generate``, ``simcrowd demo`` and ``simcrowd render
--camera`` all call it. The seed drives the world (``Simulation(scenario, seed)``) and,
through :func:`~simcrowd.sensors.pipeline.sensor_rng`, the sensor noise (its draw order
is documented at :func:`~simcrowd.sensors.pipeline.sense`), so a recording depends on
nothing but the scenario, the seed, the duration and the sensor configuration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..crowd.state import FrameState
from ..errors import ScenarioError
from ..scenario import Scenario
from ..sensors.config import SensorConfig
from ..sensors.pipeline import sense, sensor_rng
from ..sensors.records import Recording

__all__ = ["SensedRun", "sequence_name", "sense_frames", "simulate_and_sense"]


@dataclass(frozen=True, eq=False)
class SensedRun:
    """A simulated and sensed sequence.

    Attributes:
        seed: the seed of the world and of the sensor noise.
        states: the world's output frames (``scenario.fps`` per second, frame 0 first).
        recording: what the sensor made of them (named :func:`sequence_name`).
    """

    seed: int
    states: list[FrameState]
    recording: Recording


def sequence_name(scenario_name: str, seed: int) -> str:
    """``"<scenario>_<seed, 4 digits>"``, e.g. ``campus-walkway_0003``."""
    return f"{scenario_name}_{int(seed):04d}"


def sense_frames(
    states: Sequence[FrameState], scenario: Scenario, seed: int, sensor: SensorConfig | None = None
) -> Recording:
    """Sense the world frames ``states`` of a run of ``scenario`` with ``seed``.

    Args:
        states: frames in increasing order (every frame: the tracker's ids and gaps
            depend on the history).
        scenario: gives the sequence name and the frame rate.
        seed: the sensor noise's seed (:func:`~simcrowd.sensors.pipeline.sensor_rng`).
        sensor: the sensor configuration (default ``scenario.sensor``).

    Raises:
        ScenarioError: the sensor cannot see this run (a camera mounted on a robot the
            scenario does not have, ...), naming the scenario file.
    """
    sensor = scenario.sensor if sensor is None else sensor
    try:
        return sense(
            states,
            sensor,
            sensor_rng(seed),
            sequence=sequence_name(scenario.name, seed),
            fps=float(scenario.fps),
        )
    except ValueError as exc:
        raise ScenarioError(scenario.path, None, "sensor", str(exc)) from None


def simulate_and_sense(
    scenario: Scenario,
    seed: int | None = None,
    duration: float | None = None,
    noise: str | None = None,
    sensor: SensorConfig | None = None,
    progress: bool = False,
) -> SensedRun:
    """Simulate ``scenario`` and sense the run.

    Args:
        scenario: a validated scenario.
        seed: the world's and the sensor's seed (default: the scenario's).
        duration: seconds to simulate (default: the scenario's).
        noise: a noise preset in place of the sensor's own (``--noise``; its
            single-parameter overrides still apply), or None.
        sensor: the sensor configuration (default ``scenario.sensor``), e.g. one parsed
            once and handed to many workers.
        progress: show the simulator's progress bar.

    Raises:
        groupdet.errors.ConfigError: ``noise`` is not a preset name.
        ScenarioError: see :func:`sense_frames`.
    """
    from ..crowd.simulation import Simulation

    sensor = (scenario.sensor if sensor is None else sensor).with_noise(noise)
    sim = Simulation(scenario, seed)
    states = list(sim.frames(duration, progress))
    return SensedRun(
        seed=sim.seed, states=states, recording=sense_frames(states, scenario, sim.seed, sensor)
    )
