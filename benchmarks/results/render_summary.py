"""The sim-to-real summary (``docs/results.md``): where the detector stands, what each change contributed
and the "Done when" checks of every recipe family, rendered from the ``benchmarks/sim_to_real.py
--json`` outputs kept in this folder (nothing typed by hand).

    python -m benchmarks.results.render_summary                    # print the three tables
    python -m benchmarks.results.render_summary --write docs/results.md --plot docs/images/sim_to_real.png

``--write`` replaces the text between the lines ``<!-- sim_to_real summary: begin -->`` and
``<!-- sim_to_real summary: end -->`` of the file (atomically; both markers must be there);
``--plot`` also draws the first table as a picture (:func:`plot_standing`).

Every figure is group match F1 at T = 2/3 on the windows with a labelled group,
leave-one-scene-out over the three UCY scenes, the mean over a row's training seeds. Which
JSON and row each line reads is fixed in :data:`STANDING`, :data:`CHANGES` and
:data:`FAMILIES` below; a change is always set against a reference measured on the same
machine and simulated data (the JSONs of log E1-E17 were made on an earlier machine, those of
E18 on with the simulated sequences generated again; the same recipe scores .850 there and
.834 here, ``sim_to_real_ppw_rerun.json``).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from groupdet.fileio import atomic_write_text
from groupdet.loso import REFERENCE, fmt, mean_table, summarize

from ..sim_to_real import done_checks
from . import render_table

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- sim_to_real summary: begin -->", "<!-- sim_to_real summary: end -->"
SCENES = ("zara01", "zara02", "students03")
GROUND = " +ground"


@dataclass(frozen=True)
class Reading:
    """One row of one JSON: ``file`` (a name in this folder), ``row`` (a name of its summary,
    ``... +ground`` for the checkpoints read with the ground-plane symmetry) and, optionally,
    ``seeds``, the training seeds to average (from the JSON's runs; default: every seed the
    JSON has, its summary)."""

    file: str
    row: str
    seeds: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Pool:
    """Several readings of one recipe pooled: per scene, the mean over all their seeds (each
    reading weighted by its number of seeds), e.g. seeds 0-2 of one JSON and 3-8 of another."""

    readings: tuple[Reading, ...]


@dataclass(frozen=True)
class Line:
    """A line of the standing table: ``label`` in words, ``log`` the experiment."""

    label: str
    log: str
    reading: Reading


@dataclass(frozen=True)
class Change:
    """A line of the contributions table: ``reading`` set against ``reference`` (same machine
    and data), ``status`` what became of the change."""

    label: str
    log: str
    reading: Reading
    reference: Reading | Pool
    status: str


@dataclass(frozen=True)
class Family:
    """A recipe family's three checks (``benchmarks/sim_to_real.py``'s ``CHECK_FAMILIES``) read
    from one JSON; check 1 against the tuned baselines of :data:`BASELINES_FROM` (and their
    spacing-adapted readings when ``adapted``) and the published reference."""

    family: str
    log: str
    file: str
    adapted: bool = False


#: The tuned baselines of every table (deterministic: they score the same in every run).
BASELINES_FROM = "sim_to_real_spacing.json"
BASELINES = ("proximity", "coherent", "threshold", "giou")
SPACING = " spacing"

E19 = Reading("sim_to_real_ppw_rerun.json", "prior per-window" + GROUND)
E6 = "sim_to_real_3seeds.json"

#: Where the detector stands (this machine, the shipped recipe and its best readings).
STANDING: tuple[Line, ...] = (
    Line("shipped recipe `prior per-window`, seeds 0-2", "E19", E19),
    Line(
        "shipped recipe, fresh seeds 3-8",
        "E31",
        Reading("sim_to_real_fresh_seeds_e31.json", "prior per-window" + GROUND),
    ),
    Line(
        "blend with `baseline:proximity`, seeds 0-2",
        "E21",
        Reading("sim_to_real_blend.json", "prior per-window + proximity" + GROUND),
    ),
    Line(
        "blend with `baseline:proximity`, fresh seeds 3-8",
        "E31",
        Reading("sim_to_real_fresh_seeds_e31.json", "prior per-window + proximity" + GROUND),
    ),
    Line(
        "spacing adapted at test time (`--spacing`), seeds 0-2",
        "E28a",
        Reading("sim_to_real_spacing.json", "prior per-window spacing" + GROUND),
    ),
    Line(
        "spacing adapted at test time, fresh seeds 3-8",
        "E31",
        Reading("sim_to_real_fresh_seeds_e31.json", "prior per-window spacing" + GROUND),
    ),
    Line(
        "fitted simulated spacing + spacing adapted",
        "E28b",
        Reading("sim_to_real_spacing_fitted.json", "prior per-window spacing" + GROUND),
    ),
    Line(
        "distances scaled in training (`data.augment.scale` 0.3)",
        "E30",
        Reading("sim_to_real_scale_augment.json", "prior per-window scaled" + GROUND),
    ),
    *(
        Line(
            f"`baseline:{b}`, tuned on the training scenes",
            "E21",
            Reading(BASELINES_FROM, f"baseline:{b}"),
        )
        for b in BASELINES
    ),
    *(
        Line(
            f"`baseline:{b}`, tuned, spacing adapted",
            "E28a",
            Reading(BASELINES_FROM, f"baseline:{b}{SPACING}"),
        )
        for b in BASELINES[:3]
    ),
)

_PPW6 = Reading(E6, "prior per-window" + GROUND)
_DEFAULT6 = Reading(E6, "sim+real" + GROUND)
_KEPT, _OPTION, _ABLATION, _NOT, _RETIRED = (
    "in the shipped recipe",
    "option, off by default",
    "paper's ablation",
    "not kept",
    "retired (code: 182d829)",
)

#: What each change contributed: the change's row against the row it changes, both read with
#: the ground-plane symmetry (the way the shipped model reads metric scenes) unless said.
CHANGES: tuple[Change, ...] = (
    Change(
        "affinity prior 0.05 (`optim.affinity_prior`)",
        "E8",
        Reading(E6, "prior" + GROUND),
        _DEFAULT6,
        _KEPT,
    ),
    Change(
        "per-window BCE (`loss.per_window`)",
        "E6",
        Reading(E6, "per-window" + GROUND),
        _DEFAULT6,
        _KEPT,
    ),
    Change("both: the shipped recipe `prior per-window`", "E10", _PPW6, _DEFAULT6, _KEPT),
    Change(
        "ground-plane symmetry at inference (against as trained)",
        "E10",
        _PPW6,
        Reading(E6, "prior per-window"),
        _KEPT,
    ),
    Change(
        "simulated crowds added to the real scenes",
        "E10",
        _PPW6,
        Reading(E6, "real prior per-window" + GROUND),
        _KEPT,
    ),
    Change(
        "no track: key-frame box only (`no_motion`)",
        "E12",
        Reading(E6, "prior per-window no_motion" + GROUND),
        _PPW6,
        _ABLATION,
    ),
    Change(
        "no feature distance D_E (`no_euclidean`)",
        "E12",
        Reading(E6, "prior per-window no_euclidean" + GROUND),
        _PPW6,
        _ABLATION,
    ),
    Change(
        "GAT instead of the graph transformer (`gat`)",
        "E12",
        Reading(E6, "prior per-window gat" + GROUND),
        _PPW6,
        _ABLATION,
    ),
    Change(
        "no residual (`no_residual`)",
        "E12",
        Reading(E6, "prior per-window no_residual" + GROUND),
        _PPW6,
        _ABLATION,
    ),
    Change(
        "pair statistics as edge inputs (`model.pair_features`)",
        "E13",
        Reading(E6, "prior per-window pairs" + GROUND),
        _PPW6,
        _RETIRED,
    ),
    Change(
        "scene-invariant motion node input (`model.node_input`)",
        "E13",
        Reading(E6, "prior per-window motion" + GROUND),
        _PPW6,
        _RETIRED,
    ),
    Change(
        "64 domain-randomised simulated sequences instead of 16",
        "E10",
        Reading(E6, "dr+real prior per-window" + GROUND),
        _PPW6,
        _RETIRED,
    ),
    Change(
        "the paper's 50 epochs instead of 25",
        "E14",
        Reading(E6, "prior per-window 50" + GROUND),
        _PPW6,
        _NOT,
    ),
    Change(
        "the paper's size, 5 layers x 8 heads (seeds 0-1)",
        "E15",
        Reading("sim_to_real_paper_size.json", "prior per-window paper-size" + GROUND),
        Reading(E6, "prior per-window" + GROUND, seeds=(0, 1)),
        _NOT,
    ),
    Change(
        "validation on real blocks instead of simulated sequences",
        "E16",
        Reading(E6, "prior per-window real-val" + GROUND),
        _PPW6,
        _RETIRED,
    ),
    Change(
        "deep ensemble of three seeds (against its nine members)",
        "E17",
        Reading(E6, "prior per-window x3" + GROUND),
        Pool((_PPW6, Reading("sim_to_real_fresh_seeds.json", "prior per-window" + GROUND))),
        _OPTION,
    ),
    Change(
        "linkage cut chosen on `--val` (seeds 0-8)",
        "E18",
        Reading("sim_to_real_cut.json", "prior per-window cut" + GROUND),
        Reading("sim_to_real_cut.json", "prior per-window" + GROUND),
        _OPTION,
    ),
    Change(
        "weight averaging (`optim.weight_ema` 0.998)",
        "E19",
        Reading("sim_to_real_ema.json", "prior per-window ema" + GROUND),
        E19,
        _RETIRED,
    ),
    Change(
        "simulated pretraining, then real fine-tuning",
        "E20",
        Reading("sim_to_real_finetune.json", "prior per-window finetune" + GROUND),
        E19,
        _RETIRED,
    ),
    Change(
        "blend with `baseline:proximity`",
        "E21",
        Reading("sim_to_real_blend.json", "prior per-window + proximity" + GROUND),
        Reading("sim_to_real_blend.json", "prior per-window" + GROUND),
        _OPTION,
    ),
    Change(
        "blend with `baseline:threshold`",
        "E21",
        Reading("sim_to_real_blend.json", "prior per-window + threshold" + GROUND),
        Reading("sim_to_real_blend.json", "prior per-window" + GROUND),
        _OPTION,
    ),
    Change(
        "pair statistics with the linkage rule",
        "E22",
        Reading("sim_to_real_pairs_linkage.json", "prior per-window pairs linkage" + GROUND),
        E19,
        _RETIRED,
    ),
    Change(
        "track distance over shared frames (`model.distance_frames`)",
        "E23",
        Reading("sim_to_real_shared_frames.json", "prior per-window shared" + GROUND),
        E19,
        _RETIRED,
    ),
    Change(
        "constant learning rate (`optim.lr_patience` 1000)",
        "E26",
        Reading("sim_to_real_constant_rate.json", "prior per-window constant" + GROUND),
        E19,
        _OPTION,
    ),
    Change(
        "simulated group spacing fitted per fold (`simcrowd calibrate`)",
        "E27",
        Reading("sim_to_real_fitted_spacing.json", "prior per-window" + GROUND),
        E19,
        _OPTION,
    ),
    Change(
        "spacing adapted at test time (`groupdet eval --spacing`)",
        "E28a",
        Reading("sim_to_real_spacing.json", "prior per-window spacing" + GROUND),
        Reading("sim_to_real_spacing.json", "prior per-window" + GROUND),
        _OPTION,
    ),
    Change(
        "fitted spacing and spacing adapted at test time",
        "E28b",
        Reading("sim_to_real_spacing_fitted.json", "prior per-window spacing" + GROUND),
        E19,
        _OPTION,
    ),
    Change(
        "distances scaled in training (`data.augment.scale` 0.3)",
        "E30",
        Reading("sim_to_real_scale_augment.json", "prior per-window scaled" + GROUND),
        E19,
        _RETIRED,
    ),
)

#: Every family whose three rows were run, and the JSON that has them.
FAMILIES: tuple[Family, ...] = (
    Family("default recipe", "E6", E6),
    Family("prior", "E8", E6),
    Family("prior per-window", "E10", E6),
    Family("prior per-window, randomised sim", "E10", E6),
    Family("prior per-window, 50 epochs", "E14", E6),
    Family("prior per-window, real validation blocks", "E16", E6),
    Family("prior per-window, weight averaging", "E19", "sim_to_real_ema.json"),
    Family(
        "prior per-window, simulated pretraining + real fine-tuning",
        "E20",
        "sim_to_real_finetune.json",
    ),
    Family("prior per-window, D over shared frames", "E23", "sim_to_real_shared_frames.json"),
    Family("prior per-window, constant rate", "E26", "sim_to_real_constant_rate.json"),
    Family("prior per-window", "E27 (fitted spacing)", "sim_to_real_fitted_spacing.json"),
    Family("prior per-window", "E28a (rerun here)", "sim_to_real_spacing.json"),
    Family(
        "prior per-window, spacing adapted at test time",
        "E28a",
        "sim_to_real_spacing.json",
        adapted=True,
    ),
    Family(
        "prior per-window, spacing adapted at test time",
        "E28b (fitted)",
        "sim_to_real_spacing_fitted.json",
        adapted=True,
    ),
    Family(
        "prior per-window, distances scaled in training", "E30", "sim_to_real_scale_augment.json"
    ),
)


class Results:
    """The JSONs of a folder, loaded once each; :meth:`means` reads a :class:`Reading`."""

    def __init__(self, folder: Path = HERE):
        self.folder = Path(folder)
        self._cache: dict[str, dict[str, Any]] = {}

    def report(self, name: str) -> dict[str, Any]:
        if name not in self._cache:
            path = self.folder / name
            try:
                self._cache[name] = json.loads(path.read_text())
            except (OSError, ValueError) as exc:
                raise ValueError(f"{path}: {exc}") from exc
        return self._cache[name]

    def seeds(self, r: Reading) -> tuple[int, ...]:
        return (
            tuple(r.seeds)
            if r.seeds is not None
            else tuple(self.report(r.file)["protocol"]["seeds"])
        )

    def means(self, r: Reading | Pool) -> dict[str, float]:
        """``{scene: mean F1@2/3}`` over the reading's seeds (windows with a labelled group).

        Raises:
            ValueError: the file or row is missing, or a scene has no cell (named).
        """
        if isinstance(r, Pool):
            parts = [(len(self.seeds(x)), self.means(x)) for x in r.readings]
            total = sum(n for n, _ in parts)
            return {s: sum(n * m[s] for n, m in parts) / total for s in SCENES}
        report = self.report(r.file)
        if r.seeds is None:
            summary, n = report["summary"], None
        else:  # the benchmark's own summary of the picked seeds' runs; every seed must be there
            summary = summarize([run for run in report["runs"] if run["seed"] in r.seeds], [])
            n = len(r.seeds)
        per = summary["with_groups"].get(r.row)
        if per is None and r.seeds is None:
            raise ValueError(f"{self.folder / r.file}: no row {r.row!r} in its summary")
        out = {
            s: c["f1_23"]["mean"]
            for s, c in (per or {}).items()
            if c["f1_23"]["mean"] is not None and (n is None or c["f1_23"]["n"] == n)
        }
        missing = [s for s in SCENES if s not in out]
        if missing:
            raise ValueError(
                f"{self.folder / r.file}: row {r.row!r}"
                + (f" seeds {list(r.seeds)}" if r.seeds is not None else "")
                + f" has no score on {', '.join(missing)}"
            )
        return out


def spreads(res: Results, r: Reading) -> dict[str, float]:
    """``{scene: std over seeds}`` of a summary reading (0 for a baseline, one value per scene)."""
    if r.seeds is not None:
        raise ValueError(
            f"{r.file}: row {r.row!r}: spreads are read from the summary, not from picked seeds"
        )
    per = res.report(r.file)["summary"]["with_groups"][r.row]
    return {s: float(per[s]["f1_23"]["std"] or 0.0) for s in SCENES}


def plot_standing(
    res: Results, path: str | Path, lines: Sequence[Line] = STANDING, dpi: int = 110
) -> Path:
    """The standing table as a picture: per scene and for the mean, one bar per learned reading
    (its mean over seeds, the whisker one standard deviation), a solid line at the best tuned
    baseline and a dotted one at the best spacing-adapted baseline. PNG, written atomically.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from groupdet.fileio import atomic_path

    learned = [ln for ln in lines if not ln.reading.row.startswith("baseline:")]
    plain = [
        ln
        for ln in lines
        if ln.reading.row.startswith("baseline:") and not ln.reading.row.endswith(SPACING)
    ]
    adapted = [
        ln
        for ln in lines
        if ln.reading.row.startswith("baseline:") and ln.reading.row.endswith(SPACING)
    ]
    columns = [*SCENES, "mean"]

    def with_mean(m: Mapping[str, float]) -> list[float]:
        return [m[s] for s in SCENES] + [float(np.mean([m[s] for s in SCENES]))]

    fig, ax = plt.subplots(figsize=(10, 6.2))
    width = 0.8 / max(1, len(learned))
    colours = plt.get_cmap("tab10").colors
    for j, ln in enumerate(learned):
        m = with_mean(res.means(ln.reading))
        sd = spreads(res, ln.reading)
        err = [sd[s] for s in SCENES] + [0.0]
        x = np.arange(len(columns)) - 0.4 + width * (j + 0.5)
        ax.bar(
            x,
            m,
            width * 0.92,
            yerr=err,
            capsize=2,
            color=colours[j % len(colours)],
            label=f"{ln.label.replace('`', '')} ({ln.log})",
        )
    bests = {}
    for group, style, what in (
        (plain, "-", "best tuned baseline"),
        (adapted, ":", "best tuned baseline, spacing adapted"),
    ):
        if not group:
            continue
        rows = [
            (
                ln.reading.row.removeprefix("baseline:").removesuffix(SPACING),
                with_mean(res.means(ln.reading)),
            )
            for ln in group
        ]
        bests[style] = [max(rows, key=lambda r: r[1][i]) for i in range(len(columns))]
        for i, (_name, vals) in enumerate(bests[style]):
            ax.hlines(
                vals[i],
                i - 0.45,
                i + 0.45,
                colors="black",
                linestyles=style,
                lw=1.6,
                zorder=3,
                label=what if i == 0 else None,
            )
    for i in range(len(columns)):
        # The two lines' names, the upper one above its line and the lower one below.
        marks = sorted(((b[i][1][i], b[i][0], style) for style, b in bests.items()), reverse=True)
        for rank, (v, name, style) in enumerate(marks):
            ax.annotate(
                name + (" (adapted)" if style == ":" else ""),
                (i + 0.45, v),
                xytext=(2, 2 if rank == 0 else -2),
                textcoords="offset points",
                fontsize=7,
                va="bottom" if rank == 0 else "top",
            )
    ax.set_xticks(np.arange(len(columns)), columns)
    drawn = [v for ln in lines for v in with_mean(res.means(ln.reading))]
    ax.set_ylim(max(0.0, np.floor((min(drawn) - 0.05) * 20) / 20), min(1.0, max(drawn) + 0.03))
    ax.set_ylabel("group match F1 at T = 2/3")
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(
        "Leave-one-scene-out on the UCY scenes, windows with a labelled group\n"
        "bars: mean over training seeds, whisker: one standard deviation",
        fontsize=10,
    )
    ax.set_xlim(-0.5, len(columns) - 0.5 + 0.45)  # room for the last column's line names
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, frameon=False)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return path


