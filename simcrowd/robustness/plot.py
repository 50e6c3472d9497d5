"""Degradation curves as pictures: one PNG per metric, a panel per axis, a line per model.

In each panel the x axis runs over the axis' levels, evenly spaced and labelled with their
values (levels such as ``null`` for "never" or factors 1, 5, 20, 100 read better that way
than on a linear scale), the clean level at the left; its label is the axis' unit. The y axis
is the metric in percent (0 - 100, the same in every panel). Each model's line is the mean
over seeds; its band is a bootstrap 95 % interval of that mean (the seeds resampled with
replacement :data:`BOOTSTRAP` times, percentiles 2.5 and 97.5, from a generator seeded with
:data:`BAND_SEED`, so the pictures are reproducible). matplotlib's Agg backend, no display.
"""

from __future__ import annotations

import math
import os
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["BOOTSTRAP", "BAND_SEED", "bootstrap_band", "metric_slug", "plot_metric", "plot_all"]

BOOTSTRAP = 2000
BAND_SEED = 20240610


def bootstrap_band(
    values: Sequence[float], rng: np.random.Generator, n: int = BOOTSTRAP
) -> tuple[float, float]:
    """The 95 % bootstrap interval of the mean of ``values`` (undefined ones left out);
    ``(v, v)`` for a single value, ``(nan, nan)`` for none."""
    v = np.asarray([x for x in values if x is not None and not math.isnan(x)], np.float64)
    if v.size == 0:
        return (math.nan, math.nan)
    if v.size == 1:
        return (float(v[0]), float(v[0]))
    means = v[rng.integers(0, v.size, size=(n, v.size))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return (float(lo), float(hi))


def metric_slug(metric: str) -> str:
    """A file name for a metric: ``F1_T2/3`` -> ``F1_T2-3``, ``AP_G5+`` -> ``AP_G5plus``."""
    return metric.replace("/", "-").replace("+", "plus")


def _tick(v: Any) -> str:
    if v is None:
        return "never"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def plot_metric(
    rows: Sequence[dict],
    axes: Sequence[dict],
    models: Sequence[str],
    metric: str,
    label: str,
    path: str | os.PathLike,
    title: str = "",
    dpi: int = 72,
) -> Path:
    """Draw one metric's curves to ``path`` (a PNG, written atomically).

    Args:
        rows: long-format rows (``model, axis, level, seed, metric, value``).
        axes: the plan's axes as dicts (``name, description, unit, levels``), panel order.
        models: line order (colours follow it).
        metric: the metric to draw; label: its long name (the y label and the title).
        title: a second title line (the plan, the scenario, the seeds).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from groupdet.fileio import atomic_path

    values: dict[tuple[str, str, int], list] = {}
    for r in rows:
        if r["metric"] == metric:
            values.setdefault((r["model"], r["axis"], int(r["level"])), []).append(r["value"])
    n = len(axes)
    cols = min(4, n + 1)  # one spare panel holds the legend
    nrows = math.ceil((n + 1) / cols)
    fig, grid = plt.subplots(
        nrows, cols, figsize=(4.0 * cols, 3.3 * nrows + 0.9), squeeze=False, sharey=True
    )
    colours = plt.get_cmap("tab10").colors
    rng = np.random.default_rng(BAND_SEED)
    for k, ax in enumerate(grid.flat):
        if k >= n:
            ax.axis("off")
            continue
        a = axes[k]
        x = np.arange(len(a["levels"]))
        for j, model in enumerate(models):
            seeds = [values.get((model, a["name"], i), []) for i in range(len(x))]
            mean = np.array(
                [
                    np.nanmean([v for v in s if v is not None])
                    if any(v is not None for v in s)
                    else np.nan
                    for s in seeds
                ]
            )
            band = np.array([bootstrap_band(s, rng) for s in seeds])
            c = colours[j % len(colours)]
            ax.plot(x, 100 * mean, "-o", color=c, lw=1.8, ms=3.5, label=model)
            ax.fill_between(x, 100 * band[:, 0], 100 * band[:, 1], color=c, alpha=0.18, lw=0)
        ax.set_xticks(x, [_tick(v) for v in a["levels"]])
        ax.set_xlim(-0.25, len(x) - 0.75)
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
        ax.set_title("\n".join(textwrap.wrap(a["description"], 40)), fontsize=10)
        ax.set_xlabel("\n".join(textwrap.wrap(a["unit"], 45)), fontsize=9)
        if k % cols == 0:
            ax.set_ylabel(f"{metric} (%)")
    handles, names = grid.flat[0].get_legend_handles_labels()
    grid.flat[n].legend(
        handles,
        names,
        loc="center",
        title="model (line: mean over seeds,\nband: bootstrap 95 % of the mean)",
        fontsize=10,
        title_fontsize=9,
        frameon=False,
    )
    head = f"{label}: higher is better; severity grows to the right (clean level at the left)"
    fig.suptitle(head + (f"\n{title}" if title else ""), fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.97 if not title else 0.96))
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return path


def plot_all(
    rows: Sequence[dict],
    plan: dict,
    models: Sequence[str],
    labels: dict[str, str],
    folder: str | os.PathLike,
) -> list[Path]:
    """One PNG per metric of ``labels`` into ``folder`` (created): ``<metric slug>.png``.

    Args:
        plan: :meth:`StressPlan.to_dict` (axes, scenario, duration, seeds).
        labels: ``{metric: long name}`` (:data:`simcrowd.robustness.run.METRIC_LABELS`).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    seeds = plan["seeds"]
    title = (
        f"plan '{plan['name']}': scenario {plan['scenario']}, {plan['duration']:g} s per cell, "
        f"{len(seeds)} seed{'s' if len(seeds) != 1 else ''}, base noise '{plan['noise']}'"
    )
    return [
        plot_metric(rows, plan["axes"], models, m, lab, folder / f"{metric_slug(m)}.png", title)
        for m, lab in labels.items()
    ]
