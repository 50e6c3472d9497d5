"""Run a stress plan: simulate, sense and cache every cell, score every model on the same windows.

A cell is (axis, level, seed) of a :class:`~simcrowd.robustness.plan.StressPlan`. Its windows are
made in process: :func:`simcrowd.datasets.record.sense_frames` of the world
(:class:`simcrowd.crowd.simulation.Simulation` of the base scenario with the cell's variation, seed
= the plan seed) with the cell's sensor, then :func:`simcrowd.sensors.windows.recording_samples`
with ``box_source="detections"`` (the noisy tracker's boxes as the model's input, the ground
truth for scoring). Every model is scored on them with :func:`groupdet.evaluate.evaluate`.

**Cache** (``OUT/`` is a working folder: run the same command again and it resumes)::

    OUT/cells/<axis>/<level index>/<seed>.npz     the windows (groupdet.datasets.windows.save_windows)
    OUT/cells/<axis>/<level index>/<seed>.json    the cell's key and definition (written last)
    OUT/scores/<model hash>/<axis>/<level index>/<seed>.json   a model's metrics on the cell

``OUT/stress.json`` (written first) says the folder holds a stress run and of which plan
(:func:`check_stress_folder` refuses any other non-empty folder). A run first removes the
temporary files a killed run left (:func:`remove_leftovers`).

A cell is reused when its JSON holds the key (:func:`~simcrowd.robustness.plan.cell_key`) of
what the plan now asks for, a model's scores when they name that same key; anything else is
redone (a changed scenario file, plan level, duration or noise preset, or another version of
the model's weights: :func:`model_identity`). Files are written atomically, so an interrupted
run (Ctrl-C, ``SIGTERM``: :func:`groupdet.workers.run_pool` stops the workers at once)
keeps every finished cell and nothing half written.

**Sharing.** Cells with the same world (:func:`~simcrowd.robustness.plan.world_key`: all sensor
and window axes of one seed, and every clean cell) form one job: the world is simulated once,
each distinct sensor set-up sensed once, each distinct cell scored once per model. Jobs run
in ``workers`` processes; the results do not depend on which or in what order
(:func:`result_rows` sorts them), so 1 and N workers give byte-identical files.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .plan import CellSetup, StressPlan, cell_definition, cell_key, cell_setup, world_key

__all__ = [
    "METRICS",
    "METRIC_LABELS",
    "CellRef",
    "StressResult",
    "metrics_of",
    "model_identity",
    "plan_jobs",
    "run_stress",
    "result_rows",
    "write_results",
    "CSV_COLUMNS",
    "MARKER",
    "earlier_run",
    "check_stress_folder",
    "remove_leftovers",
]

#: The metrics of every (model, cell), in output order, with their long names. ``AP_*`` and
#: ``mAP`` are the JRDB-Act AP; ``F1_*`` the group match F1 at T = 2/3 and 1 and the pairwise
#: F1, on the windows whose ground truth has a group (headline), ``*_all`` on all windows.
METRIC_LABELS: dict[str, str] = {
    "mAP": "JRDB-Act mAP",
    "AP_G1": "JRDB-Act AP, groups of 1",
    "AP_G2": "JRDB-Act AP, groups of 2",
    "AP_G3": "JRDB-Act AP, groups of 3",
    "AP_G4": "JRDB-Act AP, groups of 4",
    "AP_G5+": "JRDB-Act AP, groups of 5 or more",
    "F1_T2/3": "group match F1 at T = 2/3 (windows with a group)",
    "F1_T1": "group match F1 at T = 1 (windows with a group)",
    "pairwise_F1": "pairwise F1 (windows with a group)",
    "F1_T2/3_all": "group match F1 at T = 2/3 (all windows)",
    "F1_T1_all": "group match F1 at T = 1 (all windows)",
    "pairwise_F1_all": "pairwise F1 (all windows)",
}
METRICS: tuple[str, ...] = tuple(METRIC_LABELS)
#: Columns of ``results.csv`` (one row per model, axis, level, seed and metric).
CSV_COLUMNS = ("model", "axis", "level", "severity", "seed", "metric", "value")


def metrics_of(report: dict) -> dict[str, float | None]:
    """``{metric: fraction or None}`` (:data:`METRICS`) of an :meth:`EvalReport.as_dict`."""
    wg, j = report["with_groups"], report["jrdb"]
    out: dict[str, float | None] = {"mAP": j["mAP"]}
    for g in ("G1", "G2", "G3", "G4", "G5+"):
        out[f"AP_{g}"] = j[g]
    for suffix, d in (("", wg), ("_all", report)):
        out[f"F1_T2/3{suffix}"] = d["group_match"]["2/3"]["f1"]
        out[f"F1_T1{suffix}"] = d["group_match"]["1"]["f1"]
        out[f"pairwise_F1{suffix}"] = d["pairwise"]["f1"]
    return {
        k: (None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v))
        for k, v in out.items()
    }


def model_identity(spec: str, grouper: Any) -> dict[str, Any]:
    """What a model's scores depend on: its spec, its name, its parameters (a dataclass's
    ``repr``) and, for the learned detector, the SHA-256 of its checkpoint file."""
    ident: dict[str, Any] = {
        "spec": spec,
        "name": str(getattr(grouper, "name", spec)),
        "repr": repr(grouper),
    }
    from groupdet.registry import parse_model_spec

    parsed = parse_model_spec(spec)
    path = parsed.checkpoint_path() if parsed.kind in ("pretrained", "checkpoint") else None
    if path is not None and (parsed.kind == "pretrained" or path.is_file()):
        ident["repr"] = type(grouper).__name__  # the weights' hash stands for the network
        ident["weights_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    return ident


def _model_hash(ident: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode("utf-8")).hexdigest()[:16]


# ----------------------------------------------------------------------------- jobs


@dataclass(frozen=True, eq=False)
class CellRef:
    """One cell of a job: where it lives and what defines it."""

    axis: str
    level: int
    seed: int
    setup: CellSetup
    key: str
    definition: dict

    def rel(self) -> Path:
        return Path(self.axis) / str(self.level) / str(self.seed)


@dataclass(frozen=True, eq=False)
class _Job:
    plan: StressPlan
    world: str
    seed: int
    cells: tuple[CellRef, ...]
    out: str
    models: tuple[tuple[str, str], ...]  # (spec, model hash)


def plan_jobs(plan: StressPlan) -> list[tuple[str, int, list[CellRef]]]:
    """The plan's cells grouped by world: ``[(world key, seed, cells)]``, largest job first
    (ties in plan order), each job's cells in plan order."""
    groups: dict[str, tuple[int, list[CellRef]]] = {}
    for axis in plan.axes:
        for i, value in enumerate(axis.levels):
            setup = cell_setup(plan.scenario, plan.sensor, axis.parameter, value)
            for seed in plan.seeds:
                d = cell_definition(plan, setup, seed)
                groups.setdefault(world_key(d), (seed, []))[1].append(
                    CellRef(axis.name, i, seed, setup, cell_key(d), d)
                )
    jobs = [(w, s, cells) for w, (s, cells) in groups.items()]
    order = {w: k for k, (w, _, _) in enumerate(jobs)}
    return sorted(jobs, key=lambda j: (-len(j[2]), order[j[0]]))


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _write_json(path: Path, obj: Any) -> None:
    from groupdet.fileio import atomic_write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=True) + "\n")