def _f(v: float) -> str:
    return fmt(v)


def _d(v: float) -> str:
    return ("+" if v >= 0 else "-") + f"{abs(v):.3f}".lstrip("0")


def standing_table(res: Results, lines: Sequence[Line] = STANDING) -> str:
    """Rows x scenes and mean; the best figure of each column in bold."""
    rows = [(ln, res.means(ln.reading)) for ln in lines]
    best = {s: max(m[s] for _, m in rows) for s in SCENES}
    best_mean = max(float(np.mean(list(m.values()))) for _, m in rows)
    out = [
        "| detector | log | seeds | " + " | ".join(SCENES) + " | mean |",
        "|---|---|---|" + "---|" * (len(SCENES) + 1),
    ]
    for ln, m in rows:
        mean = float(np.mean([m[s] for s in SCENES]))
        cells = [f"**{_f(m[s])}**" if m[s] == best[s] else _f(m[s]) for s in SCENES]
        seeds = res.seeds(ln.reading) if not ln.reading.row.startswith("baseline:") else ()
        seed_text = f"{min(seeds)}-{max(seeds)}" if seeds else "-"
        out.append(
            f"| {ln.label} | {ln.log} | {seed_text} | "
            + " | ".join(cells)
            + f" | {'**' + _f(mean) + '**' if mean == best_mean else _f(mean)} |"
        )
    return "\n".join(out)


