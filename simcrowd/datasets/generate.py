"""Dataset generation at scale: scenarios x seeds -> simulate, sense, write (JRDB-Act, MOT,
windows files).

One *job* is one sequence: a scenario file and a seed. The seed drives the world
(``simulate(scenario, seed)``) and, through :func:`~simcrowd.sensors.pipeline.sensor_rng`, the
sensor noise, so a sequence depends on nothing but its job: the output is byte-identical
whatever the number of workers or the order jobs finish in. Each file is written through a
temporary file and a rename, the JRDB label file last, so a sequence whose files all exist
is complete and a rerun skips it (resume).

The output folder holds ``manifest.json`` (the generator version, each scenario's path,
name and SHA-256, the sensor and noise settings, the seeds and the sequence names) and the
files of :func:`simcrowd.datasets.dataset.write_sequence`. A rerun into a folder made with other
settings is refused rather than mixing two datasets.

``formats`` are those of :data:`simcrowd.datasets.dataset.FORMATS` (default :data:`FORMATS`: the
JRDB JSON files of the key frames and the columns file of every frame, about 3.5 MB per
120 s campus sequence; ``jrdb`` writes the JSON of every frame instead, about 29 MB, and
``mot`` adds 7 MB of MOTChallenge rows) and may add ``"windows"``: each sequence's cut windows as one ``.npz``
(:mod:`groupdet.datasets.windows`), of the kinds ``windows`` names
(:data:`simcrowd.datasets.dataset.WINDOWS_KINDS`): ``world`` windows are made from the world alone
(no sensing when no other output needs it), ``camera`` windows from the sensed tracks.

With ``randomize`` (a strength in [0, 1]) every job runs a variation of its scenario
(:func:`simcrowd.datasets.randomize.randomize_scenario`, drawn in the main process from
:func:`simcrowd.datasets.randomize.randomize_rng` of the job's seed and scenario name, so a job still
depends on nothing but its scenario, seed and settings); the manifest records each
sequence's drawn values under ``randomize``.

A scenario's ``sensor:`` section (parsed with the scenario, ``Scenario.sensor``)
configures the camera, visibility and noise; ``noise`` (the command line's ``--noise``)
replaces its preset (:meth:`simcrowd.sensors.config.SensorConfig.with_noise`). Each
scenario is read and parsed once; the jobs carry the parsed scenario and sensor
configuration to the workers, which simulate and sense
(:func:`simcrowd.datasets.record.simulate_and_sense`) and write.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from groupdet.datasets.windows import save_windows
from groupdet.environment import software
from groupdet.errors import ConfigError
from groupdet.fileio import atomic_write_text

from .. import __version__
from ..errors import GenerateError, ScenarioError, SimcrowdError
from ..scenario import Scenario, open_scenario
from ..sensors.config import SensorConfig
from .dataset import FORMATS as FILE_FORMATS
from .dataset import check_formats, sequence_files, windows_path, write_sequence
from .record import sequence_name, simulate_and_sense

__all__ = [
    "ScenarioSource",
    "Job",
    "parse_seeds",
    "load_source",
    "run_job",
    "generate",
]

FORMATS = ("jrdb-keyframes", "columns")
"""The default formats: the JRDB-Act JSON files of the key frames, and the columns file of
every frame that ``groupdet`` reads the windows from (``--formats jrdb`` for the JSON of
every frame, ``jrdb,columns`` for both)."""
ALL_FORMATS = (*FILE_FORMATS, "windows")
"""Every format ``--formats`` accepts."""
WINDOWS_CHOICES = {"world": ("world",), "camera": ("camera",), "both": ("world", "camera")}
"""``--windows`` values and the kinds of windows files each writes."""


#: The most sequences one ``--seeds`` may name: 10^5 sequences of 120 s take weeks on one
#: machine, and a range of 10^11 (a typo) used to fill 24 GB with its job list before any
#: message; a larger request belongs to several runs.
MAX_SEEDS = 100_000


def parse_seeds(text: str, limit: int = MAX_SEEDS) -> list[int]:
    """``"0-3,7,10-11"`` -> ``[0, 1, 2, 3, 7, 10, 11]`` (sorted, unique, non-negative).

    Raises:
        GenerateError: a malformed part, a range ending before it starts, or more than
            ``limit`` seeds in all (counted before any list is built).
    """
    ranges: list[tuple[int, int]] = []
    total = 0
    for part in str(text).split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if m is None:
            raise GenerateError(
                f"--seeds: expected non-negative ints and ranges like 0-99,120; got {part!r} in {text!r}"
            )
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise GenerateError(f"--seeds: range {part!r} ends before it starts")
        total += hi - lo + 1
        if total > limit:
            raise GenerateError(
                f"--seeds {text}: names more than {limit:,} sequences; generate at most {limit:,} "
                "per run (split the range over several runs)"
            )
        ranges.append((lo, hi))
    return sorted({s for lo, hi in ranges for s in range(lo, hi + 1)})


@dataclass(frozen=True)
class ScenarioSource:
    """A scenario file ready for jobs: the parsed scenario, its hash and sensor settings.

    Attributes:
        path: the file as given.
        name: the scenario's ``name``.
        sha256: hex digest of the file's bytes.
        scenario: the parsed scenario.
        sensor: the sensor configuration (scenario ``sensor:``, ``noise`` in place of its preset).
        fps: the scenario's output frame rate.
    """

    path: str
    name: str
    sha256: str
    scenario: Scenario
    sensor: SensorConfig
    fps: float


def load_source(path: str | Path, noise: str | None = None) -> ScenarioSource:
    """Read and validate a scenario file (or a shipped scenario by name, ``campus``) and
    its ``sensor:`` section, once.

    Raises:
        :class:`simcrowd.errors.ScenarioNotFoundError`, :class:`simcrowd.errors.ScenarioError` (naming the file, the
        line and the key path, the ``sensor:`` section's included), :class:`GenerateError`
        (``noise`` is not a preset name).
    """
    scenario = open_scenario(path)
    path = Path(scenario.path)
    try:
        sensor = scenario.sensor.with_noise(noise)
    except ConfigError as exc:
        raise GenerateError(f"--noise: {exc.message}") from None
    sha = hashlib.sha256(path.read_bytes()).hexdigest()
    return ScenarioSource(
        path=str(path),
        name=scenario.name,
        sha256=sha,
        scenario=scenario,
        sensor=sensor,
        fps=float(scenario.fps),
    )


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


def _done(job: Job) -> bool:
    return all(p.is_file() for p in sequence_files(job.out, job.sequence, job.formats, job.windows))


def _remove_stale_temporaries(out: Path) -> None:
    for tmp in out.rglob(".*.tmp"):
        if tmp.is_file():
            tmp.unlink()


def _run_local(jobs: Sequence[Job], workers: int, on_done: Callable[[str], None]) -> None:
    if workers == 1:
        for job in jobs:
            on_done(run_job(job))
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from groupdet.workers import exit_with_parent

    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    if method == "forkserver":
        # Workers fork from a server that has imported the simulator and sensors once.
        ctx.set_forkserver_preload(["simcrowd.datasets.generate", "simcrowd.crowd.simulation"])
    # The workers exit when the command is killed (groupdet.workers), not only on Ctrl-C.
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=exit_with_parent, initargs=(os.getpid(),)
    )
    futures = [pool.submit(run_job, job) for job in jobs]
    try:
        for fut in as_completed(futures):
            on_done(fut.result())
    except BaseException:
        # Ctrl-C (or a failed job): stop now. Finished sequences are on disk (each file is
        # written atomically); the ones running are abandoned (their temporary files are
        # removed by the next run, which redoes them); nothing else starts.
        for fut in futures:
            fut.cancel()
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


#: The prefix of a Ray task's temporary folder, ``<prefix><pid of the worker>-<random>``.
_TASK_FOLDER = "simcrowd-generate-"


def _remove_folders_of_dead_tasks(tmp: Path) -> None:
    """Remove the task folders under ``tmp`` whose worker process has gone (a task stopped
    by Ctrl-C or a failure is killed and leaves its folder behind). POSIX only (elsewhere
    ``os.kill`` would end the process it asks about)."""
    import shutil

    if os.name != "posix":
        return
    for folder in tmp.glob(f"{_TASK_FOLDER}*-*"):
        pid = folder.name[len(_TASK_FOLDER) :].split("-", 1)[0]
        if not pid.isdigit() or not folder.is_dir():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(folder, ignore_errors=True)
        except OSError:
            pass  # a live process of another user


def _ray_sequence(job: Job, version: str) -> tuple[str, list[tuple[str, bytes]]]:
    """One Ray task: make ``job``'s sequence in a temporary folder of the worker's node
    (after removing those of dead tasks) and return its name and its files as ``(path
    relative to the output folder, bytes)``, in the order the driver writes them (any file
    :func:`~simcrowd.datasets.dataset.sequence_files` does not list first, then those it lists, the
    labels file last).

    Raises:
        GenerateError: the worker's simcrowd is not ``version``, the driver's (the files
            would not be those of the driver's version).
    """
    import tempfile

    if __version__ != version:
        raise GenerateError(
            f"a Ray worker has simcrowd {__version__}, the driver {version}: install the same version on every node"
        )
    _remove_folders_of_dead_tasks(Path(tempfile.gettempdir()))
    with tempfile.TemporaryDirectory(prefix=f"{_TASK_FOLDER}{os.getpid()}-") as tmp:
        run_job(replace(job, out=tmp))
        listed = [
            p.relative_to(tmp) for p in sequence_files(tmp, job.sequence, job.formats, job.windows)
        ]
        found = sorted(p.relative_to(tmp) for p in Path(tmp).rglob("*") if p.is_file())
        order = [p for p in found if p not in listed] + listed
        return job.sequence, [(p.as_posix(), (Path(tmp) / p).read_bytes()) for p in order]


def _write_files(out: str | Path, files: Sequence[tuple[str, bytes]]) -> None:
    """Write a sequence's files (:func:`_ray_sequence`'s list) under ``out``, one by one,
    each atomically, in the list's order."""
    from groupdet.fileio import atomic_path

    for rel, data in files:
        path = Path(out) / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)


