"""Simulated windows on the fly: the ``sim:`` data source of groupdet (no files).

groupdet finds it through the entry point ``sim`` of the group ``groupdet.data_sources``
(``pyproject.toml``; :mod:`groupdet.datasets.sources`): :func:`parse_source` parses the spec
(:mod:`.stream_spec`) into a :class:`SimSource`, whose :meth:`SimSource.samples` makes the
windows of one draw as jobs, one per scene, in worker processes or Ray tasks; each process
or task runs consecutive jobs, up to :data:`SCENES_TOGETHER`, at once (:func:`run_scenes`).

**A scene job** (:func:`run_scene`): from its scene seed alone, it draws a scenario (a
shipped one, randomised by :func:`simcrowd.datasets.randomize.randomize_scenario`, or one
of a procedural family), a view and the sensor's faults, simulates only as long as its
``per_scene`` key frames need (``warmup`` + the window's history + ``per_scene x every``
seconds), senses only the frames from the first window's start (camera view), cuts the
windows (:func:`simcrowd.sensors.windows.recording_samples` of the tracker's boxes
labelled by the true people, or :func:`simcrowd.datasets.io.world_samples` in meters)
and applies each window's faults (:mod:`simcrowd.sensors.window_faults`: in the world
view all of them; in the camera view the sensor models misses, jitter, false positives,
switches and fragmentation, and the window adds the bursts). The scenes a process runs
together are simulated in lockstep (:func:`simcrowd.crowd.batch.step_many`: the forces of
all their people in one set of array operations; events, neighbour search and contacts per
world), each bit for bit as alone, so a job's windows do not depend on which jobs share
its process; the world view keeps only the frames its export reads (every 0.4 s).

**Seeds.** A draw's scene seeds come from their own :class:`numpy.random.SeedSequence`
streams: training from ``(run seed, training set index, epoch, job)`` and validation from
the spec's data options (the same windows every epoch and every run seed). Training scene
seeds lie in ``[2**62, 2**62 + 2**61)``, validation ones in ``[2**62 + 2**61, 2**63)``:
the two never meet, and neither meets the seeds of the shipped check suites and stress
plans, all far below (``tests/simcrowd/stream`` checks every shipped file). The results of the
jobs are put in job order, so the windows do not depend on ``workers`` or ``backend``
(``tests/simcrowd/stream/test_stream_hashes.py`` pins the windows of small specs bit for bit).
"""

from __future__ import annotations

import atexit
import functools
import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from groupdet.tracks import Sample

from .stream_spec import SimOptions, parse_sim_options

__all__ = [
    "SimSource",
    "SceneJob",
    "parse_source",
    "scene_seeds",
    "run_scene",
    "TRAIN_SEEDS",
    "VAL_SEEDS",
]

#: ``[low, high)`` of the training and validation scene seeds.
TRAIN_SEEDS = (2**62, 2**62 + 2**61)
VAL_SEEDS = (2**62 + 2**61, 2**63)
_TAG = 0x51D57AE  # the stream's own entropy word: no other stream of the project uses it
_ROLE = {"train": 1, "val": 2}
#: Window history: 16 frames 2 apart at 15 fps (camera), 15 steps of 0.4 s (world).
_CAMERA_HISTORY_S, _WORLD_HISTORY_S, _WORLD_STEP_S = 30 / 15, 14 * 0.4, 0.4


def scene_seeds(
    role: str, count: int, seed: int = 0, stream: int = 0, epoch: int = 0, key: str = ""
) -> list[int]:
    """The scene seeds of one draw (see the module doc).

    Args:
        role: ``"train"`` or ``"val"``.
        count: scenes.
        seed, stream, epoch: the training run's seed, the set's index, the epoch (train).
        key: the spec's data options (val; :meth:`~.stream_spec.SimOptions.data_key`).

    Returns:
        ``count`` ints in :data:`TRAIN_SEEDS` or :data:`VAL_SEEDS`.
    """
    if role == "train":
        ss = np.random.SeedSequence([_TAG, _ROLE[role], int(seed), int(stream), int(epoch)])
        low = TRAIN_SEEDS[0]
    elif role == "val":
        ss = np.random.SeedSequence([_TAG, _ROLE[role], zlib.crc32(key.encode("utf-8"))])
        low = VAL_SEEDS[0]
    else:
        raise ValueError(f"role: expected 'train' or 'val', got {role!r}")
    words = ss.generate_state(max(count, 1), np.uint64)[:count] >> np.uint64(3)  # < 2**61
    return [low + int(w) for w in words]


@dataclass(frozen=True)
class SceneJob:
    """One scene of a draw: its index in the draw, its seed and the spec's options."""

    index: int
    seed: int
    options: SimOptions


