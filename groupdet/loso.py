"""Leave-one-scene-out on the bundled UCY scenes: the protocol and its result tables.

The three bundled UCY scenes (``ucy:zara01``, ``ucy:zara02``, ``ucy:students03``; world
mode, ground-truth boxes) take turns as the test scene. For a held-out scene (a
:class:`Fold`) a model trains on sources that never hold that scene (the other two scenes
and any simulated data), chooses its epoch and k rule on validation sources that never hold
it either (``groupdet.train``: the best epoch and k mode on the validation windows, the
learning-rate drops on their plateau), and only then is scored on the held-out scene, once,
with the evaluation protocol of ``docs/metrics.md`` (:func:`train_fold`). A baseline's
parameters are chosen on the two training scenes (:func:`pick_params`). Several training
seeds per held-out scene give a mean and a spread (:func:`spread`, :func:`summarize`), and
the tables print rows x scenes (:func:`markdown_table`).

Copies count as the scene: a ``biwi:`` or ``jrdb:`` folder whose ``obsmat.txt`` has the
bytes of a bundled scene's is that scene (:func:`names_scene`).
"""

from __future__ import annotations

import functools
import hashlib
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .datasets.biwi import UCY_SCENES, ucy_scene_dir
from .datasets.spec import load_samples, parse_data_spec
from .errors import GroupdetError

__all__ = [
    "SCENES",
    "HELD_OUT",
    "METRICS",
    "WINDOW_SETS",
    "GROUND_SUFFIX",
    "REFERENCE",
    "Fold",
    "folds",
    "for_scene",
    "names_scene",
    "check_fold_data",
    "samples",
    "training_sets",
    "validation_windows",
    "FoldRun",
    "train_fold",
    "held_out_samples",
    "evaluate_held_out",
    "scores_of",
    "pick_params",
    "spread",
    "summarize",
    "learned_rows",
    "mean_table",
    "beats_every_baseline",
    "fmt",
    "markdown_table",
]

#: The test scenes, in table order.
SCENES: tuple[str, ...] = tuple(UCY_SCENES)
#: In a training spec, replaced by the fold's held-out scene (data made for each fold).
HELD_OUT = "{held_out}"
#: The scores of a report (:func:`scores_of`), per window set.
METRICS = ("f1_23", "f1_1", "gmitre_f1", "pairwise_f1", "ari")
#: ``with_groups``: the windows with a labelled group (the headline); ``all``: every window.
WINDOW_SETS = ("with_groups", "all")
#: A learned row read with ``symmetry="ground"`` is a row of its own: its name + this.
GROUND_SUFFIX = " +ground"
#: Published reference threshold baselines (``docs/metrics.md``): F1@2/3, leave-one-scene-out
#: over five ETH/UCY scenes. Quoted, not recomputed.
REFERENCE = {
    "reference threshold (published, distance + velocity)": {
        "with_groups": {"zara01": 0.870, "zara02": 0.733, "students03": 0.821},
        "all": {"zara01": 0.882, "zara02": 0.754, "students03": 0.821},
    },
}


@dataclass(frozen=True)
class Fold:
    """One held-out scene and the scenes trained on (the others, in :data:`SCENES` order)."""

    held_out: str
    train_scenes: tuple[str, ...]

    @property
    def train_specs(self) -> list[str]:
        """The training scenes as data specs (``ucy:NAME``)."""
        return [f"ucy:{s}" for s in self.train_scenes]


def folds(held_out: Sequence[str] = SCENES) -> list[Fold]:
    """One :class:`Fold` per scene of ``held_out`` (each one of :data:`SCENES`)."""
    for s in held_out:
        if s not in SCENES:
            raise GroupdetError(f"held-out scene {s!r}: expected one of {', '.join(SCENES)}")
    return [Fold(s, tuple(o for o in SCENES if o != s)) for s in held_out]


def for_scene(spec: str, scene: str) -> str:
    """``spec`` with :data:`HELD_OUT` replaced by ``scene``."""
    return spec.replace(HELD_OUT, scene)


@functools.cache
def _bundled_hashes() -> dict[str, str]:
    return {
        hashlib.sha256((ucy_scene_dir(s) / "obsmat.txt").read_bytes()).hexdigest(): s
        for s in UCY_SCENES
    }


