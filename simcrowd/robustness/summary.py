"""Degradation curves condensed: pure functions of the long-format result rows.

For a model, an axis and a metric, the **curve** is the metric's mean over seeds at each
level (levels in plan order, the clean one first; a seed whose value is undefined, None or
NaN, is left out of the mean; a level with no defined value is NaN). From it:

* **AUC**: the normalised area under the curve, the mean of the curve over its levels (NaN
  levels left out); in [0, 1] like the metric, 1 = perfect at every severity.
* **relative drop**: ``(clean - harshest) / clean``, the fraction of the clean score lost at
  the last level (NaN when the clean score is 0 or undefined); negative when it rose.
* **relative error score** (in the spirit of ImageNet-C's mCE): for each axis the model's
  summed error ``sum over non-clean levels of (1 - curve)`` divided by the reference model's
  (the first ``--model``), averaged over the axes where the reference's sum is defined and
  above zero, times 100. The reference scores 100; lower is better (less error under
  degradation); a model at 50 makes half the reference's errors.

:func:`summarize` gathers them for every model and metric; :func:`markdown_tables` prints
the headline ones.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = [
    "seed_means",
    "curve",
    "auc",
    "relative_drop",
    "summed_error",
    "relative_score",
    "summarize",
    "markdown_tables",
]

HEADLINE = ("mAP", "F1_T2/3")
"""Metrics the printed table shows."""


def _defined(v: Any) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def _mean(values: Iterable[Any]) -> float:
    vals = [float(v) for v in values if _defined(v)]
    return sum(vals) / len(vals) if vals else math.nan


def seed_means(rows: Iterable[dict]) -> dict[tuple[str, str, str], dict[int, float]]:
    """``{(model, axis, metric): {level: mean over seeds}}`` of long-format rows
    (``model, axis, level, seed, metric, value``)."""
    acc: dict[tuple[str, str, str], dict[int, list]] = {}
    for r in rows:
        acc.setdefault((r["model"], r["axis"], r["metric"]), {}).setdefault(
            int(r["level"]), []
        ).append(r["value"])
    return {k: {lvl: _mean(v) for lvl, v in sorted(levels.items())} for k, levels in acc.items()}


def curve(rows: Iterable[dict], model: str, axis: str, metric: str) -> list[float]:
    """The curve (mean over seeds per level, in level order) of one model, axis and metric."""
    return list(
        seed_means(
            r for r in rows if r["model"] == model and r["axis"] == axis and r["metric"] == metric
        )
        .get((model, axis, metric), {})
        .values()
    )


def auc(curve: Sequence[float]) -> float:
    """Normalised area under a curve: the mean over its levels (NaN levels left out)."""
    return _mean(curve)


def relative_drop(curve: Sequence[float]) -> float:
    """``(curve[0] - curve[-1]) / curve[0]``; NaN for an undefined or zero clean value."""
    if len(curve) < 2 or not (_defined(curve[0]) and _defined(curve[-1])) or curve[0] == 0:
        return math.nan
    return (curve[0] - curve[-1]) / curve[0]


def summed_error(curve: Sequence[float]) -> float:
    """``sum(1 - v for v in curve[1:])``: the error over the non-clean levels (NaN if any is)."""
    rest = list(curve[1:])
    if not rest or not all(_defined(v) for v in rest):
        return math.nan
    return sum(1.0 - v for v in rest)


def relative_score(
    curves: dict[str, Sequence[float]], reference: dict[str, Sequence[float]]
) -> float:
    """100 x the mean over axes of ``summed_error(model) / summed_error(reference)``.

    Args:
        curves, reference: ``{axis: curve}`` of the model and of the reference model.

    Axes where either summed error is undefined, or the reference's is 0, are left out;
    NaN when none is left.
    """
    ratios = []
    for axis, c in curves.items():
        e, r = summed_error(c), summed_error(reference.get(axis, ()))
        if _defined(e) and _defined(r) and r > 0:
            ratios.append(e / r)
    return 100.0 * sum(ratios) / len(ratios) if ratios else math.nan


def _json(v: float) -> float | None:
    return None if not _defined(v) else float(v)


def summarize(
    rows: Sequence[dict], models: Sequence[str], axes: Sequence[str], metrics: Sequence[str]
) -> dict:
    """Every model's summary for every metric.

    Returns:
        ``{"reference": models[0], "axes": [...], "metrics": {metric: {model: {"clean":
        mean over axes of the clean level, "auc": {axis: AUC}, "mean_auc": mean over axes,
        "drop": {axis: relative drop}, "worst_axis": axis of the largest drop, "score":
        relative error score}}}}``; undefined numbers are None.
    """
    means = seed_means(rows)
    out: dict[str, Any] = {
        "reference": models[0] if models else None,
        "axes": list(axes),
        "metrics": {},
    }
    for metric in metrics:
        per_model: dict[str, Any] = {}
        curves = {
            m: {a: list(means.get((m, a, metric), {}).values()) for a in axes} for m in models
        }
        for m in models:
            cs = curves[m]
            drops = {a: relative_drop(cs[a]) for a in axes}
            defined = {a: d for a, d in drops.items() if _defined(d)}
            per_model[m] = {
                "clean": _json(_mean(c[0] for c in cs.values() if c)),
                "auc": {a: _json(auc(cs[a])) for a in axes},
                "mean_auc": _json(_mean(auc(cs[a]) for a in axes)),
                "drop": {a: _json(d) for a, d in drops.items()},
                "worst_axis": max(defined, key=lambda a: (defined[a], a)) if defined else None,
                "score": _json(relative_score(cs, curves[models[0]])),
            }
        out["metrics"][metric] = per_model
    return out


def _pct(v: Any) -> str:
    return "-" if not _defined(v) else f"{100 * v:.1f}"


def markdown_tables(
    summary: dict, metrics: Sequence[str] = HEADLINE, labels: dict[str, str] | None = None
) -> str:
    """Markdown tables: per model the clean score, the mean AUC and the relative error
    score of each headline metric; then, per headline metric, each model's relative drop per axis."""
    labels = labels or {}
    metrics = [m for m in metrics if m in summary["metrics"]]
    if not metrics:
        return ""
    models = list(summary["metrics"][metrics[0]])
    ref = summary["reference"]
    head = ["model"]
    for m in metrics:
        head += [
            f"{m} clean (%)",
            f"{m} mean AUC (%)",
            f"{m} error vs ref (ref = 100, lower is better)",
        ]
    head.append(f"worst axis ({metrics[0]})")
    lines = [
        "| " + " | ".join(head) + " |",
        "|" + "|".join(["---"] + ["---:"] * (len(head) - 2) + ["---"]) + "|",
    ]
    for model in models:
        cells = [f"`{model}`" + (" (ref)" if model == ref else "")]
        for m in metrics:
            s = summary["metrics"][m][model]
            cells += [
                _pct(s["clean"]),
                _pct(s["mean_auc"]),
                "-" if s["score"] is None else f"{s['score']:.1f}",
            ]
        worst = summary["metrics"][metrics[0]][model]["worst_axis"]
        cells.append(worst or "-")
        lines.append("| " + " | ".join(cells) + " |")
    for metric in metrics:
        lines += [
            "",
            f"Relative drop of {labels.get(metric, metric)} at the harshest level (% of the clean score lost):",
            "",
        ]
        lines.append("| axis | " + " | ".join(f"`{m}`" for m in models) + " |")
        lines.append("|---|" + "|".join("---:" for _ in models) + "|")
        for axis in summary["axes"]:
            lines.append(
                f"| {axis} | "
                + " | ".join(_pct(summary["metrics"][metric][m]["drop"][axis]) for m in models)
                + " |"
            )
    return "\n".join(lines)
