"""Sim-to-real, leave-one-scene-out: does training on simulated crowds make the learned
detector the best group detector on real scenes?

    python -m benchmarks.sim_to_real --json OUT [--workers N] [--seeds 0,1,2] [--rows NAME,...]
        [--sim SPEC[@WEIGHT] ...] [--val SPEC ...] [--epochs N] [--runs DIR] [--quick]

Protocol: ``groupdet.loso`` (the three bundled UCY scenes take turns as the test scene; a
run trains on sources that never hold it, chooses its epoch and k rule on ``--val``, held-out
simulated sequences, and is then scored once on the held-out scene; the baselines' parameters
are chosen on the two training scenes). "real" training data = the two UCY scenes other than
the held-out one; "sim" = the ``--sim`` specs (``SPEC@WEIGHT`` draws ``WEIGHT x`` that set's
windows per epoch; ``{held_out}`` in a spec names data made for each fold). Scored: group
match F1 at T = 2/3 and T = 1, G-MITRE F1, pairwise F1 and ARI, on the windows with a
labelled group (the headline) and on all windows.

What is chosen where (nothing on the held-out scene): the **epoch** (the best checkpoint),
the **k rule** (each of ``groupdet.checkpoint.K_MODES``) and the learning-rate drops on the
``--val`` windows (``groupdet.train``); a ``--val`` spec naming a UCY scene (or a copy of
one) is refused. Without ``--val``: a constant learning rate, the last epoch and the k rule
fixed before any run (the row's ``selection.k``, else :data:`A_PRIORI_K_MODE`). Every other
setting is the row's recipe, fixed in this file before the runs.

**Rows** (:data:`ROWS`): a row is a recipe plus overrides, ``(name, recipe, overrides,
data)``: ``recipe`` names a recipe file (``benchmarks.recipes.RECIPES``: ``recipes/shipped.yaml``,
``recipes/prior-per-window.yaml``, ``recipes/paper.yaml``), ``overrides`` are ``key.path=value`` strings as ``groupdet train
--set`` reads them (``docs/recipes.md``), ``data`` is one of
:data:`DATA_KINDS`; the benchmark supplies the data sources of each fold and the seed.
Rows of :data:`READINGS` train nothing: they read a row's runs as an ensemble of seeds, at
a linkage cut chosen on ``--val``, blended with a tuned baseline, or with the held-out
scene's spacing adapted at test time.

**The "Done when" checks** use fixed rows per recipe family (:data:`CHECK_FAMILIES`): the
family's sim + real row read with the ground-plane symmetry is its learned detector, and its
sim + real, real-only and sim-only rows are compared.

Runs: ``RUNS/ROW/SCENE/seedS/`` holds ``best.pt``, ``last.pt``, ``history.json``,
``run.json`` (the run's settings, written first) and ``done.json`` (the marker, with the
scores). A run with ``best.pt`` and ``done.json`` is skipped on rerun; one with only
``last.pt`` resumes; a run folder made with other settings is an error. A row without real
data trains one run per seed: its cells of the other held-out scenes score that run's
checkpoint (``"trained_in"``). ``--workers N`` runs N cells in parallel processes, each with
one torch / BLAS thread; they exit when the script is killed.

Output: ``--json OUT`` (every run's scores, choices, settings and timings; per row and
scene the mean, std (ddof 1), min and max over seeds; the baselines' chosen parameters;
the checks), and on stdout the markdown tables and the checks as PASS / FAIL lines.
``--quick``: plumbing only (1 seed, 1 epoch, a tiny model, a few windows, 2 values per grid
axis); its numbers mean nothing.

The recorded runs of ``benchmarks/results/`` include rows of options since retired
(``docs/results.md``, "Retired options"); their JSON stays readable as history.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import concurrent.futures as cf  # noqa: E402
import functools  # noqa: E402
import hashlib  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import multiprocessing  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Mapping, Sequence  # noqa: E402
from dataclasses import asdict, dataclass, replace  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, ClassVar  # noqa: E402

import numpy as np  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from groupdet import __version__  # noqa: E402
from groupdet.baselines import BASELINES, TUNING_GRIDS  # noqa: E402
from groupdet.blend import BLEND_PREFIX  # noqa: E402
from groupdet.datasets.spec import parse_data_spec, parse_weighted_spec  # noqa: E402
from groupdet.environment import software  # noqa: E402
from groupdet.errors import GroupdetError, did_you_mean  # noqa: E402
from groupdet.fileio import atomic_write_text, check_output_file  # noqa: E402
from groupdet.loso import (  # noqa: E402
    GROUND_SUFFIX,
    HELD_OUT,
    METRICS,
    REFERENCE,
    SCENES,
    WINDOW_SETS,
    beats_every_baseline,
    evaluate_held_out,
    fmt,
    for_scene,
    held_out_samples,
    learned_rows,
    markdown_table,
    mean_table,
    names_scene,
    pick_params,
    samples,
    scores_of,
    spread,
    summarize,
    train_fold,
    training_sets,
    validation_windows,
)
from groupdet.metrics import GroupingScores  # noqa: E402
from groupdet.params import Interval, Validated  # noqa: E402

from .recipes import RowRecipe, base_recipe, row_recipe  # noqa: E402

__all__ = [  # the protocol's names, re-exported for the scripts that read this benchmark
    "GROUND_SUFFIX",
    "METRICS",
    "REFERENCE",
    "SCENES",
    "WINDOW_SETS",
    "beats_every_baseline",
    "fmt",
    "markdown_table",
    "mean_table",
    "spread",
    "summarize",
]

#: What a row trains on: "real" = the two training scenes, "sim" = the ``--sim`` specs.
DATA_KINDS = ("sim", "real", "sim+real")


@dataclass(frozen=True)
class DataSettings(Validated):
    """How many windows a ``--quick`` run reads (the benchmark's own settings).

    Args:
        max_windows: most training windows per set (evenly spaced; 0 = all).
        max_eval_windows: most key frames of the held-out scene, of each baseline tuning
            scene and of the validation data (evenly spaced; 0 = all).
    """

    max_windows: int = 0
    max_eval_windows: int = 0

    constraints: ClassVar = {
        "max_windows": [Interval(int, 0, None)],
        "max_eval_windows": [Interval(int, 0, None)],
    }


#: The k rule without --val (fixed before any run): the number of connected components of
#: the affinity above 0.5.
A_PRIORI_K_MODE = "components"


@dataclass(frozen=True)
class Row:
    """One row of the table: recipe ``recipe`` (a name of ``benchmarks.recipes.RECIPES``) with
    ``overrides`` (``key.path=value``), trained on ``data`` (one of :data:`DATA_KINDS`)."""

    name: str
    recipe: str
    overrides: tuple[str, ...]
    data: str
    description: str


#: The settings every row of the first runs shared, the shipped recipe without its two
#: training options (the affinity prior and the per-window BCE, log E6-E10).
_DEFAULT = ("optim.affinity_prior=0", "loss.per_window=false")
_PAPER_SIZE = ("model.layers=5", "model.heads=8", "model.dim=104")
_CONSTANT = ("optim.lr_patience=1000",)
_FIFTY = ("optim.epochs=50",)

_ABLATION_TEXT = {
    "gat": "GAT layers instead of the graph transformer",
    "no_euclidean": "no feature distance D_E (affinity MLP on [H_i, H_j, D])",
    "no_motion": "key-frame box only, no track",
    "no_residual": "H_N = H' instead of H + H'",
}


def _rows() -> tuple[Row, ...]:
    rows = [
        Row(
            "sim+real",
            "prior-per-window",
            _DEFAULT,
            "sim+real",
            "simulated crowds + the two training scenes",
        ),
        Row("real", "prior-per-window", _DEFAULT, "real", "the two training scenes only"),
        Row(
            "sim",
            "prior-per-window",
            _DEFAULT,
            "sim",
            "simulated crowds only (zero-shot on every real scene)",
        ),
        Row(
            "paper-size",
            "prior-per-window",
            _DEFAULT + _PAPER_SIZE,
            "sim+real",
            "the paper's size: 5 layers x 8 heads, width 104",
        ),
    ]
    rows += [
        Row(a, "prior-per-window", (*_DEFAULT, f"model.ablation={a}"), "sim+real", f"ablation: {t}")
        for a, t in _ABLATION_TEXT.items()
    ]
    rows += [
        Row(
            "per-window",
            "prior-per-window",
            ("optim.affinity_prior=0",),
            "sim+real",
            "BCE averaged per window, then over windows",
        ),
        Row(
            "prior",
            "prior-per-window",
            ("loss.per_window=false",),
            "sim+real",
            "affinity output bias initialised at the prior 0.05",
        ),
        Row(
            "real prior",
            "prior-per-window",
            ("loss.per_window=false",),
            "real",
            "the two training scenes only, affinity prior 0.05",
        ),
        Row(
            "sim prior",
            "prior-per-window",
            ("loss.per_window=false",),
            "sim",
            "simulated crowds only, affinity prior 0.05",
        ),
    ]
    # The shipped recipe until log E35: the affinity prior and the per-window BCE together
    # (log E10).
    for prefix, data in (("", "sim+real"), ("real ", "real"), ("sim ", "sim")):
        rows.append(
            Row(
                f"{prefix}prior per-window",
                "prior-per-window",
                (),
                data,
                f"{prefix or 'sim + real, '}the shipped recipe before log E35",
            )
        )
    # The shipped recipe since log E35: prior per-window with recency weighting (half-life 3)
    # and the missed boxes filled in at inference.
    rows.append(Row("shipped", "shipped", (), "sim+real", "the shipped recipe (log E35)"))
    rows += [
        Row(
            f"prior per-window {a}",
            "prior-per-window",
            (f"model.ablation={a}",),
            "sim+real",
            f"ablation of the shipped recipe: {t}",
        )
        for a, t in _ABLATION_TEXT.items()
    ]
    # The paper's epoch count (log E14), the paper's size (E15), a constant rate (E25-E26).
    for prefix, data in (("", "sim+real"), ("real ", "real"), ("sim ", "sim")):
        rows.append(
            Row(
                f"{prefix}prior per-window 50",
                "prior-per-window",
                _FIFTY,
                data,
                f"{prefix}shipped recipe, 50 epochs",
            )
        )
    rows.append(
        Row(
            "prior per-window paper-size",
            "prior-per-window",
            _PAPER_SIZE,
            "sim+real",
            "the shipped recipe at the paper's size",
        )
    )
    for prefix, data in (("", "sim+real"), ("real ", "real"), ("sim ", "sim")):
        rows.append(
            Row(
                f"{prefix}prior per-window constant",
                "prior-per-window",
                _CONSTANT,
                data,
                f"{prefix}shipped recipe, a constant learning rate",
            )
        )
    rows.append(
        Row(
            "linkage",
            "prior-per-window",
            (*_DEFAULT, "selection.k=linkage"),
            "sim+real",
            "average linkage at 0.5 fixed as the k rule",
        )
    )
    return tuple(rows)


ROWS: tuple[Row, ...] = _rows()


@dataclass(frozen=True)
class Reading:
    """A row that trains nothing: it reads the runs of row ``of`` (trained where that row's
    cells are; finished ones are read, not trained again) in one way:

    - ``members`` > 1: a deep ensemble; the cell of seed s averages the affinities of the
      runs of seeds s, s + :data:`ENSEMBLE_SEED_STEP`, ... (``groupdet.detector.load_ensemble``);
    - ``cut_on_val``: the run of seed s grouped by average linkage at the cut of
      ``groupdet.train.LINKAGE_CUTS`` that scores best on ``--val`` (:func:`choose_cut`);
    - ``blend``: the run blended with that baseline (``groupdet.blend.Blend``: the two
      affinities averaged, average linkage at 0.5), the baseline tuned on the two training
      scenes (:func:`tuned_params`);
    - ``adapt_spacing``: the run scored on the held-out scene with its spacing adapted at
      test time (``groupdet.spacing.adapt_spacing``) to that of the run's training windows
      (:func:`training_spacing`); no label of the held-out scene is read.
    """

    name: str
    of: str
    description: str
    members: int = 1
    cut_on_val: bool = False
    blend: str | None = None
    adapt_spacing: bool = False


#: An ensemble cell of seed s has members of seeds s, s + 3, s + 6, ...: with ``--seeds
#: 0,1,2`` the three ensembles share no member and their first members are the base row's
#: own cells.
ENSEMBLE_SEED_STEP = 3

READINGS: tuple[Reading, ...] = (
    Reading(
        "prior per-window x3",
        "prior per-window",
        "three runs (seeds s, s+3, s+6), their affinities averaged",
        members=3,
    ),
    Reading(
        "prior per-window cut",
        "prior per-window",
        "average linkage at the cut chosen on --val",
        cut_on_val=True,
    ),
    Reading(
        "prior per-window + proximity",
        "prior per-window",
        "affinity averaged with baseline:proximity's",
        blend="proximity",
    ),
    Reading(
        "prior per-window + threshold",
        "prior per-window",
        "affinity averaged with baseline:threshold's",
        blend="threshold",
    ),
    *(
        Reading(
            f"{prefix}prior per-window spacing",
            f"{prefix}prior per-window",
            "the held-out scene's spacing adapted to the training windows'",
            adapt_spacing=True,
        )
        for prefix in ("", "real ", "sim ")
    ),
)

#: Which rows the "Done when" checks read (fixed before the runs).
CHECK_ROWS = {
    "detector": "sim+real" + GROUND_SUFFIX,
    "sim+real": "sim+real",
    "real": "real",
    "sim": "sim",
}


def _family(name: str, sim: str = "sim", real: str = "real") -> dict[str, str]:
    return {"detector": name + GROUND_SUFFIX, "sim+real": name, "real": real, "sim": sim}


#: The checks of each recipe family (fixed before its runs): the same three checks on the
#: family's own sim + real, real-only and sim-only rows. A family is checked when a run
#: has all of its rows; the default recipe's comes first. (The recorded JSON of
#: ``benchmarks/results/`` name the families they were checked with, retired ones included.)
CHECK_FAMILIES: dict[str, dict[str, str]] = {
    "default recipe": CHECK_ROWS,
    "prior": _family("prior", "sim prior", "real prior"),
    "prior per-window": _family(
        "prior per-window", "sim prior per-window", "real prior per-window"
    ),
    "prior per-window, 50 epochs": _family(
        "prior per-window 50", "sim prior per-window 50", "real prior per-window 50"
    ),
    "prior per-window, constant rate": _family(
        "prior per-window constant",
        "sim prior per-window constant",
        "real prior per-window constant",
    ),
    "prior per-window, spacing adapted at test time": _family(
        "prior per-window spacing", "sim prior per-window spacing", "real prior per-window spacing"
    ),
}
SIM_RATIO = 0.95

#: How a reading with ``adapt_spacing`` and the baselines' ``spacing`` readings adapt the
#: held-out scene (fixed before log E28's runs; recorded in the runs' settings).
SPACING_RULE = (
    "every box centre of the held-out scene times one factor, box sizes kept, so that its median "
    "nearest-neighbour key-frame distance equals the median over the training windows (learned rows: "
    "every window of every training set, unweighted; baselines: the protocol windows of the two "
    "training scenes); groupdet.spacing.adapt_spacing"
)
#: The suffix of a baseline's row read with the held-out scene's spacing adapted.
SPACING_SUFFIX = " spacing"

#: --quick: overrides of every row (a tiny model, one epoch) and the window limits.
QUICK = ("optim.epochs=1", "model.lstm_hidden=8", "model.dim=8", "model.heads=2", "model.layers=1")
QUICK_DATA = DataSettings(max_windows=16, max_eval_windows=12)
QUICK_GRID_VALUES = 2


#: Settings fields of runs made before a field was removed or added, at the value that
#: behaves as today: a stored recipe with such a field at this value has the fingerprint it
#: would have without it (so those runs are still found and read).
LATER_DEFAULTS: dict[str, dict[str, Any]] = {
    "model": {
        "distance_frames": "union",
        "affinity_skip": False,
        "node_input": "boxes",
        "pair_features": False,
        "recency_halflife": 0.0,
        "fill_gaps": 0.0,
        "pixel_frame": "image",
        "pixel_linkage_cut": None,
        "pixel_cut_per_halving": 0.0,
        "pixel_window_frames": 16,
        "pixel_window_seconds": None,
        "pixel_distance_frames": "union",
        "panorama_lift": "none",
        "top_view_blend": 0.0,
        "attention_neighbours": 0,
        "pinhole_lift": "none",
    },
    "train": {"affinity_prior": 0.0, "weight_ema": 0.0, "weight_decay": 0.0, "symmetry": "none"},
    "train.loss": {"pos_weight": 1.0},
    "train.augment": {
        "scale": 0.0,
        "switch": 0.0,
        "truncate": 0.0,
        "hide": 0.0,
        "hide_members": 0.0,
    },
    "data": {"val_block": 0.0},
}


def _fingerprint(settings: Mapping[str, Any]) -> str:
    settings = dict(settings)
    recipe = settings.get("recipe")
    if isinstance(recipe, Mapping):
        recipe = {k: dict(v) if isinstance(v, Mapping) else v for k, v in recipe.items()}
        if isinstance(recipe.get("train"), dict):
            recipe["train"] = {
                k: dict(v) if isinstance(v, Mapping) else v for k, v in recipe["train"].items()
            }
        for path, later in LATER_DEFAULTS.items():
            *outer, part = path.split(".")
            holder = recipe
            for key in outer:  # "train.augment": the augment section inside train
                holder = holder.get(key) if isinstance(holder, Mapping) else None
            if isinstance(holder, dict) and isinstance(holder.get(part), Mapping):
                holder[part] = {
                    k: v for k, v in holder[part].items() if k not in later or later[k] != v
                }
        settings["recipe"] = recipe
    return hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[
        :16
    ]


def _recipe_record(recipe: RowRecipe, data: DataSettings) -> dict[str, Any]:
    """A row's resolved settings as runs record them (``model``, ``train``, ``data``)."""
    return {
        "model": recipe.model.to_dict(),
        "train": recipe.train.to_dict(),
        "data": {"train_key_every": recipe.key_every, **asdict(data)},
    }


def real_specs(train_sets: Sequence[tuple[str, float]]) -> list[str]:
    """The UCY scenes (``ucy:NAME`` specs) among a cell's ``(spec, weight)`` training sets."""
    return [spec for spec, _ in train_sets if spec.startswith("ucy:")]


def share_simulated_runs(cells: Sequence[dict[str, Any]]) -> None:
    """Mark the cells that can reuse another cell's training run, in place.

    A row without real training data trains on the same data for every held-out scene
    (unless its simulated specs name :data:`HELD_OUT`, data made per fold), and nothing it
    chooses depends on that scene either, so its cells of one seed are one run. The first
    such cell (in scene order) trains it; each other one gets ``"trained_in"``, the first
    one's folder, and only scores its checkpoint on its own scene (:func:`run_cell`)."""
    owners: dict[tuple, str] = {}
    for c in cells:
        if real_specs(c["train_sets"]):
            continue
        key = (c["row"], c["seed"], tuple(map(tuple, c["train_sets"])))
        owner = owners.setdefault(key, c["run_dir"])
        if owner != c["run_dir"]:
            c["trained_in"] = owner


def _init_worker(watch: bool = False) -> None:
    """A worker process's set-up: one torch thread and, in a pool (``watch``), an exit
    within 0.5 s of the script's death (``groupdet.workers.exit_with_parent``)."""
    import torch

    from groupdet.workers import exit_with_parent

    torch.set_num_threads(1)
    if watch:
        exit_with_parent(os.getppid())


# ----------------------------------------------------------------------------- learned runs
def _k_rule(val: bool, k_mode: str | None) -> str:
    if not val:
        return f"fixed a priori (no --val): {k_mode}"
    return f"fixed by the row: {k_mode}" if k_mode else "best on --val"


def run_cell(cell: dict[str, Any]) -> dict[str, Any]:
    """Train (or resume, or skip) one row x scene x seed and score it on the held-out scene."""
    from groupdet.checkpoint import load_checkpoint

    t_start = time.perf_counter()
    recipe: RowRecipe = cell["recipe"]
    data: DataSettings = cell["data"]
    out = Path(cell["run_dir"])
    done, best = out / "done.json", Path(cell.get("trained_in") or out) / "best.pt"
    if done.is_file() and best.is_file():
        record = json.loads(done.read_text())
        if "scores_ground" not in record:  # a cell finished before the symmetric scoring existed
            record["scores_ground"] = _ground_scores(best, cell)
            atomic_write_text(done, json.dumps(record, indent=1))
        record["status"] = "skipped (done)"
        return record
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "run.json", json.dumps(cell["settings"], indent=1, sort_keys=True))
    if cell.get("trained_in"):
        return _score_shared_run(cell, t_start)
    resume = (out / "last.pt").is_file()
    fold = train_fold(
        cell["scene"],
        cell["train_sets"],
        cell["val"],
        recipe.model,
        replace(recipe.train, seed=cell["seed"]),
        out,
        key_every=recipe.key_every,
        max_windows=data.max_windows,
        max_eval_windows=data.max_eval_windows,
        resume=resume,
        provenance={"benchmark": "sim_to_real", "row": cell["row"]},
    )
    result = fold.result
    ckpt = load_checkpoint(result.best_path)
    epoch = int(ckpt.provenance["epoch"])
    by_k = result.history[epoch - 1]["val_f1_23"] if result.history else {}
    held_out, eval_s = _held_out_scores(result.best_path, cell)
    record = {
        "row": cell["row"],
        "scene": cell["scene"],
        "seed": cell["seed"],
        "run_dir": str(out),
        "fingerprint": cell["fingerprint"],
        "train_sets": [
            {"name": s.name, "windows": len(s.windows), "weight": s.weight} for s in fold.sets
        ],
        "val": {"specs": list(cell["val"]), "windows": len(fold.val)},
        "chosen": {
            "epoch": epoch,
            "epochs": recipe.train.epochs,
            "k_mode": ckpt.k_mode,
            "linkage_cut": ckpt.config.linkage_cut if ckpt.k_mode == "linkage" else None,
            "selection": "sim-val",
            "k_rule": _k_rule(bool(fold.val), recipe.train.k_mode),
            "epoch_rule": "best on --val" if fold.val else "last epoch (no --val)",
            "val_f1_23": None if not fold.val else result.best_score,
            "val_f1_23_by_k": by_k,
        },
        **held_out,
        "timings": {
            "train_s": fold.train_s,
            "eval_s": eval_s,
            "epoch_s_median": float(np.median([h["seconds"] for h in result.history]))
            if result.history
            else None,
            "cell_s": time.perf_counter() - t_start,
        },
        "status": "resumed" if resume else "trained",
    }
    atomic_write_text(done, json.dumps(record, indent=1))
    return record