def names_scene(spec: str) -> str | None:
    """The bundled UCY scene data spec ``spec`` reads (``ucy:NAME``, the bundled folder, or a
    folder whose ``obsmat.txt`` is a byte copy of one), else None."""
    parsed = parse_data_spec(spec)
    if parsed.kind == "ucy":
        return parsed.scene
    if parsed.kind in ("biwi", "jrdb"):
        for s in UCY_SCENES:
            if parsed.path.exists() and parsed.path.resolve() == ucy_scene_dir(s).resolve():
                return s
        obsmat = parsed.path / "obsmat.txt"
        if obsmat.is_file():
            return _bundled_hashes().get(hashlib.sha256(obsmat.read_bytes()).hexdigest())
    return None


def check_fold_data(
    held_out: str, sources: Sequence[tuple[str, float]], val_specs: Sequence[str]
) -> None:
    """The protocol's rule: the held-out scene is in no training source and no validation
    spec (nor a copy of it).

    Raises:
        GroupdetError: naming the spec.
    """
    for spec, _ in sources:
        if names_scene(spec) == held_out:
            raise GroupdetError(f"training source {spec!r} is the held-out scene {held_out}")
    for spec in val_specs:
        if names_scene(spec) == held_out:
            raise GroupdetError(f"validation spec {spec!r} is the held-out scene {held_out}")


def _spaced(items: Sequence, limit: int) -> list:
    """``limit`` evenly spaced items (all when ``limit`` is 0 or at least ``len``)."""
    if not limit or len(items) <= limit:
        return list(items)
    idx = np.linspace(0, len(items) - 1, limit).round().astype(int)
    return [items[i] for i in idx]


@functools.cache
def samples(spec: str, key_every: int | None = None, limit: int = 0) -> tuple:
    """The samples of ``spec`` (a key frame every ``key_every`` annotation steps; None: the
    protocol's), ``limit`` evenly spaced ones at most (0 = all); cached per process."""
    return tuple(_spaced(load_samples(spec, key_every=key_every), limit))


def training_sets(sources: Sequence[tuple[str, float]], key_every: int, limit: int = 0) -> list:
    """``groupdet.train.TrainingSet`` of each ``(spec, weight)`` source, windows cut every
    ``key_every`` annotation steps (``limit`` per source at most, 0 = all)."""
    from .train import TrainingSet

    return [
        TrainingSet(spec, [s.window for s in samples(spec, key_every, limit)], weight)
        for spec, weight in sources
    ]


def validation_windows(specs: Sequence[str], limit: int = 0) -> list:
    """The windows of ``specs`` as the protocol cuts them (``limit`` per spec at most)."""
    return [s.window for spec in specs for s in samples(spec, None, limit)]


@dataclass(frozen=True)
class FoldRun:
    """A trained fold: the training result, its sets and validation windows, and seconds."""

    result: Any  # groupdet.train.TrainResult
    sets: list
    val: list
    train_s: float


def train_fold(
    held_out: str,
    sources: Sequence[tuple[str, float]],
    val_specs: Sequence[str],
    model_config: Any,
    train_config: Any,
    out_dir: str | Path,
    key_every: int,
    max_windows: int = 0,
    max_eval_windows: int = 0,
    resume: bool = False,
    provenance: Mapping[str, Any] | None = None,
) -> FoldRun:
    """Train one fold (``groupdet.train.train``): the epoch and k rule are chosen on the
    windows of ``val_specs`` (with none, the last epoch and ``train_config.k_mode``); the
    held-out scene is checked to be in neither ``sources`` nor ``val_specs``
    (:func:`check_fold_data`) and is not read. Score it afterwards with
    :func:`evaluate_held_out`.

    Args:
        held_out: the test scene (one of :data:`SCENES`).
        sources: ``(spec, weight)`` training sources (:data:`HELD_OUT` already replaced).
        val_specs: validation data specs.
        model_config, train_config: ``DetectorConfig`` and ``TrainConfig``.
        out_dir: the run folder (``best.pt``, ``last.pt``, ``history.json``).
        key_every: training windows every K annotation steps.
        max_windows, max_eval_windows: most training windows per source and validation
            windows per spec (0 = all).
        resume: continue from ``out_dir/last.pt``.
        provenance: extra facts for the checkpoints.
    """
    from .train import train

    check_fold_data(held_out, sources, val_specs)
    sets = training_sets(sources, key_every, max_windows)
    val = validation_windows(val_specs, max_eval_windows)
    t0 = time.perf_counter()
    result = train(
        model_config,
        sets,
        val,
        train_config,
        out_dir,
        resume=resume,
        progress=False,
        provenance={"held_out": held_out, "val": list(val_specs), **(provenance or {})},
    )
    return FoldRun(result, sets, val, time.perf_counter() - t0)