def changes_table(res: Results, changes: Sequence[Change] = CHANGES) -> str:
    """Per change: the difference from its reference per scene and on the mean, and the mean."""
    out = [
        "| change | log | Δ " + " | Δ ".join(SCENES) + " | Δ mean | mean | became |",
        "|---|---|" + "---|" * (len(SCENES) + 3),
    ]
    for c in changes:
        a, b = res.means(c.reading), res.means(c.reference)
        deltas = [a[s] - b[s] for s in SCENES]
        mean = float(np.mean([a[s] for s in SCENES]))
        out.append(
            f"| {c.label} | {c.log} | "
            + " | ".join(_d(d) for d in deltas)
            + f" | {_d(float(np.mean(deltas)))} | {_f(mean)} | {c.status} |"
        )
    return "\n".join(out)


def family_table(res: Results, families: Sequence[Family] = FAMILIES) -> str:
    """Each family's three checks (``benchmarks.sim_to_real.done_checks``), with the figures they turn on."""
    base_report = res.report(BASELINES_FROM)
    base_table = mean_table(base_report["summary"])
    out = [
        "| family | log | 1. beats every baseline (+ground) | 2. sim + real > real only | 3. sim only ≥ 95 % of real only |",
        "|---|---|---|---|---|",
    ]
    for fam in families:
        report = res.report(fam.file)
        # The family's rows as the JSON recorded them (retired families included).
        rows = report["protocol"]["chosen_where"]["check_families"][fam.family]
        table = dict(mean_table(report["summary"]))
        names = [f"baseline:{b}" for b in BASELINES] + (
            [f"baseline:{b}{SPACING}" for b in BASELINES] if fam.adapted else []
        )
        for name in names:
            table[name] = base_table[name]
        rivals = names + list(REFERENCE)
        missing = [
            r
            for r in (rows["detector"], rows["sim+real"], rows["real"], rows["sim"])
            if not all(s in table.get(r, {}) for s in SCENES)
        ]
        if missing:
            raise ValueError(f"{res.folder / fam.file}: family {fam.family!r} lacks rows {missing}")
        checks = done_checks(table, rivals, rows=rows)
        word = ["PASS" if c["passed"] else "FAIL" for c in checks]
        det = table[rows["detector"]]
        worst = []
        for s in SCENES:
            rival = max(rivals, key=lambda n: table[n].get(s, -1.0))
            if det[s] <= table[rival][s]:
                worst.append(
                    f"{s} {_f(det[s])} < {_f(table[rival][s])} {rival.removeprefix('baseline:')}"
                )
        ratio = lambda a, b: (
            " / ".join(f"{100 * table[a][s] / table[b][s]:.1f}" for s in SCENES) + " %"
        )
        first = word[0] + (": " + "; ".join(worst) if worst else "")
        out.append(
            f"| {fam.family} | {fam.log} | {first} | {word[1]}: {ratio(rows['sim+real'], rows['real'])} | "
            f"{word[2]}: {ratio(rows['sim'], rows['real'])} |"
        )
    return "\n".join(out)