_MODELS: dict[str, Any] = {}  # per process: spec -> grouper (loaded once)


def _grouper(spec: str) -> Any:
    if spec not in _MODELS:
        from groupdet.registry import load_grouper

        _MODELS[spec] = load_grouper(spec)
    return _MODELS[spec]


def _run_job(job: _Job) -> dict:
    """Make the missing cells and scores of one job; returns ``{"scores": {(axis, level,
    seed): {model: metrics}}, "seconds": {...}, "made": n, "reused": n}``."""
    from groupdet.datasets.windows import load_windows, save_windows
    from groupdet.evaluate import evaluate

    from ..crowd.simulation import Simulation
    from ..datasets.record import sense_frames
    from ..sensors.windows import recording_samples

    out = Path(job.out)
    seconds = {
        "simulate": 0.0,
        "sense": 0.0,
        "windows": 0.0,
        **{f"detect:{spec}": 0.0 for spec, _ in job.models},
    }
    states = None
    recordings: dict[str, Any] = {}
    samples: dict[str, list] = {}
    made = reused = 0

    def windows_of(cell: CellRef) -> list:
        nonlocal states
        if cell.key in samples:
            return samples[cell.key]
        base = out / "cells" / cell.rel()
        meta = _read_json(base.with_suffix(".json"))
        npz = base.with_suffix(".npz")
        if meta is not None and meta.get("key") == cell.key and npz.is_file():
            samples[cell.key] = load_windows(npz)
            return samples[cell.key]
        if states is None:
            t = time.perf_counter()
            scenario = cell.setup.scenario(job.plan.scenario)
            states = list(Simulation(scenario, job.seed).frames(job.plan.duration, False))
            seconds["simulate"] += time.perf_counter() - t
        skey = json.dumps(cell.definition["sensor"], sort_keys=True)
        if skey not in recordings:
            t = time.perf_counter()
            recordings[skey] = sense_frames(states, job.plan.scenario, job.seed, cell.setup.sensor)
            seconds["sense"] += time.perf_counter() - t
        t = time.perf_counter()
        s = cell.setup
        samples[cell.key] = recording_samples(
            recordings[skey], "detections", length=s.length, stride=s.stride, step=s.step
        )
        seconds["windows"] += time.perf_counter() - t
        return samples[cell.key]

    scores: dict[tuple[str, int, int], dict[str, dict]] = {}
    computed: dict[tuple[str, str], dict] = {}  # (model, cell key) -> metrics
    for cell in job.cells:
        base = out / "cells" / cell.rel()
        meta = _read_json(base.with_suffix(".json"))
        if not (
            meta is not None and meta.get("key") == cell.key and base.with_suffix(".npz").is_file()
        ):
            ss = windows_of(cell)
            base.parent.mkdir(parents=True, exist_ok=True)
            save_windows(base.with_suffix(".npz"), ss)
            _write_json(
                base.with_suffix(".json"),
                {"key": cell.key, "windows": len(ss), "definition": cell.definition},
            )
            made += 1
        else:
            reused += 1
        per_model = scores.setdefault((cell.axis, cell.level, cell.seed), {})
        for spec, mhash in job.models:
            spath = out / "scores" / mhash / cell.rel().with_suffix(".json")
            cached = _read_json(spath)
            if (
                cached is not None
                and cached.get("cell") == cell.key
                and cached.get("model") == spec
            ):
                per_model[spec] = cached["metrics"]
                continue
            if (spec, cell.key) not in computed:
                ss = windows_of(cell)
                t = time.perf_counter()
                report = evaluate(
                    ss, _grouper(spec), progress=False, box_source="detections", model=spec
                )
                seconds[f"detect:{spec}"] += time.perf_counter() - t
                computed[spec, cell.key] = metrics_of(report.as_dict())
            per_model[spec] = computed[spec, cell.key]
            _write_json(spath, {"cell": cell.key, "model": spec, "metrics": per_model[spec]})
    return {
        "scores": scores,
        "seconds": seconds,
        "made": made,
        "reused": reused,
        "cells": len(job.cells),
    }