def _run_ray(jobs: Sequence[Job], workers: int, on_done: Callable[[str], None]) -> None:
    """The jobs as Ray tasks, at most ``workers`` at once; the driver writes the files.

    Connects to the running Ray of this process, else to the cluster ``RAY_ADDRESS``
    names, else starts a local one of ``workers`` CPUs (no dashboard, no log lines) and
    shuts down what it started on the way out. A task returns its sequence's files as
    bytes (:func:`_ray_sequence`), so the nodes need no shared file system: only the
    driver's machine sees ``out``. A failed task, or Ctrl-C, stops the tasks in flight and
    re-raises at once; the sequences written so far are complete (every file is written
    atomically, the labels file last) and a rerun makes the rest.

    Raises:
        the exception a task raised (its worker's traceback chained), as
        :func:`_run_local` does.
    """
    import logging

    import ray
    from ray.exceptions import RayTaskError

    started = not ray.is_initialized()
    if started:
        local = os.environ.get("RAY_ADDRESS") is None
        ray.init(
            num_cpus=workers if local else None,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
        )
    try:
        task = ray.remote(num_cpus=1)(_ray_sequence)
        queue = list(reversed(jobs))
        out = {}
        running: list = []
        try:
            while queue or running:
                while queue and len(running) < workers:
                    job = queue.pop()
                    ref = task.remote(job, __version__)
                    out[ref] = job.out
                    running.append(ref)
                done, running = ray.wait(running, num_returns=1)
                for ref in done:
                    try:
                        name, files = ray.get(ref)
                    except RayTaskError as exc:
                        cause = getattr(exc, "cause", None)
                        if isinstance(cause, BaseException):
                            raise cause from exc
                        raise
                    _write_files(out.pop(ref), files)
                    on_done(name)
        except BaseException:
            # Ctrl-C or a failed task: nothing more starts and nothing of the tasks in flight
            # is written. They are stopped: by ray.shutdown below where this call began the
            # Ray session (ending the job stops its tasks), else cancelled, those not yet
            # finished only (ray.cancel racing a task's completion can abort the driver).
            if not started and running:
                _, unfinished = ray.wait(running, num_returns=len(running), timeout=0)
                for ref in unfinished:
                    ray.cancel(ref)
            raise
    finally:
        if started:
            ray.shutdown()