def _score_shared_run(cell: Mapping[str, Any], t_start: float) -> dict[str, Any]:
    """A cell whose training run is another cell's (:func:`share_simulated_runs`): that
    run's checkpoint, epoch and k rule, scored on this cell's held-out scene."""
    owner = Path(cell["trained_in"])
    done, best = owner / "done.json", owner / "best.pt"
    if not (done.is_file() and best.is_file()):
        raise RuntimeError(f"{cell['run_dir']}: its training run {owner} has not finished")
    trained = json.loads(done.read_text())
    held_out, eval_s = _held_out_scores(best, cell)
    record = {
        "row": cell["row"],
        "scene": cell["scene"],
        "seed": cell["seed"],
        "run_dir": cell["run_dir"],
        "trained_in": str(owner),
        "fingerprint": cell["fingerprint"],
        "train_sets": trained["train_sets"],
        "val": trained["val"],
        "chosen": trained["chosen"],
        **held_out,
        "timings": {
            "train_s": 0.0,
            "eval_s": eval_s,
            "epoch_s_median": trained["timings"]["epoch_s_median"],
            "cell_s": time.perf_counter() - t_start,
        },
        "status": "shared",
    }
    atomic_write_text(Path(cell["run_dir"]) / "done.json", json.dumps(record, indent=1))
    return record