@dataclass
class StressResult:
    """What :func:`run_stress` did.

    Attributes:
        rows: the long-format results (:func:`result_rows`).
        seconds: summed seconds in ``simulate``, ``sense``, ``windows`` and ``detect:<model>``
            (evaluation: prediction and scoring) over the cells made in this run.
        made: cells whose windows were made now; reused: cells read from the cache.
        wall: seconds of the whole run.
    """

    rows: list[dict]
    seconds: dict[str, float] = field(default_factory=dict)
    made: int = 0
    reused: int = 0
    wall: float = 0.0


#: The file that marks a folder as a stress run's: ``{"generator": "simcrowd stress",
#: "plan": <plan name>}``.
MARKER = "stress.json"
#: What a stress run writes at the top of its folder (besides :data:`MARKER`).
_OUTPUTS = ("results.csv", "results.json", "summary.json", "summary.md")


def earlier_run(out: str | os.PathLike) -> str | None:
    """The plan name of the stress run folder ``out`` holds, ``""`` for one of an unknown
    plan (made before :data:`MARKER` existed: it has ``scores/*/model.json``), None when
    ``out`` holds no stress run."""
    out = Path(out)
    for doc in (_read_json(out / MARKER), _read_json(out / "results.json")):
        if isinstance(doc, dict):
            plan = doc.get("plan")
            name = plan.get("name") if isinstance(plan, dict) else plan
            if isinstance(name, str):
                return name
    if any((out / "scores").glob("*/model.json")):
        return ""
    return None