def _manifest(
    sources: Sequence[ScenarioSource],
    seeds: Sequence[int],
    noise: str | None,
    formats,
    duration,
    jobs: Sequence[Job],
    windows: tuple[str, ...] = (),
    randomize: float | None = None,
    variations: dict | None = None,
    group_spacing_scale: float = 1.0,
) -> dict:
    """The manifest; the ``windows``, ``randomize`` and ``group_spacing_scale`` entries appear
    only when used (a dataset made without them has the manifest it always had)."""
    out = {
        "generator": "simcrowd generate",
        "version": __version__,
        "software": software("pymunk", "pyyaml"),
        "noise": noise,
        "formats": list(formats),
        "duration": duration,
        "layout": {
            "labels": "labels/labels_2d_stitched",
            "detections": "detections/detections_2d_stitched",
            "mot": "mot/{gt,tracks}",
        },
        "scenarios": [
            {"path": s.path, "name": s.name, "sha256": s.sha256, "sensor": s.sensor.to_dict()}
            for s in sources
        ],
        "seeds": list(seeds),
        "sequences": [
            {"name": j.sequence, "scenario": Path(j.scenario.path).name, "seed": j.seed}
            for j in jobs
        ],
    }
    if "columns" in formats:
        out["layout"]["columns"] = "columns/<sequence>.npz"
    if "windows" in formats:
        out["windows"] = list(windows)
        out["layout"]["windows"] = "windows/{" + ",".join(windows) + "}/<sequence>.npz"
    if group_spacing_scale != 1.0:
        out["group_spacing_scale"] = group_spacing_scale
    if randomize is not None:
        out["randomize"] = randomize
        for entry in out["sequences"]:
            entry["randomize"] = variations[entry["name"]]
    return out