def run_reading(cell: dict[str, Any]) -> dict[str, Any]:
    """A cell of a :class:`Reading`: train (or read) its
    member runs (:func:`run_cell` of each, in turn), then score on the held-out scene, as
    trained and read with the ground symmetry, either the ensemble of their checkpoints
    (the k rule most members chose; a tie: the first's) or, with ``cut_on_val``, the one
    member grouped by linkage at the cut :func:`choose_cut` picks."""
    from groupdet.detector import ENSEMBLE_PREFIX, load_ensemble

    t_start = time.perf_counter()
    out = Path(cell["run_dir"])
    done = out / "done.json"
    if done.is_file():
        record = json.loads(done.read_text())
        record["status"] = "skipped (done)"
        return record
    members = [run_cell(m) for m in cell["members"]]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(
        out / "run.json",
        json.dumps({**cell["settings"], "fingerprint": cell["fingerprint"]}, indent=1),
    )
    bests = [Path(m.get("trained_in") or m["run_dir"]) / "best.pt" for m in members]
    cut = by_cut = blend = ground = spacing = (
        None  # ground: the model spec read with the symmetry, when not spec#symmetry=ground
    )
    if cell.get("adapt_spacing"):
        from groupdet.checkpoint import load_checkpoint

        spacing = training_spacing(cell["members"][0])
        spec, k_mode = str(bests[0]), load_checkpoint(bests[0]).k_mode
    elif cell.get("blend"):
        blend = tuned_params(
            cell["blend"],
            cell["scene"],
            bool(cell.get("quick")),
            cell["data"].max_eval_windows,
        )
        partner = f"baseline:{cell['blend']}?" + "&".join(f"{k}={v}" for k, v in blend.items())
        spec, k_mode, cut = f"{BLEND_PREFIX}{bests[0]};{partner}", "linkage", 0.5
        ground = f"{BLEND_PREFIX}{bests[0]}#symmetry=ground;{partner}"  # the symmetry is the learned member's
    elif cell.get("cut_on_val"):
        cut, by_cut = choose_cut(bests[0], cell)
        spec, k_mode = f"{bests[0]}#linkage@{cut:g}", "linkage"
    else:
        spec = ENSEMBLE_PREFIX + ",".join(str(b) for b in bests)
        k_mode = load_ensemble(spec).k_mode
    held_out, eval_s = _held_out_scores(spec, cell, ground, spacing)
    record = {
        "row": cell["row"],
        "scene": cell["scene"],
        "seed": cell["seed"],
        "run_dir": str(out),
        "fingerprint": cell["fingerprint"],
        "train_sets": members[0]["train_sets"],
        "val": members[0]["val"],
        "members": [
            {
                "run_dir": m["run_dir"],
                "seed": m["seed"],
                "epoch": m["chosen"]["epoch"],
                "k_mode": m["chosen"]["k_mode"],
                "f1_23": m["scores"]["with_groups"]["f1_23"],
            }
            for m in members
        ],
        "chosen": {
            "epoch": [m["chosen"]["epoch"] for m in members],
            "k_mode": k_mode,
            "linkage_cut": cut if cut is not None else members[0]["chosen"].get("linkage_cut"),
            "selection": "sim-val",
            "k_rule": (
                "average linkage at 0.5 of the mean of the run's and the baseline's affinities"
                if blend is not None
                else "average linkage at the cut of LINKAGE_CUTS best on --val (a tie: the nearest 0.5)"
                if cut is not None
                else "the run's own"
                if spacing is not None
                else "the k rule most members chose (a tie: the first member's)"
            ),
            **(
                {
                    "blend": {
                        "baseline": cell["blend"],
                        "params": blend,
                        "params_rule": "best mean F1@2/3 of the two training scenes",
                        "models": {"as_trained": spec, "ground": ground},
                    }
                }
                if blend is not None
                else {}
            ),
            "val_f1_23_by_cut": by_cut,
            "epoch_rule": "each member's own (best on --val)",
        },
        **held_out,
        "timings": {
            "train_s": sum(
                m["timings"]["train_s"] for m in members if m["status"] != "skipped (done)"
            ),
            "eval_s": eval_s,
            "epoch_s_median": None,
            "cell_s": time.perf_counter() - t_start,
        },
        "status": "trained" if any(m["status"] != "skipped (done)" for m in members) else "scored",
    }
    atomic_write_text(done, json.dumps(record, indent=1))
    return record