def check_stress_folder(out: str | os.PathLike, plan: StressPlan, what: str = "--out") -> Path:
    """Check, before any work, that ``out`` may receive ``plan``'s run: it is missing, empty
    or holds an earlier run of the same plan (which is then resumed).

    Raises:
        StressError: ``"<what> <out>: ..."`` naming what is in the way.
    """
    from .plan import StressError

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise StressError(f"{what} {out}: exists and is not a folder")
    if not out.exists():
        parent = out.parent if str(out.parent) else Path(".")
        if not parent.is_dir():
            raise StressError(f"{what} {out}: folder {parent} does not exist")
        return out
    if not any(out.iterdir()):
        return out
    name = earlier_run(out)
    if name is None:
        raise StressError(
            f"{what} {out}: exists, is not empty and holds no stress run; choose a new or empty "
            "folder, or give --force to write into it"
        )
    if name and name != plan.name:
        raise StressError(
            f"{what} {out}: holds a stress run of plan {name!r}, not {plan.name!r}; choose another folder"
        )
    return out


def remove_leftovers(out: str | os.PathLike) -> None:
    """Remove the temporary files (``groupdet.fileio.atomic_path``'s ``.<name>.*.tmp``) that
    a killed stress run left in ``out``: its cells, scores and plots, and beside its results."""
    from groupdet.workers import remove_temporaries

    out = Path(out)
    for sub in ("cells", "scores", "plots"):
        remove_temporaries(out / sub, recursive=True)
    remove_temporaries(out, (MARKER, *_OUTPUTS))