def held_out_samples(scene: str, limit: int = 0, spacing: float | None = None) -> tuple:
    """``(samples, adapted)``: the protocol samples of UCY scene ``scene`` (``limit`` at most,
    0 = all) and, with ``spacing`` (meters), adapted to it first
    (``groupdet.spacing.adapt_spacing``; ``adapted`` says how: ``{"measured_m", "target_m",
    "factor"}``, else None). No label is read to adapt."""
    from .spacing import adapt_spacing

    held = samples(f"ucy:{scene}", None, limit)
    if spacing is None:
        return held, None
    out = adapt_spacing(held, spacing)
    return out.samples, out.as_dict()


def evaluate_held_out(model: str, scene: str, limit: int = 0, spacing: float | None = None):
    """``(report, adapted)``: ``groupdet.evaluate.evaluate`` of model spec ``model`` on
    :func:`held_out_samples` of ``scene``."""
    from .evaluate import evaluate
    from .registry import load_grouper

    held, adapted = held_out_samples(scene, limit, spacing)
    report = evaluate(held, load_grouper(model), progress=False, data=f"ucy:{scene}")
    return report, adapted


def scores_of(report) -> dict[str, dict[str, Any]]:
    """``{"with_groups": {...}, "all": {...}}`` of :data:`METRICS` plus window counts, from
    a ``groupdet.evaluate`` report."""
    d = report.as_dict()
    out = {}
    for tag, src in (("with_groups", d["with_groups"]), ("all", d)):
        out[tag] = {
            "windows": src["windows"],
            "f1_23": src["group_match"]["2/3"]["f1"],
            "f1_1": src["group_match"]["1"]["f1"],
            "gmitre_f1": src["gmitre"]["f1"],
            "pairwise_f1": src["pairwise"]["f1"],
            "ari": src["ari"],
        }
    return out


def pick_params(
    grid: Sequence[Mapping[str, Any]], held_out: str, scenes: Sequence[str] = SCENES
) -> int:
    """Index of the grid row with the best mean F1 on the scenes other than ``held_out``
    (first best on ties; ``grid[i]["f1"][scene]``). The held-out scene is never read."""
    others = [s for s in scenes if s != held_out]

    def score(row) -> float:
        vals = [row["f1"][s] for s in others]
        return -1.0 if any(v is None for v in vals) else float(np.mean(vals))

    return max(range(len(grid)), key=lambda i: (score(grid[i]), -i))