def choose_cut(best: Path, cell: Mapping[str, Any]) -> tuple[float, dict[str, float]]:
    """The average-linkage cut of ``groupdet.train.LINKAGE_CUTS`` with the best F1@2/3 of
    checkpoint ``best`` on the cell's ``--val`` windows (a tie: the cut nearest 0.5, then
    the lower), and every cut's score (``{"0.5": F1, ...}``). One pass of each of its networks."""
    from groupdet.checkpoint import load_checkpoint
    from groupdet.train import LINKAGE_CUTS, best_linkage_cut, linkage_cut_f1

    f1 = linkage_cut_f1(
        load_checkpoint(best).build_all(),
        validation_windows(cell["val"], cell["data"].max_eval_windows),
    )
    f1 = {c: -1.0 if v is None else float(v) for c, v in f1.items()}
    return best_linkage_cut(f1), {f"{c:g}": f1[c] for c in LINKAGE_CUTS}


def _held_out_scores(
    best: str | Path,
    cell: Mapping[str, Any],
    ground: str | None = None,
    spacing: float | None = None,
) -> tuple[dict[str, Any], float]:
    """A cell's record entries for model ``best`` (a checkpoint or any model spec) on its
    held-out scene (``scores`` as trained, ``scores_ground`` read with the symmetry: the
    model spec ``ground``, by default ``best`` with ``#symmetry=ground``; ``jrdb_map``; with
    ``spacing`` (meters) the scene adapted to it, ``"spacing"`` saying how) and the seconds
    of the as-trained evaluation."""
    t0 = time.perf_counter()
    limit = cell["data"].max_eval_windows
    report, adapted = evaluate_held_out(str(best), cell["scene"], limit, spacing)
    eval_s = time.perf_counter() - t0
    ground = f"{best}#symmetry=ground" if ground is None else ground
    return {
        "scores": scores_of(report),
        "scores_ground": scores_of(evaluate_held_out(ground, cell["scene"], limit, spacing)[0]),
        "jrdb_map": report.as_dict()["jrdb"]["mAP"],
        **({"spacing": adapted} if adapted is not None else {}),
    }, eval_s