def run_stress(
    plan: StressPlan,
    models: Sequence[str],
    out: str | os.PathLike,
    workers: int = 1,
    progress: bool = True,
    groupers: dict[str, Any] | None = None,
    on_job: Callable[[dict], None] | None = None,
) -> StressResult:
    """Make (or reuse) every cell of ``plan`` and score every model on it.

    Args:
        plan: a validated plan (with ``--seeds`` / ``--duration`` applied).
        models: model specs (:func:`groupdet.registry.load_grouper`), the reference first.
        out: the output folder (created); the cache lives in ``out/cells`` and ``out/scores``.
        workers: processes (1: in this process).
        progress: a tqdm bar over cells on stderr.
        groupers: already loaded models by spec (saves loading them again in this process).
        on_job: called with each finished job's summary (tests, benchmarks).

    Returns:
        :class:`StressResult`; the files are written by :func:`write_results`.

    Raises:
        groupdet.workers.Interrupted: Ctrl-C or ``SIGTERM``; ``finished`` counts the cells
            in the cache (those of the plan made, now or before), ``total`` the plan's; the
            others were abandoned and their temporary files removed.
    """
    from tqdm.auto import tqdm

    from groupdet.registry import load_grouper
    from groupdet.workers import Interrupted, run_pool

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_leftovers(out)
    _write_json(out / MARKER, {"generator": "simcrowd stress", "plan": plan.name})
    loaded = {spec: (groupers or {}).get(spec) or load_grouper(spec) for spec in models}
    ident = tuple((spec, _model_hash(model_identity(spec, g))) for spec, g in loaded.items())
    for spec, mhash in ident:
        _write_json(out / "scores" / mhash / "model.json", model_identity(spec, loaded[spec]))
    jobs = [_Job(plan, w, s, tuple(cells), str(out), ident) for w, s, cells in plan_jobs(plan)]
    total = sum(len(j.cells) for j in jobs)
    bar = tqdm(
        total=total, unit="cell", desc=f"stress {plan.name}", disable=None if progress else True
    )
    done: list[dict] = []

    def finish(res: dict) -> None:
        done.append(res)
        bar.update(res["cells"])
        if on_job is not None:
            on_job(res)

    if workers <= 1:
        _MODELS.update(loaded)
    try:
        # Workers fork from a server that has imported the simulator and the evaluation once.
        run_pool(
            _run_job,
            jobs,
            lambda job, res: finish(res),
            workers,
            preload=("simcrowd.robustness.run", "simcrowd.crowd.simulation", "groupdet.evaluate"),
            cleanup=lambda: remove_leftovers(out),
        )
    except Interrupted:
        kept = sum(
            (_read_json(out / "cells" / c.rel().with_suffix(".json")) or {}).get("key") == c.key
            for j in jobs
            for c in j.cells
        )
        raise Interrupted(kept, total) from None
    finally:
        bar.close()
    scores: dict = {}
    seconds: dict[str, float] = {}
    for res in done:
        scores.update(res["scores"])
        for k, v in res["seconds"].items():
            seconds[k] = seconds.get(k, 0.0) + v
    return StressResult(
        rows=result_rows(plan, list(models), scores),
        seconds=seconds,
        made=sum(r["made"] for r in done),
        reused=sum(r["reused"] for r in done),
        wall=time.perf_counter() - t0,
    )


def result_rows(plan: StressPlan, models: list[str], scores: dict) -> list[dict]:
    """Long-format rows ``{model, axis, level, severity, seed, metric, value}``, sorted by
    model (as given), axis (plan order), level, seed and metric (:data:`METRICS` order).
    ``scores[(axis, level, seed)][model][metric]`` is a fraction or None."""
    rows = []
    for model in models:
        for axis in plan.axes:
            for i, severity in enumerate(axis.levels):
                for seed in plan.seeds:
                    m = scores[axis.name, i, seed][model]
                    for metric in METRICS:
                        rows.append(
                            {
                                "model": model,
                                "axis": axis.name,
                                "level": i,
                                "severity": severity,
                                "seed": seed,
                                "metric": metric,
                                "value": m.get(metric),
                            }
                        )
    return rows


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def write_results(
    out: str | os.PathLike, plan: StressPlan, models: Sequence[str], rows: list[dict]
) -> tuple[Path, Path]:
    """Write ``out/results.csv`` and ``out/results.json`` (atomically); returns their paths.

    The CSV has :data:`CSV_COLUMNS`; ``severity`` is the level's value (empty for null),
    ``value`` a fraction in [0, 1] written with Python's shortest round-trip ``repr``
    (empty where undefined, e.g. an AP bin without ground truth). The JSON holds the plan,
    the models, the metrics with their names and the same rows.
    """
    import csv
    import io

    from groupdet.fileio import atomic_write_text

    out = Path(out)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows:
        w.writerow([_csv_value(r[c]) for c in CSV_COLUMNS])
    csv_path, json_path = out / "results.csv", out / "results.json"
    atomic_write_text(csv_path, buf.getvalue())
    doc = {
        "plan": plan.to_dict(),
        "models": list(models),
        "metrics": METRIC_LABELS,
        "columns": list(CSV_COLUMNS),
        "rows": rows,
    }
    atomic_write_text(json_path, json.dumps(doc, indent=1) + "\n")
    return csv_path, json_path