def render(res: Results) -> str:
    """The markdown block: the three tables, each with the line that says what it reads."""
    return "\n".join(
        [
            "Where the detector stands (this machine's runs; the best figure of each column in bold):",
            "",
            standing_table(res),
            "",
            "What each change contributed: its figure minus its reference's, measured on the same machine and "
            "simulated data, both read with the ground-plane symmetry unless the line says otherwise "
            "(references: E1-E17 the earlier machine's `prior per-window` or default recipe, E18 on "
            "this machine's; `became`: what the project did with it):",
            "",
            changes_table(res),
            "",
            'The sim-to-real "Done when" checks for every recipe family run (check 1 against the four tuned '
            "baselines, their spacing-adapted readings for the adapted families, and the published threshold "
            "reference; checks 2 and 3 as trained, per scene zara01 / zara02 / students03):",
            "",
            family_table(res),
        ]
    )


def replace_block(text: str, block: str, where: str) -> str:
    """``text`` with the lines between this block's markers replaced by ``block``
    (``render_table.replace_block``)."""
    return render_table.replace_block(text, block, where, BEGIN, END)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--results",
        metavar="DIR",
        default=str(HERE),
        help="the folder of sim_to_real JSONs (default: this script's)",
    )
    ap.add_argument(
        "--write", metavar="FILE", help="replace the marked block of FILE (e.g. docs/results.md)"
    )
    ap.add_argument(
        "--plot",
        metavar="PNG",
        help="also draw the standing table (e.g. docs/images/sim_to_real.png)",
    )
    args = ap.parse_args(argv)

    if not Path(args.results).is_dir():
        print(f"render_summary.py: error: --results {args.results}: not a folder", file=sys.stderr)
        return 2
    if args.plot and (
        not args.plot.endswith(".png") or not Path(args.plot).resolve().parent.is_dir()
    ):
        print(
            f"render_summary.py: error: --plot {args.plot}: expected a .png path in an existing folder",
            file=sys.stderr,
        )
        return 2
    if args.write:
        try:
            text = Path(args.write).read_text()
            replace_block(text, "", args.write)
        except (OSError, ValueError) as exc:
            print(f"render_summary.py: error: --write {exc}", file=sys.stderr)
            return 2
    res = Results(Path(args.results))
    try:  # the picture first: if it cannot be drawn, nothing is written
        block = render(res)
        drawn = plot_standing(res, args.plot) if args.plot else None
    except (KeyError, ValueError) as exc:
        print(f"render_summary.py: error: {exc}", file=sys.stderr)
        return 2
    if args.write:
        atomic_write_text(Path(args.write), replace_block(text, block, args.write))
        print(f"wrote the summary into {args.write}")
    else:
        print(block)
    if drawn is not None:
        print(f"drew {drawn}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