def training_spacing(cell: Mapping[str, Any]) -> float:
    """Meters: the median nearest-neighbour key-frame distance over every window of every
    training set of ``cell`` (the sets' weights ignored; ``groupdet.train.training_spacing``,
    what the run's checkpoint records); what a reading with ``adapt_spacing`` adapts its
    held-out scene to. No held-out window is read."""
    from groupdet.train import training_spacing as of_sets

    sets = training_sets(cell["train_sets"], cell["recipe"].key_every, cell["data"].max_windows)
    spacing = of_sets(sets)
    if spacing is None:
        raise GroupdetError(
            f"row {cell['row']!r}: no metric training window of two people or more; nothing to adapt to"
        )
    return spacing


def _ground_scores(best: Path, cell: Mapping[str, Any]) -> dict[str, Any]:
    """The held-out scores of the same checkpoint read with ``symmetry="ground"``."""
    limit = cell["data"].max_eval_windows
    return scores_of(evaluate_held_out(f"{best}#symmetry=ground", cell["scene"], limit)[0])


# ----------------------------------------------------------------------------- baselines
def grid_points(name: str, quick: bool) -> list[dict[str, Any]]:
    """The baseline's tuning grid as a list of parameter dicts (``--quick``: 2 values per axis)."""
    grid = TUNING_GRIDS.get(name, {})
    if quick:
        grid = {k: _spaced(v, QUICK_GRID_VALUES) for k, v in grid.items()}
    keys = list(grid)
    return [dict(zip(keys, vals)) for vals in itertools.product(*grid.values())]


def _f1_with_groups(grouper, samples) -> float | None:
    scores = GroupingScores()
    for s in samples:
        if len(s.gt) == 0:
            continue  # not a window (docs/metrics.md)
        scores.add(grouper.predict(s.window).labels, s.window.groups)
    f = scores.summary(labelled_groups_only=True)["group_match"]["2/3"]["f1"]
    return None if f is None or (isinstance(f, float) and math.isnan(f)) else float(f)


@functools.cache
def _tuning_grid(name: str, quick: bool, limit: int) -> tuple:
    """Every point of a baseline's grid with its with-groups F1@2/3 on each UCY scene."""
    cls = BASELINES[name]
    by_scene = {s: samples(f"ucy:{s}", None, limit) for s in SCENES}
    return tuple(
        {"params": p, "f1": {s: _f1_with_groups(cls(**p), by_scene[s]) for s in SCENES}}
        for p in grid_points(name, quick)
    )


def tuned_params(name: str, held_out: str, quick: bool = False, limit: int = 0) -> dict[str, Any]:
    """The parameters of baseline ``name`` for held-out scene ``held_out``: the grid point
    with the best mean F1@2/3 on the two other scenes (:func:`pick_params`), as its own row
    of the table chooses them."""
    grid = _tuning_grid(name, quick, limit)
    return dict(grid[pick_params(grid, held_out)]["params"])


def run_baseline(task: dict[str, Any]) -> dict[str, Any]:
    """Tune one baseline leave-one-scene-out and score each fold's choice on its held-out scene."""
    from groupdet.evaluate import evaluate

    t0 = time.perf_counter()
    name, limit = task["baseline"], task["max_eval_windows"]
    cls = BASELINES[name]
    by_scene = {s: samples(f"ucy:{s}", None, limit) for s in SCENES}
    grid = [dict(g) for g in _tuning_grid(name, task["quick"], limit)]
    tune_s = time.perf_counter() - t0
    folds = {}
    for scene in task["scenes"]:
        i = pick_params(grid, scene)
        params = grid[i]["params"]
        report = evaluate(
            by_scene[scene],
            cls(**params),
            progress=False,
            data=f"ucy:{scene}",
            model=f"baseline:{name}",
        )
        others = [s for s in SCENES if s != scene]
        folds[scene] = {
            "params": params,
            "tuned_on": others,
            "tuning_f1_23_with_groups": {s: grid[i]["f1"][s] for s in others},
            "scores": scores_of(report),
            "jrdb_map": report.as_dict()["jrdb"]["mAP"],
        }
        if task.get(
            "adapt_spacing"
        ):  # the same parameters, the held-out scene adapted to the training scenes' spacing
            from groupdet.spacing import median_spacing

            target = median_spacing(s.window for o in others for s in by_scene[o])
            adapted, how = held_out_samples(scene, limit, target)
            report = evaluate(
                adapted,
                cls(**params),
                progress=False,
                data=f"ucy:{scene}",
                model=f"baseline:{name}",
            )
            folds[scene]["spacing"] = {**how, "scores": scores_of(report)}
    return {
        "baseline": name,
        "grid_points": len(grid),
        "folds": folds,
        "grid": grid,
        "timings": {"tune_s": tune_s, "total_s": time.perf_counter() - t0},
    }


# ----------------------------------------------------------------------------- checks
def done_checks(
    table: Mapping[str, Mapping[str, float]],
    baselines: Sequence[str],
    scenes: Sequence[str] = SCENES,
    rows: Mapping[str, str] = CHECK_ROWS,
    ratio: float = SIM_RATIO,
) -> list[dict[str, Any]]:
    """The three "Done when" checks on a ``{row: {scene: mean F1}}`` table.

    1. the learned detector's mean beats every baseline (``baselines``, each present on the
       scene) on every scene (strictly);
    2. sim + real beats real only on every scene (strictly);
    3. sim only reaches ``ratio`` x real only on every scene.

    Returns:
        ``[{"name", "passed": True | False | None, "detail"}]``; ``None`` when a row or scene
        the check needs is missing.
    """

    cell = functools.partial(_cell, table)
    out = [beats_every_baseline(table, baselines, rows["detector"], scenes)]

    def pairwise(name: str, a: str, b: str, factor: float, strict: bool) -> dict[str, Any]:
        parts, verdict = [], True
        for s in scenes:
            x, y = cell(a, s), cell(b, s)
            if x is None or y is None:
                verdict = None
                parts.append(f"{s} missing")
                continue
            ok = x > factor * y if strict else x >= factor * y
            verdict = verdict and ok if verdict is not None else None
            ratio_text = f", {x / y:.1%}" if y else ""
            parts.append(f"{s} {x:.3f} vs {y:.3f}{ratio_text}")
        return {"name": name, "passed": verdict, "detail": "; ".join(parts)}

    out.append(
        pairwise(
            f"{rows['sim+real']} beats {rows['real']} on every scene",
            rows["sim+real"],
            rows["real"],
            1.0,
            True,
        )
    )
    out.append(
        pairwise(
            f"{rows['sim']} reaches {ratio:.0%} of {rows['real']} on every scene",
            rows["sim"],
            rows["real"],
            ratio,
            False,
        )
    )
    return out