def spread(values: Sequence[float | None]) -> dict[str, Any]:
    """``{"mean", "std", "min", "max", "n"}`` of the non-missing values (std with ddof 1;
    0 for one value; all None for none)."""
    v = [float(x) for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return {"mean": None, "std": None, "min": None, "max": None, "n": 0}
    return {
        "mean": float(np.mean(v)),
        "std": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
        "min": min(v),
        "max": max(v),
        "n": len(v),
    }


def summarize(
    runs: Sequence[Mapping[str, Any]],
    baselines: Sequence[Mapping[str, Any]],
    spacing_suffix: str = " spacing",
) -> dict[str, Any]:
    """``{window_set: {row: {scene: {metric: spread}}}}`` over the seeds of ``runs``
    (``{"row", "scene", "scores", "scores_ground"?}``; ``scores_ground`` as row ``ROW +ground``);
    baselines (``{"baseline", "folds": {scene: {"scores", "spacing"?}}}``) as ``baseline:NAME``
    rows, their spacing-adapted readings as ``baseline:NAME`` + ``spacing_suffix``."""
    out: dict[str, Any] = {ws: {} for ws in WINDOW_SETS}
    groups: dict[tuple[str, str], list] = {}
    for r in runs:
        groups.setdefault((r["row"], r["scene"]), []).append(r["scores"])
    for r in runs:  # the same checkpoints read with the ground-plane symmetry, as rows of their own
        if r.get("scores_ground") is not None:
            groups.setdefault((r["row"] + GROUND_SUFFIX, r["scene"]), []).append(r["scores_ground"])
    for b in baselines:
        for scene, fold in b["folds"].items():
            groups.setdefault((f"baseline:{b['baseline']}", scene), []).append(fold["scores"])
            if "spacing" in fold:
                groups.setdefault((f"baseline:{b['baseline']}{spacing_suffix}", scene), []).append(
                    fold["spacing"]["scores"]
                )
    for (row, scene), scores in groups.items():
        for ws in WINDOW_SETS:
            out[ws].setdefault(row, {})[scene] = {
                m: spread([s[ws][m] for s in scores]) for m in METRICS
            }
    return out


def learned_rows(names: Sequence[str], summary: Mapping[str, Any]) -> list[str]:
    """Each row of ``names`` followed by its ``+ground`` reading, those the summary scores."""
    return [
        n for name in names for n in (name, name + GROUND_SUFFIX) if n in summary["with_groups"]
    ]


def mean_table(
    summary: Mapping[str, Any], window_set: str = "with_groups", metric: str = "f1_23"
) -> dict[str, dict[str, float]]:
    """``{row: {scene: mean}}`` for one metric (missing cells left out), :data:`REFERENCE`
    added for F1@2/3."""
    table = {
        row: {s: c[metric]["mean"] for s, c in per.items() if c[metric]["mean"] is not None}
        for row, per in summary[window_set].items()
    }
    if metric == "f1_23":
        for name, ref in REFERENCE.items():
            table[name] = dict(ref[window_set])
    return table


def _cell(table: Mapping[str, Mapping[str, float]], row: str, scene: str) -> float | None:
    v = table.get(row, {}).get(scene)
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def beats_every_baseline(
    table: Mapping[str, Mapping[str, float]],
    baselines: Sequence[str],
    detector: str,
    scenes: Sequence[str] = SCENES,
) -> dict[str, Any]:
    """Row ``detector`` of a ``{row: {scene: mean F1}}`` table beats every row of
    ``baselines`` present on the scene, strictly, on every scene of ``scenes``:
    ``{"name", "passed": True | False | None, "detail"}``, ``None`` when the detector or
    every baseline is missing on a scene."""
    parts, verdict = [], True
    for s in scenes:
        d = _cell(table, detector, s)
        rivals = {b: _cell(table, b, s) for b in baselines if _cell(table, b, s) is not None}
        if d is None or not rivals:
            verdict = None
            parts.append(f"{s} missing")
            continue
        best = max(rivals, key=rivals.get)
        ok = d > rivals[best]
        verdict = verdict and ok if verdict is not None else None
        parts.append(f"{s} {d:.3f} vs {rivals[best]:.3f} ({best})")
    return {
        "name": f"learned detector ({detector}) beats every baseline on every scene",
        "passed": verdict,
        "detail": "; ".join(parts),
    }


def fmt(v: float | None) -> str:
    """A score as the tables print it: ``.850``, ``-`` for none."""
    return "-" if v is None else f"{v:.3f}".lstrip("0") if v >= 0 else f"{v:.3f}"


def markdown_table(
    summary: Mapping[str, Any], window_set: str, rows: Sequence[str], metric: str = "f1_23"
) -> str:
    """Rows x scenes, ``mean ± std`` over seeds, and the mean over scenes (``-`` unless
    every scene is there); :data:`REFERENCE` last for F1@2/3."""
    per_row = summary[window_set]
    lines = ["| model | " + " | ".join(SCENES) + " | mean |", "|---|" + "---|" * (len(SCENES) + 1)]
    for row in rows:
        cells, means = [], []
        for s in SCENES:
            c = per_row.get(row, {}).get(s, {}).get(metric)
            if c is None or c["mean"] is None:
                cells.append("-")
                continue
            means.append(c["mean"])
            cells.append(fmt(c["mean"]) if c["n"] <= 1 else f"{fmt(c['mean'])} ± {fmt(c['std'])}")
        mean = fmt(float(np.mean(means))) if len(means) == len(SCENES) else "-"
        lines.append(f"| {row} | " + " | ".join(cells) + f" | {mean} |")
    if metric == "f1_23":
        for name, ref in REFERENCE.items():
            vals = [ref[window_set].get(s) for s in SCENES]
            mean = fmt(float(np.mean(vals))) if None not in vals else "-"
            lines.append(f"| {name} | " + " | ".join(fmt(v) for v in vals) + f" | {mean} |")
    return "\n".join(lines)
