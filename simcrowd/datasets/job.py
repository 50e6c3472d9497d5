"""One job of :func:`simcrowd.datasets.generate.generate`: one sequence (a parsed scenario,
its sensor and a seed) simulated, sensed and written, in whichever process runs it."""

from __future__ import annotations

from dataclasses import dataclass

from groupdet.datasets.windows import save_windows

from ..scenario import Scenario
from ..sensors.config import SensorConfig
from .dataset import windows_path, write_sequence
from .record import simulate_and_sense

__all__ = ["Job", "run_job"]


@dataclass(frozen=True)
class Job:
    """One sequence to make: a parsed (possibly randomized) scenario and sensor, a seed,
    where and what to write (``windows``: the kinds of windows files, with ``"windows"`` in
    ``formats``)."""

    scenario: Scenario
    sensor: SensorConfig
    seed: int
    sequence: str
    out: str
    formats: tuple[str, ...]
    duration: float | None
    windows: tuple[str, ...] = ()


def run_job(job: Job) -> str:
    """Make one sequence (in a worker process); returns its name.

    The windows files are written first, then the MOT and JRDB files (the labels file
    last). Without JRDB, MOT or camera windows the world is simulated but not sensed.
    """
    from ..sensors.windows import recording_samples
    from .io import world_samples

    kinds = job.windows if "windows" in job.formats else ()
    files = tuple(f for f in job.formats if f != "windows")
    if files or "camera" in kinds:
        run = simulate_and_sense(job.scenario, job.seed, job.duration, sensor=job.sensor)
        states, rec = run.states, run.recording
    else:
        from ..crowd.simulation import Simulation

        states, rec = list(Simulation(job.scenario, job.seed).frames(job.duration)), None
    for kind in kinds:
        if kind == "world":
            samples = world_samples(states, job.scenario.fps, job.sequence)
        else:
            samples = recording_samples(rec, box_source="detections", label_detections=True)
        path = windows_path(job.out, kind, job.sequence)
        path.parent.mkdir(parents=True, exist_ok=True)
        save_windows(path, samples)
    if files:
        write_sequence(rec, job.out, files)
    return job.sequence