def family_checks(
    table: Mapping[str, Mapping[str, float]], baselines: Sequence[str], row_names: Sequence[str]
) -> list[dict[str, Any]]:
    """:func:`done_checks` of every family of :data:`CHECK_FAMILIES` whose rows were all run
    (``row_names``; the default recipe's always, SKIP where its rows are missing), each
    check with its ``"family"``."""
    out = []
    for family, rows in CHECK_FAMILIES.items():
        needed = {rows["sim+real"], rows["real"], rows["sim"]}
        if family != "default recipe" and not needed <= set(row_names):
            continue
        out += [{"family": family, **c} for c in done_checks(table, baselines, rows=rows)]
    return out


def _cell(table: Mapping[str, Mapping[str, float]], row: str, scene: str) -> float | None:
    v = table.get(row, {}).get(scene)
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def _spaced(items: Sequence, limit: int) -> list:
    """``limit`` evenly spaced items (all when ``limit`` is 0 or larger than ``len``)."""
    if not limit or len(items) <= limit:
        return list(items)
    idx = np.linspace(0, len(items) - 1, limit).round().astype(int)
    return [items[i] for i in idx]


# ----------------------------------------------------------------------------- arguments
def _fail(msg: str) -> None:
    print(f"sim_to_real: error: {msg}", file=sys.stderr)
    raise SystemExit(2)


def check_spec(
    text: str, option: str, weighted: bool, scenes: Sequence[str] = ()
) -> tuple[str, float]:
    """A --sim / --val spec, checked: parses, exists, and is not (a copy of) a UCY scene.

    A spec with :data:`HELD_OUT` (``--sim`` only) is checked once per scene of ``scenes``,
    with the scene in its place; it is returned as given."""
    if weighted:
        ws = parse_weighted_spec(text)
        spec, weight = ws.spec, ws.weight
    else:
        spec, weight = text, 1.0
    if HELD_OUT in spec:
        if not weighted:
            raise ValueError(f"{option} {text!r}: {HELD_OUT} is for --sim only")
        for scene in scenes:
            check_spec(for_scene(text, scene), option, weighted)
        return spec, weight
    parsed = parse_data_spec(spec)
    if parsed.kind == "ucy":
        raise ValueError(
            f"{option} {text!r}: the UCY scenes are this benchmark's test scenes; give simulated data"
        )
    if parsed.kind in ("biwi", "jrdb"):
        if not parsed.path.exists():
            raise ValueError(f"{option} {text!r}: {parsed.path} does not exist")
        if names_scene(spec) is not None:
            raise ValueError(
                f"{option} {text!r}: is (a copy of) a bundled UCY scene, a test scene of this benchmark"
            )
    return spec, weight


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.sim_to_real",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--json",
        required=True,
        metavar="OUT",
        help="write every run, the summary and the checks here",
    )
    ap.add_argument(
        "--workers", type=int, default=1, help="runs in parallel processes (one thread each)"
    )
    ap.add_argument(
        "--seeds", default="0,1,2", help="training seeds, comma-separated (default 0,1,2)"
    )
    ap.add_argument(
        "--rows",
        default=None,
        metavar="NAME,...",
        help="rows to run (default all: " + ",".join(r.name for r in (*ROWS, *READINGS)) + ")",
    )
    ap.add_argument(
        "--sim",
        action="append",
        default=[],
        metavar="SPEC[@WEIGHT]",
        help="simulated training data (repeatable; {held_out} in SPEC: the held-out scene, data made per fold)",
    )
    ap.add_argument(
        "--val",
        action="append",
        default=[],
        metavar="SPEC",
        help="held-out simulated validation data (repeatable): epoch and k rule chosen there; default none: "
        f"last epoch, k rule fixed a priori ({A_PRIORI_K_MODE})",
    )
    ap.add_argument(
        "--epochs",
        type=int,
        default=None,
        metavar="N",
        help="epochs of every run (default the row's recipe's)",
    )
    ap.add_argument(
        "--runs",
        default=None,
        metavar="DIR",
        help="run folders (default runs/sim_to_real, --quick: runs/sim_to_real_quick)",
    )
    ap.add_argument(
        "--scenes",
        default=",".join(SCENES),
        metavar="NAME,...",
        help="held-out scenes to run (default all three; the checks need all three)",
    )
    ap.add_argument("--no-baselines", action="store_true", help="skip the baseline rows")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="smoke mode: 1 seed, 1 epoch, a tiny model, a few windows",
    )
    return ap.parse_args(argv)


def check_run_folder(run_dir: Path, fingerprint: str, row: str) -> None:
    """Exit 2 when ``run_dir`` holds a run made with other settings than ``fingerprint``
    (its ``run.json`` or ``done.json`` says which), or an unreadable marker."""
    for marker in ("run.json", "done.json"):
        f = run_dir / marker
        if f.is_file():
            try:
                old = json.loads(f.read_text())
            except ValueError:
                _fail(f"{f}: unreadable; delete {run_dir}")
            old_fp = old.get("fingerprint", _fingerprint(old) if marker == "run.json" else None)
            if old_fp != fingerprint:
                _fail(
                    f"{run_dir}: made with other settings than row {row!r} now has; delete it or use another --runs"
                )


def resolve_row(row: Row, epochs: int | None, quick: bool, val: bool) -> RowRecipe:
    """A row's recipe with its overrides, then ``--epochs`` and ``--quick``'s; without
    validation data a row that chooses k on validation gets :data:`A_PRIORI_K_MODE`.

    Raises:
        ValueError: an unknown recipe or key, or a value the recipe rejects.
    """
    overrides = list(row.overrides)
    if epochs is not None:
        overrides.append(f"optim.epochs={epochs}")
    if quick:
        overrides += QUICK
    recipe = row_recipe(row.recipe, overrides)
    if not val and recipe.train.k_mode is None:
        recipe = replace(recipe, train=replace(recipe.train, k_mode=A_PRIORI_K_MODE))
    return recipe