def _randomized(source: ScenarioSource, seed: int, strength: float) -> tuple[Scenario, dict]:
    """The job's variation of ``source`` (its sensor, ``--noise`` applied, randomized too)
    and the drawn values for the manifest."""
    from .randomize import apply_variation, draw_variation, randomize_rng

    base = replace(source.scenario, sensor=source.sensor)
    try:
        v = draw_variation(base, randomize_rng(seed, source.name), strength)
        return apply_variation(base, v), v.to_dict()
    except ScenarioError as exc:
        raise GenerateError(f"--randomize: {exc}") from None


def _settings(manifest: dict) -> dict:
    """The part of a manifest that must match for a rerun to resume (not the seeds)."""
    keep = (
        "version",
        "noise",
        "formats",
        "duration",
        "windows",
        "randomize",
        "group_spacing_scale",
    )
    out = {k: manifest.get(k) for k in keep}
    out["scenarios"] = sorted(
        (s["name"], s["sha256"], json.dumps(s["sensor"], sort_keys=True))
        for s in manifest.get("scenarios", [])
    )
    return out


def generate(
    scenarios: Sequence[str | Path],
    seeds: Sequence[int],
    out: str | Path,
    workers: int = 1,
    noise: str | None = None,
    formats: tuple[str, ...] = FORMATS,
    duration: float | None = None,
    backend: str = "local",
    progress: bool = True,
    windows: str = "world",
    randomize: float | None = None,
    group_spacing_scale: float = 1.0,
) -> dict:
    """Make one sequence per (scenario, seed) under ``out``; see the module docstring.

    Args:
        scenarios: scenario files or shipped scenario names.
        seeds: seeds (non-negative ints); each scenario runs with each seed.
        out: output folder (created).
        workers: processes (local) or Ray tasks running at once.
        noise: a noise preset replacing each scenario's (None: the scenario's, else clean).
        formats: some of :data:`ALL_FORMATS` (``"jrdb"``, ``"jrdb-keyframes"``,
            ``"columns"``, ``"mot"``, ``"windows"``; :func:`simcrowd.datasets.dataset.check_formats`
            says which go together).
        duration: seconds to simulate (None: each scenario's duration).
        backend: ``"local"`` (processes on this machine) or ``"ray"``.
        progress: show a tqdm bar.
        windows: with ``"windows"`` in ``formats``, which windows files to write:
            ``"world"`` (default), ``"camera"`` or ``"both"`` (:data:`WINDOWS_CHOICES`).
        randomize: None (each scenario as it is) or a strength in [0, 1] of the domain
            randomisation (:mod:`simcrowd.datasets.randomize`), drawn per sequence.
        group_spacing_scale: factor on every scenario's ``group_spacing`` (before any
            randomisation; ``simcrowd calibrate`` fits it), the product within the range a
            scenario accepts.

    Returns:
        ``{"made": [...], "skipped": [...], "manifest": path}`` (sequence names).
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise GenerateError(f"--workers: expected a positive int, got {workers!r}")
    if backend not in ("local", "ray"):
        raise GenerateError(f"--backend: expected 'local' or 'ray', got {backend!r}")
    if not formats or set(formats) - set(ALL_FORMATS):
        raise GenerateError(f"--formats: expected some of {ALL_FORMATS}, got {formats!r}")
    files = tuple(f for f in formats if f != "windows")
    why = check_formats(files) if files else None
    if why is not None:
        raise GenerateError(f"--formats {','.join(formats)}: {why}")
    if windows not in WINDOWS_CHOICES:
        raise GenerateError(
            f"--windows: expected one of {', '.join(WINDOWS_CHOICES)}, got {windows!r}"
        )
    kinds = WINDOWS_CHOICES[windows] if "windows" in formats else ()
    if randomize is not None and (
        isinstance(randomize, bool)
        or not isinstance(randomize, (int, float))
        or not 0 <= randomize <= 1
    ):
        raise GenerateError(f"--randomize: expected a strength in [0, 1], got {randomize!r}")
    if not seeds:
        raise GenerateError("--seeds: no seeds")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise GenerateError("--backend ray needs Ray: pip install -e .[ray]") from None
    sources = [load_source(p, noise) for p in scenarios]
    if group_spacing_scale != 1.0:
        from .calibrate import scale_group_spacing

        try:
            sources = [
                replace(s, scenario=scale_group_spacing(s.scenario, group_spacing_scale))
                for s in sources
            ]
        except SimcrowdError as exc:
            raise GenerateError(f"--group-spacing-scale: {exc}") from None
    names = [s.name for s in sources]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise GenerateError(
            f"two scenario files share the name {dup[0]!r}: sequence names would collide"
        )
    if {"jrdb", "jrdb-keyframes", "columns"} & set(formats) or "camera" in kinds:
        for s in sources:
            if s.fps != 15:
                raise GenerateError(
                    f"{s.path}: fps {s.fps:g}: JRDB-Act files are 15 fps (key frames every 15 frames); set fps: 15 or use --formats mot"
                )
    out = Path(out)
    jobs, variations = [], {}
    for s in sources:
        for seed in seeds:
            name = sequence_name(s.name, seed)
            scenario, sensor = s.scenario, s.sensor
            if randomize is not None:
                scenario, variations[name] = _randomized(s, int(seed), float(randomize))
                sensor = scenario.sensor
            jobs.append(
                Job(
                    scenario=scenario,
                    sensor=sensor,
                    seed=int(seed),
                    sequence=name,
                    out=str(out),
                    formats=tuple(formats),
                    duration=duration,
                    windows=kinds,
                )
            )
    manifest = _manifest(
        sources,
        seeds,
        noise,
        formats,
        duration,
        jobs,
        kinds,
        None if randomize is None else float(randomize),
        variations,
        float(group_spacing_scale),
    )
    mpath = out / "manifest.json"
    if mpath.is_file():
        try:
            old = json.loads(mpath.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise GenerateError(
                f"{mpath}: not a readable manifest; remove it or choose another --out"
            ) from None
        if _settings(old) != _settings(manifest):
            raise GenerateError(
                f"{out}: holds a dataset made with other settings (scenarios, noise, formats or version); choose another --out"
            )
        known = {s["name"]: s for s in old.get("sequences", [])}
        known.update({s["name"]: s for s in manifest["sequences"]})
        manifest["sequences"] = sorted(known.values(), key=lambda s: s["name"])
        manifest["seeds"] = sorted(set(old.get("seeds", [])) | set(seeds))
    elif out.exists() and any(out.iterdir()):
        raise GenerateError(
            f"{out}: exists, is not empty and has no manifest.json; choose another --out"
        )
    out.mkdir(parents=True, exist_ok=True)
    _remove_stale_temporaries(out)
    atomic_write_text(mpath, json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    todo = [j for j in jobs if not _done(j)]
    skipped = [j.sequence for j in jobs if _done(j)]
    made: list[str] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(jobs), initial=len(skipped), unit="seq", desc="generate", disable=None)

    def on_done(name: str) -> None:
        made.append(name)
        if bar is not None:
            bar.update(1)

    try:
        if backend == "ray":
            _run_ray(todo, workers, on_done)
        else:
            _run_local(todo, workers, on_done)
    finally:
        if bar is not None:
            bar.close()
    return {"made": sorted(made), "skipped": skipped, "manifest": str(mpath)}