@functools.lru_cache(maxsize=64)
def _shipped(name: str):
    from ..scenario import open_scenario

    return open_scenario(name)


def _scenario(name: str, rng: np.random.Generator, strength: float):
    if name.startswith("family:"):
        from .families import sample_family

        return sample_family(name.removeprefix("family:"), rng)
    base = _shipped(name)
    if strength <= 0:
        return base
    from .randomize import randomize_scenario

    return randomize_scenario(base, rng, strength)


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    lo, hi = bounds
    return float(lo + (hi - lo) * rng.random())


def _faults(opts: SimOptions, choice: str, rng: np.random.Generator, world: bool):
    """The window faults of one window: drawn from the ranges (``random``) or a preset's
    values; the camera view keeps only the bursts (the sensor models the rest)."""
    from ..sensors.config import PRESETS
    from ..sensors.window_faults import WindowFaults

    burst = _uniform(rng, opts.range("burst"))
    if not world:
        return WindowFaults(burst=burst)
    if choice == "random":
        gap_on = rng.random() < opts.fragment
        lo, hi = opts.range("gap")
        gap = int(rng.integers(math.ceil(lo), math.floor(hi) + 1)) if gap_on else None
        return WindowFaults(
            miss=_uniform(rng, opts.range("miss")),
            burst=burst,
            jitter=_uniform(rng, opts.range("jitter")),
            fp=_uniform(rng, opts.range("fp")),
            switch=_uniform(rng, opts.range("switch")),
            gap=gap,
            score_sigma=0.1,
        )
    det, trk = PRESETS[choice].detector, PRESETS[choice].tracker
    return WindowFaults(
        miss=det.miss_base,
        burst=burst if choice != "clean" else 0.0,
        jitter=det.center_sigma,
        fp=det.fp_rate,
        fp_length=det.fp_length,
        fp_score_max=det.fp_score_max,
        switch=trk.switch_prob,
        switch_iou=trk.switch_iou,
        gap=trk.max_gap,
        score_sigma=det.score_sigma,
    )


def _camera_sensor(scenario, opts: SimOptions, choice: str, rng: np.random.Generator):
    """The scene's sensor: the scenario's camera (with ``camera=pinhole``, a pinhole camera
    in its place: :func:`_pinhole_like`) with a preset, or faults from the ranges."""
    sensor = scenario.sensor.with_noise("clean" if choice == "random" else choice)
    if opts.camera == "pinhole":
        sensor = replace(sensor, camera=_pinhole_like(sensor.camera, scenario))
    if choice != "random":
        return sensor
    noise = sensor.noise
    gap_on = rng.random() < opts.fragment
    lo, hi = opts.range("gap")
    gap = int(rng.integers(math.ceil(lo), math.floor(hi) + 1)) if gap_on else None
    det = replace(
        noise.detector,
        miss_base=_uniform(rng, opts.range("miss")),
        center_sigma=_uniform(rng, opts.range("jitter")),
        fp_rate=_uniform(rng, opts.range("fp")),
        score_sigma=0.08,
        score_floor=0.5,
    )
    trk = replace(noise.tracker, switch_prob=_uniform(rng, opts.range("switch")), max_gap=gap)
    return replace(sensor, noise=replace(noise, name="random", detector=det, tracker=trk))


def _pinhole_like(camera, scenario):
    """A level pinhole camera (:class:`~simcrowd.sensors.config.PinholeCamera`'s defaults:
    1280 x 720 pixels, fx = fy = 900, a 70-degree view) where ``camera`` stands, at its
    height: on the robot facing its heading, or fixed at its pose facing the centre of the
    world's bounds (a scene's situation plays out around it; a pose at the centre keeps its
    yaw). Nothing is drawn, so a stream's scenes are the same with either camera."""
    from ..crowd.state import RobotPose
    from ..sensors.config import PinholeCamera

    if isinstance(camera, PinholeCamera):
        return camera
    pose = camera.pose
    if pose is not None and camera.mount == "world":
        b = scenario.bounds
        dx, dy = (b.x0 + b.x1) / 2 - pose.x, (b.y0 + b.y1) / 2 - pose.y
        if math.hypot(dx, dy) > 1.0:
            pose = RobotPose(pose.x, pose.y, math.atan2(dy, dx))
    return PinholeCamera(mount=camera.mount, pose=pose, mount_height=camera.mount_height)


@dataclass
class _Scene:
    """One scene job between its draws and its windows: what :func:`run_scene` drew before
    simulating (the scene's generator goes on drawing the sensor's and windows' faults)."""

    job: SceneJob
    rng: np.random.Generator
    scenario: object
    choice: str
    world: bool
    duration: float