def plan(args: argparse.Namespace) -> dict[str, Any]:
    """Check every argument and path and build the work list, before any work (exit 2)."""
    try:
        out = check_output_file(args.json, "--json")
    except GroupdetError as exc:
        _fail(str(exc))
    if args.workers < 1:
        _fail(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.epochs is not None and args.epochs < 1:
        _fail(f"--epochs: expected an integer >= 1, got {args.epochs}")
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    except ValueError:
        _fail(f"--seeds {args.seeds!r}: expected comma-separated integers >= 0, e.g. 0,1,2")
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        _fail(
            f"--seeds {args.seeds!r}: expected distinct comma-separated integers >= 0, e.g. 0,1,2"
        )
    if args.quick:
        seeds = seeds[:1]
    by_name: dict[str, Row | Reading] = {r.name: r for r in (*ROWS, *READINGS)}
    names = (
        [n.strip() for n in args.rows.split(",") if n.strip()]
        if args.rows is not None
        else list(by_name)
    )
    if not names:
        _fail("--rows: no row named")
    for n in names:
        if n not in by_name:
            _fail(f"--rows: unknown row {n!r}; {did_you_mean(n, by_name, 'rows:')}")
    if len(set(names)) != len(names):
        _fail(f"--rows {args.rows!r}: a row is named twice")
    rows = [by_name[n] for n in names]
    scenes = [n.strip() for n in args.scenes.split(",") if n.strip()]
    if not scenes or len(set(scenes)) != len(scenes):
        _fail(f"--scenes {args.scenes!r}: expected distinct names among {', '.join(SCENES)}")
    for n in scenes:
        if n not in SCENES:
            _fail(f"--scenes: unknown scene {n!r}; {did_you_mean(n, SCENES, 'scenes:')}")
    try:
        sim = [check_spec(t, "--sim", weighted=True, scenes=scenes) for t in args.sim]
        val = [check_spec(t, "--val", weighted=False)[0] for t in args.val]
    except (ValueError, GroupdetError) as exc:
        _fail(str(exc))

    def trained(r: Row | Reading) -> Row:
        return r if isinstance(r, Row) else by_name[r.of]

    needs = sorted({r.name for r in rows if "sim" in trained(r).data.split("+")})
    if needs and not sim:
        _fail(
            f"rows {', '.join(needs)} train on --sim data: give --sim SPEC (or --rows without them)"
        )
    runs = Path(
        args.runs
        if args.runs is not None
        else ("runs/sim_to_real_quick" if args.quick else "runs/sim_to_real")
    )
    if runs.exists() and not runs.is_dir():
        _fail(f"--runs {runs}: not a folder")
    recipes: dict[str, RowRecipe] = {}
    for r in rows:
        base = trained(r)
        if base.data not in DATA_KINDS:
            _fail(f"row {base.name!r}: data {base.data!r}; expected one of {', '.join(DATA_KINDS)}")
        try:
            recipes[base.name] = resolve_row(base, args.epochs, args.quick, bool(val))
        except ValueError as exc:
            _fail(f"row {base.name!r}: {exc}")
        if isinstance(r, Reading):
            if r.blend is not None and r.blend not in BASELINES:
                _fail(
                    f"row {r.name!r}: blend {r.blend!r}: {did_you_mean(r.blend, BASELINES, 'baselines:')}"
                )
            if r.cut_on_val and not val:
                _fail(f"row {r.name!r}: chooses its linkage cut on --val: give --val SPEC")
            if r.adapt_spacing and "real" not in base.data.split("+") and base not in rows:
                _fail(
                    f"row {r.name!r}: reads the simulated-only runs of row {base.name!r}, shared across scenes; "
                    "name that row in --rows too"
                )
    data = QUICK_DATA if args.quick else DataSettings()

    def make_cell(r: Row, scene: str, seed: int) -> dict[str, Any]:
        recipe = recipes[r.name]
        train_sets = []
        if "real" in r.data.split("+"):
            train_sets += [(f"ucy:{s}", 1.0) for s in SCENES if s != scene]
        if "sim" in r.data.split("+"):
            train_sets += [(for_scene(t, scene), w) for t, w in sim]
        settings = {
            "row": r.name,
            "held_out": scene,
            "seed": seed,
            "recipe": _recipe_record(recipe, data),
            "train_sets": train_sets,
            "val": val,
            "quick": args.quick,
            "select": "sim-val",
        }
        fp = _fingerprint(settings)
        run_dir = runs / r.name / scene / f"seed{seed}"
        check_run_folder(run_dir, fp, r.name)
        return {
            "row": r.name,
            "scene": scene,
            "seed": seed,
            "recipe": recipe,
            "data": data,
            "train_sets": train_sets,
            "val": val,
            "run_dir": str(run_dir),
            "settings": settings,
            "fingerprint": fp,
        }

    cells, readings = [], []
    for r, scene, seed in itertools.product(rows, scenes, seeds):
        if isinstance(r, Row):
            cells.append(make_cell(r, scene, seed))
            continue
        base = by_name[r.of]
        members = [make_cell(base, scene, seed + j * ENSEMBLE_SEED_STEP) for j in range(r.members)]
        settings = {
            "row": r.name,
            "held_out": scene,
            "seed": seed,
            "members": [m["fingerprint"] for m in members],
        }
        if r.cut_on_val:
            from groupdet.train import LINKAGE_CUTS

            settings["cut_on_val"] = list(LINKAGE_CUTS)
        if r.blend is not None:
            settings["blend"] = {"baseline": r.blend, "weights": [0.5, 0.5], "cut": 0.5}
        if r.adapt_spacing:
            settings["adapt_spacing"] = SPACING_RULE
        fp = _fingerprint(settings)
        run_dir = runs / r.name / scene / f"seed{seed}"
        check_run_folder(run_dir, fp, r.name)
        readings.append(
            {
                **members[0],
                "row": r.name,
                "seed": seed,
                "run_dir": str(run_dir),
                "settings": settings,
                "fingerprint": fp,
                "members": members,
                "cut_on_val": r.cut_on_val,
                "blend": r.blend,
                "adapt_spacing": r.adapt_spacing,
                "quick": args.quick,
            }
        )
    # Readings' members after the cells: a simulated-only member shares its row's run
    # (the base row's cell, trained in the phase before the readings).
    share_simulated_runs(cells + [m for r in readings for m in r["members"]])
    try:
        runs.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _fail(f"--runs {runs}: {exc}")
    limit = data.max_eval_windows
    adapt = any(isinstance(r, Reading) and r.adapt_spacing for r in rows)
    base_tasks = (
        []
        if args.no_baselines
        else [
            {
                "baseline": b,
                "quick": args.quick,
                "max_eval_windows": limit,
                "scenes": scenes,
                "adapt_spacing": adapt,
            }
            for b in BASELINES
        ]
    )
    return {
        "out": out,
        "seeds": seeds,
        "scenes": scenes,
        "rows": rows,
        "recipes": recipes,
        "data": data,
        "sim": sim,
        "val": val,
        "runs": runs,
        "cells": cells,
        "readings": readings,
        "base_tasks": base_tasks,
    }


# ----------------------------------------------------------------------------- main
def stuck_runs(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The training runs (``ROW/SCENE/seedS``, each once) whose best validation epoch was
    their first of several: they never improved on ``--val`` after one epoch, the mark of a
    run left on the base-rate plateau (log E6-E7), whose scores say more about its seed
    than about its row. Shared cells name the run they read; cells of rows that read other
    rows' runs are left out (their members are runs of their own)."""
    out = []
    for r in runs:
        chosen = r.get("chosen") or {}
        if r.get("members") is not None or r.get("trained_in"):
            continue
        if chosen.get("epoch") == 1 and (chosen.get("epochs") or 0) > 1:
            out.append(f"{r['row']}/{r['scene']}/seed{r['seed']}")
    return out


def _print_checks(checks: Sequence[Mapping[str, Any]]) -> None:
    for c in checks:
        word = {True: "PASS", False: "FAIL", None: "SKIP"}[c["passed"]]
        family = f"[{c['family']}] " if c.get("family") else ""
        print(f"{word}  {family}{c['name']}: {c['detail']}")


def _print_checks(checks: Sequence[Mapping[str, Any]]) -> None:
    for c in checks:
        word = {True: "PASS", False: "FAIL", None: "SKIP"}[c["passed"]]
        family = f"[{c['family']}] " if c.get("family") else ""
        print(f"{word}  {family}{c['name']}: {c['detail']}")


def cell_cost(recipe: RowRecipe) -> int:
    """A cell's relative training cost, for scheduling the longest cells first: epochs x
    graph layers x width squared (the transformer's share of an epoch)."""
    return recipe.train.epochs * recipe.model.layers * recipe.model.dim**2


def _row_record(r: Row | Reading, recipes: Mapping[str, RowRecipe], data: DataSettings) -> dict:
    if isinstance(r, Reading):
        return {
            "name": r.name,
            "reads": r.of,
            "description": r.description,
            **{k: v for k, v in asdict(r).items() if k not in ("name", "of", "description")},
        }
    return {
        "name": r.name,
        "recipe_name": r.recipe,
        "data": r.data,
        "overrides": list(r.overrides),
        "description": r.description,
        "recipe": _recipe_record(recipes[r.name], data),
    }


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    p = plan(args)
    t_start = time.perf_counter()
    cells = sorted(p["cells"], key=lambda c: -cell_cost(c["recipe"]))
    runs: list[dict] = []
    baselines: list[dict] = []
    total = len(cells) + len(p["readings"]) + len(p["base_tasks"])
    bar = tqdm(total=total, desc="sim_to_real", unit="run")

    def collect(kind: str, result: dict) -> None:
        {"run": runs, "baseline": baselines}[kind].append(result)
        if kind == "run":
            bar.set_postfix_str(
                f"{result['row']}/{result['scene']}/seed{result['seed']} "
                f"F1 {fmt(result['scores']['with_groups']['f1_23'])}"
            )
        bar.update(1)

    # Two phases: the cells and the baselines, then the readings (their members may be
    # cells of this run). A cell that scores another cell's run waits for that one.
    waiting: dict[str, list[dict]] = {}
    for c in cells:
        if c.get("trained_in"):
            waiting.setdefault(c["trained_in"], []).append(c)
    phases = [
        [("run", run_cell, c) for c in cells if not c.get("trained_in")]
        + [("baseline", run_baseline, t) for t in p["base_tasks"]],
        [("run", run_reading, c) for c in sorted(p["readings"], key=lambda c: -len(c["members"]))],
    ]

    def released(kind: str, arg: Mapping[str, Any]) -> list[tuple]:
        return (
            [("run", run_cell, c) for c in waiting.pop(arg["run_dir"], [])] if kind == "run" else []
        )

    if args.workers == 1:
        _init_worker()
        for jobs in phases:
            queue = list(jobs)
            while queue:
                kind, fn, arg = queue.pop(0)
                collect(kind, fn(arg))
                queue += released(kind, arg)
    else:
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(
            max_workers=args.workers, mp_context=ctx, initializer=_init_worker, initargs=(True,)
        ) as pool:
            for jobs in phases:
                pending = {pool.submit(fn, arg): (kind, arg) for kind, fn, arg in jobs}
                while pending:
                    finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                    for fut in finished:
                        kind, arg = pending.pop(fut)
                        collect(kind, fut.result())
                        for kind2, fn2, arg2 in released(kind, arg):
                            pending[pool.submit(fn2, arg2)] = (kind2, arg2)
    bar.close()
    order = {(c["row"], c["scene"], c["seed"]): i for i, c in enumerate(p["cells"] + p["readings"])}
    runs.sort(key=lambda r: order[(r["row"], r["scene"], r["seed"])])
    baselines.sort(key=lambda b: list(BASELINES).index(b["baseline"]))
    summary = summarize(runs, baselines, SPACING_SUFFIX)
    base_rows = [
        f"baseline:{b['baseline']}{suffix}"
        for b in baselines
        for suffix in ("", SPACING_SUFFIX)
        if f"baseline:{b['baseline']}{suffix}" in summary["with_groups"]
    ]
    table_rows = learned_rows([r.name for r in p["rows"]], summary) + base_rows
    checks = family_checks(
        mean_table(summary), base_rows + list(REFERENCE), [r.name for r in p["rows"]]
    )
    report = {
        "benchmark": "sim_to_real",
        "groupdet_version": __version__,
        "software": software("torch", "pymunk"),
        "command": "python -m benchmarks.sim_to_real "
        + " ".join(shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)),
        "quick": args.quick,
        "protocol": {
            "scenes": p["scenes"],
            "mode": "world",
            "boxes": "gt",
            "headline": "windows with a labelled group (with_groups), group match F1 at T = 2/3",
            "chosen_where": {
                "selection": "sim-val",
                "epoch": "best on --val" if p["val"] else "last epoch (no --val)",
                "k_rule": "best on --val per epoch (unless a row fixes selection.k)"
                if p["val"]
                else f"fixed a priori: the row's selection.k, else {A_PRIORI_K_MODE}",
                "learning_rate_drops": "plateau of the --val score"
                if p["val"]
                else "none (constant)",
                "baseline_params": "best mean with-groups F1@2/3 on the two training scenes",
                "settings": "fixed in benchmarks/sim_to_real.py (ROWS: recipe + overrides) before the runs",
                "check_rows": CHECK_ROWS,
                "check_families": CHECK_FAMILIES,
            },
            "sim": [{"spec": s, "weight": w} for s, w in p["sim"]],
            "val": p["val"],
            "seeds": p["seeds"],
        },
        "rows": [_row_record(r, p["recipes"], p["data"]) for r in p["rows"]],
        "recipes": {name: base_recipe(name).to_dict() for name in sorted({r.recipe for r in ROWS})},
        "runs": runs,
        "baselines": baselines,
        "reference": REFERENCE,
        "summary": summary,
        "checks": checks,
        "stuck_runs": stuck_runs(runs),
        "timings": {
            "total_s": time.perf_counter() - t_start,
            "train_s": sum(
                r["timings"]["train_s"] for r in runs if r["status"] != "skipped (done)"
            ),
            "baselines_s": sum(b["timings"]["total_s"] for b in baselines),
            "workers": args.workers,
        },
    }
    atomic_write_text(p["out"], json.dumps(report, indent=1, default=str))
    n = len(p["seeds"])
    print(
        f"\n### Group match F1 at T = 2/3, windows with a labelled group (leave-one-scene-out, mean ± std over {n} seed(s))\n"
    )
    print(markdown_table(summary, "with_groups", table_rows))
    print("\n### Group match F1 at T = 2/3, all windows\n")
    print(markdown_table(summary, "all", table_rows))
    if baselines:
        print("\nBaseline parameters (tuned on the two training scenes):")
        for b in baselines:
            print(
                f"- {b['baseline']}: "
                + "; ".join(f"{s} {f['params']}" for s, f in b["folds"].items())
            )
    stuck = report["stuck_runs"]
    if stuck and not args.quick:
        print(
            f"\nRuns best on --val at their first epoch, probably stuck on the base-rate plateau ({len(stuck)}): "
            + ", ".join(stuck)
        )
    print()
    _print_checks(checks)
    if args.quick:
        print("(--quick: plumbing only, these numbers mean nothing)")
    print(f"\nwrote {p['out']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
