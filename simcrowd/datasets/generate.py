"""Dataset generation at scale: scenarios x seeds -> simulate, sense, write (JRDB-Act, MOT,
windows files).

One *job* is one sequence: a scenario file and a seed. The seed drives the world
(``simulate(scenario, seed)``) and, through :func:`~simcrowd.sensors.pipeline.sensor_rng`, the
sensor noise, so a sequence depends on nothing but its job: the output is byte-identical
whatever the number of workers or the order jobs finish in. Each file is written through a
temporary file and a rename, the JRDB label file last (:mod:`.job`), and the manifest
records each finished sequence's files (sizes and SHA-256, :mod:`.manifest`): a rerun
skips the sequences whose files match the record and makes the others (resume), after
removing the temporary files a killed run left. Jobs run in a pool of
:func:`groupdet.workers.run_pool` (Ctrl-C or SIGTERM stop it at once) or as Ray tasks
(:mod:`.generate_ray`).

The output folder holds ``manifest.json`` (the generator version, each scenario's path,
name and SHA-256, the sensor and noise settings, the seeds and the sequences, with their
files once finished) and the files of :func:`simcrowd.datasets.dataset.write_sequence`. A
rerun into a folder made with other settings is refused rather than mixing two datasets.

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
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from groupdet.errors import ConfigError
from groupdet.workers import remove_temporaries, run_pool

from ..errors import GenerateError, ScenarioError, SimcrowdError
from ..scenario import Scenario, open_scenario
from ..sensors.config import SensorConfig
from .dataset import FORMATS as FILE_FORMATS
from .dataset import check_formats, sequence_files
from .generate_ray import _ray_sequence, _run_ray  # noqa: F401 (the Ray backend)
from .job import Job, run_job
from .manifest import ManifestRecorder, build_manifest, resume_settings, verified
from .record import sequence_name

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


def _files(job: Job) -> list[Path]:
    return sequence_files(job.out, job.sequence, job.formats, job.windows)


def _run_local(jobs: Sequence[Job], workers: int, on_done: Callable[[str], None]) -> None:
    """The jobs in this process (``workers`` 1) or a pool of ``workers`` processes
    (:func:`groupdet.workers.run_pool`: Ctrl-C or SIGTERM stops it at once, the running
    sequences abandoned and their temporary files removed; finished ones are on disk)."""
    out = {Path(j.out) for j in jobs}
    run_pool(
        run_job,
        jobs,
        lambda job, name: on_done(name),
        workers,
        # Workers fork from a server that has imported the simulator and sensors once.
        preload=("simcrowd.datasets.generate", "simcrowd.crowd.simulation"),
        cleanup=lambda: [remove_temporaries(o, recursive=True) for o in out],
    )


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
    windows: str | None = None,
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
            ``"world"`` (None: the default), ``"camera"`` or ``"both"``
            (:data:`WINDOWS_CHOICES`); given without ``"windows"`` in ``formats`` it is
            refused.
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
    if windows is not None and windows not in WINDOWS_CHOICES:
        raise GenerateError(
            f"--windows: expected one of {', '.join(WINDOWS_CHOICES)}, got {windows!r}"
        )
    if windows is not None and "windows" not in formats:
        raise GenerateError(
            f"--windows {windows}: writes windows files only with --formats ...,windows "
            f"(--formats is {','.join(formats)})"
        )
    kinds = WINDOWS_CHOICES[windows or "world"] if "windows" in formats else ()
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
    manifest = build_manifest(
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
    records: dict[str, dict | None] = {}
    if mpath.is_file():
        try:
            old = json.loads(mpath.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise GenerateError(
                f"{mpath}: not a readable manifest; remove it or choose another --out"
            ) from None
        if resume_settings(old) != resume_settings(manifest):
            raise GenerateError(
                f"{out}: holds a dataset made with other settings (scenarios, noise, formats or version); choose another --out"
            )
        records = {s["name"]: s.get("files") for s in old.get("sequences", [])}
        known = {s["name"]: s for s in old.get("sequences", [])}
        known.update({s["name"]: s for s in manifest["sequences"]})
        manifest["sequences"] = sorted(known.values(), key=lambda s: s["name"])
        manifest["seeds"] = sorted(set(old.get("seeds", [])) | set(seeds))
    elif out.exists() and any(out.iterdir()):
        raise GenerateError(
            f"{out}: exists, is not empty and has no manifest.json; choose another --out"
        )
    out.mkdir(parents=True, exist_ok=True)
    remove_temporaries(out, recursive=True)  # what a killed run left
    entries = {e["name"]: e for e in manifest["sequences"]}
    skipped, todo = [], []
    for j in jobs:
        if verified(out, _files(j), records.get(j.sequence)):
            entries[j.sequence]["files"] = records[j.sequence]
            skipped.append(j.sequence)
        else:
            entries[j.sequence].pop("files", None)
            todo.append(j)
    recorder = ManifestRecorder(mpath, manifest)
    by_name = {j.sequence: j for j in todo}
    made: list[str] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(jobs), initial=len(skipped), unit="seq", desc="generate", disable=None)

    def on_done(name: str) -> None:
        recorder.record(name, out, _files(by_name[name]))
        made.append(name)
        if bar is not None:
            bar.update(1)

    try:
        if backend == "ray":
            _run_ray(todo, workers, on_done)
        else:
            _run_local(todo, workers, on_done)
    finally:
        recorder.flush()
        if bar is not None:
            bar.close()
    return {"made": sorted(made), "skipped": skipped, "manifest": str(mpath)}