def _draw_scene(job: SceneJob) -> _Scene:
    """The scenario, view and noise choice of a scene, and how long to simulate it."""
    opts = job.options
    rng = np.random.default_rng(np.random.SeedSequence([job.seed, _TAG]))
    name = opts.names[int(rng.integers(len(opts.names)))]
    scenario = _scenario(name, rng, opts.randomize)
    view = opts.view if opts.view != "both" else ("world", "camera")[int(rng.integers(2))]
    choice = opts.noise[int(rng.integers(len(opts.noise)))]
    world = view == "world"
    history = _WORLD_HISTORY_S if world else _CAMERA_HISTORY_S
    first = opts.warmup + history
    keys_s = [first + i * opts.every for i in range(opts.per_scene)]
    duration = keys_s[-1] + 1.0 / float(scenario.fps)
    return _Scene(job, rng, scenario, choice, world, duration)


def _scene_windows(scene: _Scene, states) -> list[Sample]:
    """The windows of a scene from its simulated frames ``states`` (frame 0 on)."""
    from .record import sense_frames, sequence_name

    job, rng, scenario, choice, world = (
        scene.job,
        scene.rng,
        scene.scenario,
        scene.choice,
        scene.world,
    )
    opts = job.options
    fps = float(scenario.fps)
    seq = sequence_name(scenario.name, job.seed)
    first = opts.warmup + (_WORLD_HISTORY_S if world else _CAMERA_HISTORY_S)
    if world:
        step = max(1, round(opts.every / _WORLD_STEP_S))
        samples = world_view(states, scenario.fps, seq, step)
        start_s = opts.warmup + _WORLD_HISTORY_S - 1e-6
    else:
        from ..sensors.windows import recording_samples

        sensor = _camera_sensor(scenario, opts, choice, rng)
        start = int(round(opts.warmup * fps))
        rec = sense_frames(states[start:], scenario, job.seed, sensor)
        samples = recording_samples(
            rec, "detections", True, step=max(1, int(round(opts.every * fps)))
        )
        start_s = first - 1e-6
    samples = [s for s in samples if s.window.key_frame / _frame_rate(s, fps) >= start_s]
    samples = samples[: opts.per_scene]
    from ..sensors.window_faults import apply_faults_sample

    return [apply_faults_sample(s, _faults(opts, choice, rng, world), rng) for s in samples]


def run_scene(job: SceneJob) -> list[Sample]:
    """Make one scene's windows (in whichever process runs it); see the module doc.

    Returns:
        Up to ``per_scene`` samples in key-frame order (fewer when the world is empty at
        some key frames).
    """
    from ..crowd.simulation import Simulation

    scene = _draw_scene(job)
    states = list(Simulation(scene.scenario, job.seed).frames(scene.duration))
    return _scene_windows(scene, states)


def run_scenes(jobs: Sequence[SceneJob]) -> list[list[Sample]]:
    """:func:`run_scene` of every job, their worlds simulated together
    (:func:`simcrowd.crowd.batch.step_many`: the forces of all of them in one set of array
    operations, each world bit for bit as alone), so each job's windows are the same as
    :func:`run_scene` makes of it alone."""
    from ..crowd.batch import step_many
    from ..crowd.simulation import Simulation

    scenes = [_draw_scene(job) for job in jobs]
    sims = [Simulation(sc.scenario, sc.job.seed) for sc in scenes]
    # Simulation.frames of each: frame 0, then a frame every steps_per_frame steps
    spf = [sc.scenario.steps_per_frame for sc in scenes]
    ends = [int(math.floor(sc.duration * sc.scenario.fps + 1e-9)) * k for sc, k in zip(scenes, spf)]
    # the frames each view reads: the world view's export every 0.4 s alone (it skips the
    # others), the camera view every frame (its tracker reads them all)
    keep = [_world_frames(sc.scenario.fps) if sc.world else 1 for sc in scenes]
    states = [[sim.frame_state(0)] for sim in sims]
    live = [k for k in range(len(sims)) if ends[k] > 0]
    while live:
        step_many([sims[k] for k in live])
        for k in live:
            step = sims[k].step_index
            if step % (spf[k] * keep[k]) == 0:
                states[k].append(sims[k].frame_state(step // spf[k]))
        live = [k for k in live if sims[k].step_index < ends[k]]
    return [_scene_windows(sc, st) for sc, st in zip(scenes, states)]


def _world_frames(fps: int) -> int:
    """Output frames between two rows of the ETH/UCY export (0.4 s), which alone
    :func:`world_view` reads; 1 where 0.4 s is not whole frames (the export refuses it)."""
    from .io import ETH_UCY_STEP_S

    step = ETH_UCY_STEP_S * fps
    return int(round(step)) if abs(step - round(step)) <= 1e-9 and round(step) >= 1 else 1


def _frame_rate(sample: Sample, fps: float) -> float:
    return float(sample.window.fps or fps)


def world_view(states, fps: int, sequence: str, key_every: int) -> list[Sample]:
    """:func:`simcrowd.datasets.io.world_samples` of the run (meters)."""
    from .io import world_samples

    return world_samples(states, fps, sequence, key_every=key_every)


#: Scenes a worker simulates together at most (:func:`run_scenes`).
SCENES_TOGETHER = 8


def _chunks(jobs: Sequence[SceneJob], workers: int) -> list[tuple[SceneJob, ...]]:
    """The jobs in consecutive runs of at most :data:`SCENES_TOGETHER`, at least two runs
    per worker where there are enough jobs (so that no worker waits long for the last)."""
    size = max(1, min(SCENES_TOGETHER, math.ceil(len(jobs) / (2 * max(workers, 1)))))
    return [tuple(jobs[i : i + size]) for i in range(0, len(jobs), size)]


def _run_local(jobs: Sequence[SceneJob], workers: int) -> list[list[Sample]]:
    from groupdet.workers import run_pool

    chunks = _chunks(jobs, workers)
    out: dict[int, list[list[Sample]]] = {}
    run_pool(
        run_scenes,
        chunks,
        lambda chunk, res: out.__setitem__(chunk[0].index, res),
        min(workers, max(len(chunks), 1)),
        preload=("simcrowd.datasets.stream", "simcrowd.crowd.simulation", "simcrowd.crowd.batch"),
    )
    return [part for c in chunks for part in out[c[0].index]]


def _run_ray(jobs: Sequence[SceneJob], workers: int) -> list[list[Sample]]:
    """The jobs as Ray tasks (a run of :func:`_chunks` each), at most ``workers`` at once,
    results in job order. Connects to the running Ray, else the cluster ``RAY_ADDRESS``
    names, else starts a local one of ``workers`` CPUs that lives as long as this process
    (one start for every epoch)."""
    import ray

    from .generate_ray import init_ray

    if init_ray(workers):
        atexit.register(ray.shutdown)
    task = ray.remote(num_cpus=1)(run_scenes)
    chunks = _chunks(jobs, workers)
    results: dict[int, list[list[Sample]]] = {}
    queue = list(chunks)
    pending: dict = {}
    while queue or pending:
        while queue and len(pending) < workers:
            chunk = queue.pop(0)
            pending[task.remote(chunk)] = chunk[0].index
        done, _ = ray.wait(list(pending), num_returns=1)
        for ref in done:
            results[pending.pop(ref)] = ray.get(ref)
    return [part for c in chunks for part in results[c[0].index]]


@dataclass(frozen=True)
class SimSource:
    """A parsed ``sim:`` spec: a :class:`groupdet.datasets.sources.DataSource`.

    Attributes:
        text: the spec as given.
        options: its options (:class:`~.stream_spec.SimOptions`).
    """

    text: str
    options: SimOptions

    @property
    def name(self) -> str:
        return f"sim:{','.join(self.options.names)}"

    @property
    def windows_per_epoch(self) -> int:
        return self.options.windows

    def jobs(self, role: str, seed: int = 0, stream: int = 0, epoch: int = 0) -> list[SceneJob]:
        """The scene jobs of one draw, in order."""
        o = self.options
        count = math.ceil(o.windows / o.per_scene)
        seeds = scene_seeds(role, count, seed, stream, epoch, o.data_key())
        return [SceneJob(i, s, o) for i, s in enumerate(seeds)]

    def samples(self, role: str, seed: int = 0, stream: int = 0, epoch: int = 0) -> list[Sample]:
        """The samples of one draw: new ones for every training ``(seed, stream, epoch)``,
        the same ones for every validation draw; at most ``windows``, in job order."""
        if role == "val":
            return list(_val_samples(self.options))
        return self._make(self.jobs(role, seed, stream, epoch))

    def _make(self, jobs: Sequence[SceneJob]) -> list[Sample]:
        o = self.options
        run = _run_ray if o.backend == "ray" else _run_local
        out = [s for part in run(jobs, o.workers) for s in part]
        return out[: o.windows]


@functools.lru_cache(maxsize=8)
def _val_samples(options: SimOptions) -> tuple[Sample, ...]:
    src = SimSource("", options)
    return tuple(src._make(src.jobs("val")))


def parse_source(spec: str, rest: str) -> SimSource:
    """The entry point groupdet calls for ``sim:`` specs (:mod:`.stream_spec` describes them).

    Raises:
        groupdet.errors.SpecError: a bad spec, naming the key.
    """
    return SimSource(spec, parse_sim_options(spec, rest))
