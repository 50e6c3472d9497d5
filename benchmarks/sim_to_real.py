"""Sim-to-real, leave-one-scene-out: does training on simulated crowds make the learned
detector the best group detector on real scenes? (issue 9, item 5 and "Done when")

    python benchmarks/sim_to_real.py --json OUT [--workers N] [--seeds 0,1,2] [--rows NAME,...]
        [--sim SPEC[@WEIGHT] ...] [--sim-dr SPEC[@WEIGHT] ...] [--val SPEC ...] [--select inner|sim-val] [--runs DIR] [--quick]

Protocol. The three bundled UCY scenes (``ucy:zara01``, ``ucy:zara02``, ``ucy:students03``),
world mode (meters), ground-truth boxes, the evaluation protocol of ``docs/metrics.md``
(15-step windows, a key frame every 5 steps, empty key frames are not windows). For each
row of :data:`ROWS`, held-out scene and seed, a detector is trained (``groupdet.train.train``)
and scored on the held-out scene with ``groupdet.evaluate.evaluate``: group match F1 at
T = 2/3 and T = 1, G-MITRE F1, pairwise F1 and ARI, on the windows with a labelled group
(the headline) and on all windows. "real" training data = the two UCY scenes other than the
held-out one; "sim" = the ``--sim`` specs (simulated sequences, ``SPEC@WEIGHT`` draws
``WEIGHT x`` that set's windows per epoch); "dr" = the ``--sim-dr`` specs (domain-randomised
simulated sequences, ``simcrowd generate --randomize``). A ``--sim`` or ``--sim-dr`` spec with
``{held_out}`` in it names data made for each fold, the held-out scene in its place (log E27:
the simulated group spacing fitted to the fold's two training scenes, ``simcrowd calibrate``).

What is chosen where (nothing is chosen on the held-out scene, nor on windows cut from the
frames a model trains on, which would overlap its training windows by 10 of 15 steps):

* **Epoch count** and **grouping rule** with ``--select inner``: an inner
  leave-one-scene-out over the two training scenes A and B. One run trains on the
  simulated data + A and is scored after every epoch on B; another on the simulated data
  + B, scored on A (``groupdet.train.train(monitor=...)``; constant learning rate); the
  (epoch count, rule) with the best mean F1@2/3 of the two is chosen, the rule among
  ``groupdet.checkpoint.K_MODES`` with linkage at each cut of
  ``groupdet.train.LINKAGE_CUTS`` (``DetectorConfig.linkage_cut``); then one run trains on
  all training data for that many epochs with that rule (constant rate, last epoch kept)
  and is scored once on the held-out scene. An inner run depends on its training data
  only, so a row's three cells share three of them (``RUNS/ROW/inner/seedS/train-X``, X
  the real scene trained on); each run is scored on the UCY scenes it is not trained on,
  and a cell reads only the scores of its own training scenes. ``sim`` rows: one run on
  the simulated data, scored on A and on B. With ``--val``, the inner runs also score the
  simulated validation sequences, and each cell's ``chosen.inner.comparison`` tells how
  the ``sim-val`` rule would have done on the inner folds.
* ``--select sim-val`` (the default, see :data:`DEFAULT_SELECTION`): **epoch** (the best checkpoint), **k rule** (each of
  ``groupdet.checkpoint.K_MODES``) and the learning-rate drops (reduce on plateau): on the
  ``--val`` windows, held-out simulated sequences; per epoch the best k mode on validation,
  the best (epoch, k mode) pair kept (``groupdet.train``). A ``--val`` spec naming a UCY scene
  (or a copy of one) is refused. Without ``--val``: no validation at all, a constant learning
  rate, the last epoch, and the k rule fixed before any run (the row's ``k_mode``, else
  :data:`A_PRIORI_K_MODE`).
* A row with ``data.val_block`` (the ``real-val`` rows) validates, in place of ``--val``,
  on the last ``val_block`` share of each of its real training scenes (:func:`block_split`):
  the same three choices as ``sim-val``, on real windows that are not trained on and share
  no frame with a training window. Rows without real data keep ``--val``.
* **Model size, loss weights, learning rate, epochs, every other setting**: fixed in this
  file (:data:`BASE` and the rows) before the runs; one row per setting, all reported.
* **Baseline parameters**: for each held-out scene, the point of the baseline's grid
  (``groupdet.baselines.TUNING_GRIDS``) with the best mean F1@2/3 on the windows with a
  labelled group of the *two training scenes*; then scored once on the held-out scene.
* **Reference threshold baseline**: the published leave-one-scene-out figures of
  ``docs/metrics.md`` (tuned there over five ETH/UCY scenes), quoted, not recomputed; the
  recomputed counterpart is ``baseline:threshold``.
* **The "Done when" checks** use fixed rows, per recipe family (:data:`CHECK_FAMILIES`,
  each fixed before its runs, not the best row afterwards): the family's sim + real row read
  with the ground-plane symmetry is its learned detector, and its sim + real, real-only and
  sim-only rows are compared. The default recipe (``sim+real``, ``real``, ``sim``) is always
  checked; another family when the run has all of its rows.

Runs: ``RUNS/ROW/SCENE/seedS/`` holds ``best.pt``, ``last.pt``, ``history.json``,
``run.json`` (the run's settings, written first) and ``done.json`` (the marker, with the
scores). A run with ``best.pt`` and ``done.json`` is skipped on rerun; one with only
``last.pt`` resumes; a run folder made with other settings is an error (delete it or use
another ``--runs``). A row without real data (``sim``, ``dr``) trains one run per seed with
``--select sim-val``: its cells of the other held-out scenes score that run's checkpoint
(their ``done.json`` names it, ``"trained_in"``). ``--workers N`` runs N cells in parallel
processes, each with one torch / BLAS thread; they watch the script and exit when it is
killed (every file a run writes is written atomically, so a rerun resumes from what is there).

Output: ``--json OUT`` (every run's scores, choices, settings and timings; per row and
scene the mean, std (ddof 1), min and max over seeds; the baselines' chosen parameters;
the checks), and on stdout the markdown tables (rows x scenes, F1@2/3 mean +- std, windows
with a labelled group first, then all windows) and the three checks as PASS / FAIL lines.
``--quick``: plumbing only (1 seed, 1 epoch, a tiny model, a few windows, 2 values per grid
axis); its numbers mean nothing.

Adding a row is one line in :data:`ROWS`: a name, the data (one of :data:`DATA_KINDS`), overrides of :data:`BASE` (any field of ``DetectorConfig``, ``TrainConfig``,
``LossConfig``, ``AugmentConfig`` or :class:`DataSettings`, bare when the name is unique,
else ``model.X`` / ``train.X`` / ``loss.X`` / ``augment.X`` / ``data.X``; CLI spellings
such as ``pos-weight`` or ``w-bce`` work too) and a description.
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
from dataclasses import asdict, dataclass, fields, replace  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, ClassVar  # noqa: E402

import numpy as np  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from groupdet import __version__  # noqa: E402
from groupdet.augment import AugmentConfig  # noqa: E402
from groupdet.baselines import BASELINES, TUNING_GRIDS  # noqa: E402
from groupdet.blend import BLEND_PREFIX  # noqa: E402
from groupdet.checkpoint import K_MODES  # noqa: E402
from groupdet.datasets.biwi import UCY_SCENES, ucy_scene_dir  # noqa: E402
from groupdet.datasets.spec import load_samples, parse_data_spec, parse_weighted_spec  # noqa: E402
from groupdet.environment import software  # noqa: E402
from groupdet.errors import GroupdetError, did_you_mean  # noqa: E402
from groupdet.fileio import atomic_write_text, check_output_file  # noqa: E402
from groupdet.losses import LossConfig  # noqa: E402
from groupdet.metrics import GroupingScores  # noqa: E402
from groupdet.nn.config import ABLATIONS, DetectorConfig  # noqa: E402
from groupdet.params import Interval, Validated  # noqa: E402

SCENES = ("zara01", "zara02", "students03")
#: What a row trains on: "real" = the two training scenes, "sim" = the ``--sim`` specs, "dr" =
#: the ``--sim-dr`` specs (domain-randomised simulated crowds, ``simcrowd generate
#: --randomize``), alone or with the real scenes.
DATA_KINDS = ("sim", "real", "sim+real", "dr", "dr+real")


@dataclass(frozen=True)
class DataSettings(Validated):
    """How training windows are cut (the script's own settings, ``data.X`` in a row).

    Args:
        train_key_every: ETH/UCY training windows every K annotation steps (overlapping;
            evaluation and validation always use the protocol's 5).
        max_windows: most training windows per set (evenly spaced; 0 = all). ``--quick``.
        max_eval_windows: most key frames of the held-out scene, of each baseline tuning
            scene and of the validation data (evenly spaced; 0 = all). ``--quick`` only.
        val_block: real validation blocks (:func:`block_split`): the last ``val_block``
            share of each real training scene's key frames validates the run in place of
            ``--val`` (the best epoch, the k rule and the learning-rate drops are chosen
            on them) and is not trained on; no frame is in both a training and a
            validation window. 0 = off (``--val``). A row without real training data
            keeps ``--val``: it may not see a real scene.
    """

    train_key_every: int = 3
    max_windows: int = 0
    max_eval_windows: int = 0
    val_block: float = 0.0

    constraints: ClassVar = {
        "train_key_every": [Interval(int, 1, None)],
        "max_windows": [Interval(int, 0, None)],
        "max_eval_windows": [Interval(int, 0, None)],
        "val_block": [Interval(float, 0, 0.5, closed="left")],
    }


#: The default recipe every row starts from: the shipped model's settings
#: (``docs/detector.md``, "The shipped model"). k_mode None = chosen on --val.
BASE: dict[str, Any] = {
    "epochs": 25,
    "lr": 5e-3,
    "batch_size": 8,
    "lstm_hidden": 32,
    "dim": 32,
    "heads": 4,
    "layers": 2,
    "loss.bce": 1.0,
    "loss.eig": 0.01,
    "loss.count": 0.01,
    "crop": 24,
    "train_key_every": 3,
    "k_mode": None,
}

#: The k rule without --val (fixed before any run): the number of connected components of
#: the affinity above 0.5, the shipped model's rule.
A_PRIORI_K_MODE = "components"


@dataclass(frozen=True)
class Row:
    """One row of the table: ``data`` one of :data:`DATA_KINDS`, ``overrides`` of :data:`BASE`.

    ``runs_of``: the row trains nothing of its own but reads runs of that row (with its
    data and overrides), trained where that row's cells are (``RUNS/ROW/SCENE/seedS``;
    finished ones are read, not trained again). With ``members`` > 1 it is a deep
    ensemble: the cell of seed s averages the affinities of that row's runs of seeds s,
    s + :data:`ENSEMBLE_SEED_STEP`, s + 2 x :data:`ENSEMBLE_SEED_STEP`, ...
    (``groupdet.detector.load_ensemble``). With ``cut_on_val`` (one member) it reads the
    run of seed s with average linkage at the cut of ``groupdet.train.LINKAGE_CUTS`` that
    scores best on ``--val`` (:func:`choose_cut`).

    ``init_from``: fine-tuning. Each run starts from the ``best.pt`` of that row's run of the
    same seed (a row without real data, so one run per seed; name both rows in ``--rows``:
    the runs this row starts from are trained first, in the same invocation), with the same
    architecture (``groupdet.train.train(init=...)``). ``validate=False``: no validation
    while the row trains (a constant learning rate, the last epoch kept, the k rule the
    row's ``k_mode``).

    ``blend``: a baseline's name (one of ``groupdet.baselines.BASELINES``): the row reads the
    run of seed s blended with that baseline (``groupdet.blend.Blend``: the two affinities
    averaged with equal weights, average linkage at 0.5), the baseline's parameters tuned on
    the two training scenes exactly as its own row's (:func:`pick_params`).

    ``adapt_spacing``: the row reads the run of seed s on the held-out scene with its spacing
    adapted at test time (``groupdet.spacing.adapt_spacing``, log E28): every box centre of
    the scene multiplied by one factor, box sizes kept, so that its median nearest-neighbour
    distance at the key frames equals that of the run's training windows
    (:func:`training_spacing`). No label of the held-out scene is read. The base row may be
    simulated-only; it must then be in ``--rows`` too (its runs are shared across scenes).
    """

    name: str
    data: str
    overrides: Mapping[str, Any]
    description: str
    runs_of: str | None = None
    members: int = 1
    cut_on_val: bool = False
    init_from: str | None = None
    validate: bool = True
    blend: str | None = None
    adapt_spacing: bool = False


#: An ensemble cell of seed s has members of seeds s, s + 3, s + 6, ...: with ``--seeds
#: 0,1,2`` the three ensembles share no member and their first members are the base row's
#: own cells.
ENSEMBLE_SEED_STEP = 3


_ABLATION_TEXT = {
    "gat": "GAT layers instead of the graph transformer",
    "no_euclidean": "no feature distance D_E (affinity MLP on [H_i, H_j, D])",
    "no_motion": "key-frame box only, no track",
    "no_residual": "H_N = H' instead of H + H'",
}

_PRIOR_PER_WINDOW = {"affinity_prior": 0.05, "loss.per_window": True}

ROWS: tuple[Row, ...] = (
    Row(
        "sim+real", "sim+real", {}, "the default recipe: simulated crowds + the two training scenes"
    ),
    Row("real", "real", {}, "the two training scenes only"),
    Row("sim", "sim", {}, "simulated crowds only (zero-shot on every real scene)"),
    Row(
        "paper-size",
        "sim+real",
        {"layers": 5, "heads": 8, "dim": 104},
        "the paper's size: 5 layers x 8 heads, width 104",
    ),
    *(
        Row(a, "sim+real", {f: True}, f"ablation: {_ABLATION_TEXT.get(a, a)}")
        for a, f in ABLATIONS.items()
    ),
    # The options beyond the paper (docs/detector.md, "Options beyond the paper"), one each.
    Row(
        "motion",
        "sim+real",
        {"node_input": "motion"},
        "option: scene-invariant motion input instead of boxes",
    ),
    Row(
        "pairs",
        "sim+real",
        {"pair_features": True},
        "option: the baselines' pair statistics next to D",
    ),
    Row(
        "motion+pairs",
        "sim+real",
        {"node_input": "motion", "pair_features": True},
        "options: motion input and pair statistics",
    ),
    Row(
        "per-window",
        "sim+real",
        {"loss.per_window": True},
        "option: BCE averaged per window, then over windows",
    ),
    Row(
        "prior",
        "sim+real",
        {"affinity_prior": 0.05},
        "option: affinity output bias initialised at the prior 0.05",
    ),
    Row(
        "real prior",
        "real",
        {"affinity_prior": 0.05},
        "the two training scenes only, affinity prior 0.05",
    ),
    Row("sim prior", "sim", {"affinity_prior": 0.05}, "simulated crowds only, affinity prior 0.05"),
    # The two options that made training reliable and balanced (log E6, E8), together; with
    # the fixed simulated sequences, with domain-randomised ones (--sim-dr), and without.
    Row(
        "prior per-window",
        "sim+real",
        _PRIOR_PER_WINDOW,
        "options: affinity prior 0.05 and per-window BCE",
    ),
    Row(
        "real prior per-window",
        "real",
        _PRIOR_PER_WINDOW,
        "the two training scenes only, affinity prior 0.05, per-window BCE",
    ),
    Row(
        "sim prior per-window",
        "sim",
        _PRIOR_PER_WINDOW,
        "simulated crowds only, affinity prior 0.05, per-window BCE",
    ),
    Row(
        "dr+real prior per-window",
        "dr+real",
        _PRIOR_PER_WINDOW,
        "domain-randomised simulated crowds (--sim-dr) + the two training scenes, affinity prior 0.05, per-window BCE",
    ),
    Row(
        "dr prior per-window",
        "dr",
        _PRIOR_PER_WINDOW,
        "domain-randomised simulated crowds only (--sim-dr), affinity prior 0.05, per-window BCE",
    ),
    Row(
        "prior per-window pairs",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "pair_features": True},
        "options: prior per-window with the baselines' pair statistics next to D",
    ),
    Row(
        "prior per-window motion",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "node_input": "motion"},
        "options: prior per-window with the scene-invariant motion input",
    ),
    # The paper's ablation flags on that recipe (where training no longer gets stuck).
    *(
        Row(
            f"prior per-window {a}",
            "sim+real",
            {**_PRIOR_PER_WINDOW, f: True},
            f"ablation of prior per-window: {_ABLATION_TEXT.get(a, a)}",
        )
        for a, f in ABLATIONS.items()
    ),
    # The paper's epoch count (50) on that recipe: at 25 epochs a third of its runs were still
    # improving on --val at the last epoch, at the first learning rate (log E14).
    Row(
        "prior per-window 50",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "epochs": 50},
        "prior per-window trained for the paper's 50 epochs instead of 25",
    ),
    Row(
        "real prior per-window 50",
        "real",
        {**_PRIOR_PER_WINDOW, "epochs": 50},
        "the two training scenes only, prior per-window, 50 epochs",
    ),
    Row(
        "sim prior per-window 50",
        "sim",
        {**_PRIOR_PER_WINDOW, "epochs": 50},
        "simulated crowds only, prior per-window, 50 epochs",
    ),
    Row(
        "prior per-window paper-size",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "layers": 5, "heads": 8, "dim": 104},
        "prior per-window at the paper's size: 5 layers x 8 heads, width 104",
    ),
    # Model selection on real data the run is not trained on (log E16): the last fifth of
    # each real training scene chooses the epoch and the k rule, not --val's simulated
    # sequences (their F1 is .6-.7 for checkpoints that score .8-.9 on the real scenes).
    Row(
        "prior per-window real-val",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "val_block": 0.2},
        "prior per-window, validated on the last fifth of each real training scene instead of --val",
    ),
    Row(
        "real prior per-window real-val",
        "real",
        {**_PRIOR_PER_WINDOW, "val_block": 0.2},
        "the two training scenes only, prior per-window, validated on the last fifth of each",
    ),
    Row(
        "prior per-window pairs real-val",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "pair_features": True, "val_block": 0.2},
        "prior per-window with the pair statistics, validated on the last fifth of each real training scene",
    ),
    # A deep ensemble of the shipped recipe (log E17): the affinities of three runs of
    # different seeds averaged before grouping.
    Row(
        "prior per-window x3",
        "sim+real",
        _PRIOR_PER_WINDOW,
        "deep ensemble: three prior per-window runs (seeds s, s+3, s+6), their affinities averaged",
        runs_of="prior per-window",
        members=3,
    ),
    # The same runs grouped by average linkage at the cut that scores best on --val, not at
    # 0.5 (log E18): the affinities are not calibrated across scenes.
    Row(
        "prior per-window cut",
        "sim+real",
        _PRIOR_PER_WINDOW,
        "prior per-window's runs, average linkage at the cut chosen on --val among LINKAGE_CUTS",
        runs_of="prior per-window",
        cut_on_val=True,
    ),
    # Weight averaging along the training trajectory (log E19): every epoch validates and
    # keeps an exponential moving average of the weights (decay 0.998 a step, about five
    # epochs), the flatter-minimum remedy of domain generalisation (SWA, SWAD).
    Row(
        "prior per-window ema",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "weight_ema": 0.998},
        "prior per-window, an exponential moving average of the weights validated and kept (decay 0.998)",
    ),
    Row(
        "real prior per-window ema",
        "real",
        {**_PRIOR_PER_WINDOW, "weight_ema": 0.998},
        "the two training scenes only, prior per-window, weight average (decay 0.998)",
    ),
    Row(
        "sim prior per-window ema",
        "sim",
        {**_PRIOR_PER_WINDOW, "weight_ema": 0.998},
        "simulated crowds only, prior per-window, weight average (decay 0.998)",
    ),
    Row(
        "prior per-window ema cut",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "weight_ema": 0.998},
        "prior per-window ema's runs, average linkage at the cut chosen on --val among LINKAGE_CUTS",
        runs_of="prior per-window ema",
        cut_on_val=True,
    ),
    # Simulated pretraining, then real fine-tuning (log E20): the sim-only run of the seed,
    # trained further on the two training scenes alone at a tenth of the learning rate for a
    # fixed 10 epochs (no validation: the simulated sequences would reward staying simulated),
    # the last epoch kept, grouped by linkage at 0.5 (the rule every prior per-window run chose);
    # and the same with the simulated crowds kept in the fine-tuning data.
    Row(
        "prior per-window finetune",
        "real",
        {"loss.per_window": True, "epochs": 10, "lr": 5e-4, "k_mode": "linkage"},
        "sim prior per-window's run of the seed, fine-tuned on the two training scenes: 10 epochs at lr 5e-4, "
        "no validation, last epoch, average linkage at 0.5",
        init_from="sim prior per-window",
        validate=False,
    ),
    Row(
        "prior per-window finetune+sim",
        "sim+real",
        {"loss.per_window": True, "epochs": 10, "lr": 5e-4, "k_mode": "linkage"},
        "sim prior per-window's run of the seed, fine-tuned on the simulated crowds and the two training scenes: "
        "10 epochs at lr 5e-4, no validation, last epoch, average linkage at 0.5",
        init_from="sim prior per-window",
        validate=False,
    ),
    # The learned detector blended with a hand-made rule (log E21): each prior per-window run's
    # affinity averaged with that of a baseline tuned on the same two training scenes, both
    # calibrated to 0.5 at their cut, grouped by average linkage at 0.5. Nothing trained.
    Row(
        "prior per-window + proximity",
        "sim+real",
        _PRIOR_PER_WINDOW,
        "prior per-window's runs, affinity averaged with baseline:proximity's (tuned on the training scenes), linkage at 0.5",
        runs_of="prior per-window",
        blend="proximity",
    ),
    Row(
        "prior per-window + threshold",
        "sim+real",
        _PRIOR_PER_WINDOW,
        "prior per-window's runs, affinity averaged with baseline:threshold's (tuned on the training scenes), linkage at 0.5",
        runs_of="prior per-window",
        blend="threshold",
    ),
    # The pair statistics with the k rule fixed to average linkage (log E22): with them --val
    # chose the count or components rule on zara01 (E13), where every box-only run chose linkage.
    Row(
        "prior per-window pairs linkage",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "pair_features": True, "k_mode": "linkage"},
        "prior per-window with the pair statistics, average linkage at 0.5 (the epoch chosen on --val)",
    ),
    Row(
        "prior per-window pairs linkage + proximity",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "pair_features": True, "k_mode": "linkage"},
        "prior per-window pairs linkage's runs, affinity averaged with baseline:proximity's, linkage at 0.5",
        runs_of="prior per-window pairs linkage",
        blend="proximity",
    ),
    # The track distance over the frames both people are seen (log E23): OSPA's cut-off
    # counts a frame where only one of the two is tracked as maximal distance, and the
    # network's misses concentrate on pairs present together for part of the window (E21).
    Row(
        "prior per-window shared",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "distance_frames": "shared"},
        "prior per-window with the track distance D averaged over the frames both are seen",
    ),
    Row(
        "real prior per-window shared",
        "real",
        {**_PRIOR_PER_WINDOW, "distance_frames": "shared"},
        "the two training scenes only, prior per-window, D over the frames both are seen",
    ),
    Row(
        "sim prior per-window shared",
        "sim",
        {**_PRIOR_PER_WINDOW, "distance_frames": "shared"},
        "simulated crowds only, prior per-window, D over the frames both are seen",
    ),
    Row(
        "prior per-window shared + proximity",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "distance_frames": "shared"},
        "prior per-window shared's runs, affinity averaged with baseline:proximity's, linkage at 0.5",
        runs_of="prior per-window shared",
        blend="proximity",
    ),
    # A linear path beside the affinity MLP (log E24): in the simulated-only run of seed 1,
    # stuck on the base-rate plateau in every recipe, the ReLU units that would raise a close
    # pair's affinity are switched off.
    Row(
        "sim prior per-window skip",
        "sim",
        {**_PRIOR_PER_WINDOW, "affinity_skip": True},
        "simulated crowds only, prior per-window, a linear path beside the affinity MLP",
    ),
    # The rate drops that lock a stuck run in (log E25): no drop in 25 epochs.
    Row(
        "sim prior per-window constant",
        "sim",
        {**_PRIOR_PER_WINDOW, "lr_patience": 1000},
        "simulated crowds only, prior per-window, a constant learning rate",
    ),
    Row(
        "prior per-window constant",
        "sim+real",
        {**_PRIOR_PER_WINDOW, "lr_patience": 1000},
        "prior per-window, a constant learning rate",
    ),
    Row(
        "real prior per-window constant",
        "real",
        {**_PRIOR_PER_WINDOW, "lr_patience": 1000},
        "the two training scenes only, prior per-window, a constant learning rate",
    ),
    Row(
        "sim prior per-window skip constant",
        "sim",
        {**_PRIOR_PER_WINDOW, "affinity_skip": True, "lr_patience": 1000},
        "simulated crowds only, prior per-window, the linear affinity path and a constant learning rate",
    ),
    # Training with the distances between people scaled (log E30): each window's centres
    # scaled about the key-frame centroid by up to 1.3x either way (augment.scale 0.3, the
    # range of the simulated group spacing's domain randomisation, docs/training-data.md).
    *(
        Row(
            f"{prefix}prior per-window scaled",
            data,
            {**_PRIOR_PER_WINDOW, "augment.scale": 0.3},
            f"{prefix}prior per-window, distances between people scaled by up to 1.3x either way in training",
        )
        for prefix, data in (("", "sim+real"), ("real ", "real"), ("sim ", "sim"))
    ),
    # Test-time spacing adaptation (log E28): the held-out scene stretched or shrunk about the
    # origin so that its median nearest-neighbour distance (no label read) equals that of the
    # run's training windows; the same runs, nothing trained.
    *(
        Row(
            f"{prefix}prior per-window spacing",
            data,
            _PRIOR_PER_WINDOW,
            f"{prefix}prior per-window's runs, the held-out scene's spacing adapted to the training windows' at test time",
            runs_of=f"{prefix}prior per-window",
            adapt_spacing=True,
        )
        for prefix, data in (("", "sim+real"), ("real ", "real"), ("sim ", "sim"))
    ),
    Row("weight-decay", "sim+real", {"weight_decay": 1e-4}, "option: Adam L2 penalty 1e-4"),
    Row(
        "linkage",
        "sim+real",
        {"k_mode": "linkage"},
        "option: average linkage on 1 - Y' cut at 0.5 instead of spectral clustering",
    ),
)

#: Every learned cell is scored twice: as trained (the row) and read with
#: ``symmetry="ground"`` (the row's name + this suffix; groupdet.symmetry).
GROUND_SUFFIX = " +ground"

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
#: has all of its rows; the default recipe's comes first.
CHECK_FAMILIES: dict[str, dict[str, str]] = {
    "default recipe": CHECK_ROWS,
    "prior": _family("prior", "sim prior", "real prior"),
    "prior per-window": _family(
        "prior per-window", "sim prior per-window", "real prior per-window"
    ),
    "prior per-window, randomised sim": _family(
        "dr+real prior per-window", "dr prior per-window", "real prior per-window"
    ),
    "prior per-window, 50 epochs": _family(
        "prior per-window 50", "sim prior per-window 50", "real prior per-window 50"
    ),
    # The simulated-only row cannot validate on real blocks; it keeps --val (the same runs
    # as family "prior per-window").
    "prior per-window, real validation blocks": _family(
        "prior per-window real-val", "sim prior per-window", "real prior per-window real-val"
    ),
    "prior per-window, weight averaging": _family(
        "prior per-window ema", "sim prior per-window ema", "real prior per-window ema"
    ),
    "prior per-window, simulated pretraining + real fine-tuning": _family(
        "prior per-window finetune", "sim prior per-window", "real prior per-window"
    ),
    "prior per-window, constant rate": _family(
        "prior per-window constant",
        "sim prior per-window constant",
        "real prior per-window constant",
    ),
    "prior per-window, D over shared frames": _family(
        "prior per-window shared", "sim prior per-window shared", "real prior per-window shared"
    ),
    "prior per-window, distances scaled in training": _family(
        "prior per-window scaled", "sim prior per-window scaled", "real prior per-window scaled"
    ),
    "prior per-window, spacing adapted at test time": _family(
        "prior per-window spacing", "sim prior per-window spacing", "real prior per-window spacing"
    ),
}
SIM_RATIO = 0.95

#: How a row with ``adapt_spacing`` and the baselines' ``spacing`` readings adapt the held-out
#: scene (fixed before log E28's runs; recorded in the runs' settings).
SPACING_RULE = (
    "every box centre of the held-out scene times one factor, box sizes kept, so that its median "
    "nearest-neighbour key-frame distance equals the median over the training windows (learned rows: "
    "every window of every training set, unweighted; baselines: the protocol windows of the two "
    "training scenes); groupdet.spacing.adapt_spacing"
)
#: The suffix of a baseline's row read with the held-out scene's spacing adapted.
SPACING_SUFFIX = " spacing"

#: Published reference threshold baselines (docs/metrics.md): F1@2/3, leave-one-scene-out
#: over five ETH/UCY scenes. Quoted, not recomputed.
REFERENCE = {
    "reference threshold (published, distance + velocity)": {
        "with_groups": {"zara01": 0.870, "zara02": 0.733, "students03": 0.821},
        "all": {"zara01": 0.882, "zara02": 0.754, "students03": 0.821},
    },
}

#: --quick: what replaces the recipe (a tiny model, one epoch, a few windows).
QUICK = {
    "epochs": 1,
    "lstm_hidden": 8,
    "dim": 8,
    "heads": 2,
    "layers": 1,
    "max_windows": 16,
    "max_eval_windows": 12,
}
QUICK_GRID_VALUES = 2

METRICS = ("f1_23", "f1_1", "gmitre_f1", "pairwise_f1", "ari")
WINDOW_SETS = ("with_groups", "all")


# ----------------------------------------------------------------------------- settings
_SECTIONS = {
    "model": DetectorConfig,
    "train": None,
    "loss": LossConfig,
    "augment": AugmentConfig,
    "data": DataSettings,
}
_ALIASES = {"w_bce": "loss.bce", "w_eig": "loss.eig", "w_count": "loss.count"}
_NOT_SETTABLE = {
    "seed": "runs take their seeds from --seeds",
    "threads": "runs use one thread each",
}


def _train_fields() -> list[str]:
    from groupdet.train import TrainConfig

    return [f.name for f in fields(TrainConfig) if f.name not in ("loss", "augment")]


def _section_fields() -> dict[str, list[str]]:
    return {
        name: (_train_fields() if cls is None else [f.name for f in fields(cls)])
        for name, cls in _SECTIONS.items()
    }


def resolve_key(key: str) -> tuple[str, str]:
    """A row's override key -> ``(section, field)``; raises ``ValueError`` with a hint."""
    text = key.strip().lstrip("-").replace("-", "_")
    text = _ALIASES.get(text, text)
    table = _section_fields()
    section, dot, name = text.rpartition(".")
    if dot:
        if section not in table:
            raise ValueError(
                f"setting {key!r}: unknown section {section!r}; {did_you_mean(section, table)}"
            )
        if name not in table[section]:
            raise ValueError(
                f"setting {key!r}: {did_you_mean(name, table[section], f'{section} fields:')}"
            )
        hits = [section]
    else:
        hits = [s for s, names in table.items() if name in names]
        if not hits:
            everything = {n for names in table.values() for n in names} | set(_ALIASES)
            raise ValueError(f"setting {key!r}: unknown; {did_you_mean(name, everything)}")
        if len(hits) > 1:
            raise ValueError(
                f"setting {key!r}: ambiguous, write one of "
                + ", ".join(f"{s}.{name}" for s in hits)
            )
    if name in _NOT_SETTABLE and hits[0] == "train":
        raise ValueError(f"setting {key!r}: not settable in a row ({_NOT_SETTABLE[name]})")
    return hits[0], name


@dataclass(frozen=True)
class Recipe:
    """A row's resolved settings (the seed is set per run)."""

    model: Any
    train: Any
    data: DataSettings

    def as_dict(self) -> dict[str, Any]:
        return {
            "model": self.model.to_dict(),
            "train": self.train.to_dict(),
            "data": asdict(self.data),
        }


def make_recipe(overrides: Sequence[Mapping[str, Any]], val: bool) -> Recipe:
    """Layer ``overrides`` (first to last) and build validated configs.

    Raises:
        ValueError: an unknown or ambiguous key, or a value a config rejects.
    """
    from groupdet.train import TrainConfig

    by_section: dict[str, dict[str, Any]] = {s: {} for s in _SECTIONS}
    for layer in overrides:
        for key, value in layer.items():
            section, name = resolve_key(key)
            by_section[section][name] = value
    try:
        model = DetectorConfig(**by_section["model"])
        loss = LossConfig(**by_section["loss"])
        augment = AugmentConfig(**by_section["augment"])
        train = dict(by_section["train"])
        if not val and train.get("k_mode") is None:
            train["k_mode"] = A_PRIORI_K_MODE
        cfg = TrainConfig(**train, loss=loss, augment=augment, threads=1)
        data = DataSettings(**by_section["data"])
    except (GroupdetError, TypeError) as exc:
        raise ValueError(str(exc)) from None
    return Recipe(model, cfg, data)


#: Recipe fields added after runs were made, at the value that behaves as before: a recipe
#: with such a field at this value has the fingerprint it had before the field existed.
LATER_DEFAULTS: dict[str, dict[str, Any]] = {
    "model": {"distance_frames": "union", "affinity_skip": False},
    "train": {"affinity_prior": 0.0, "weight_ema": 0.0},
    "train.augment": {"scale": 0.0},
    "data": {"val_block": 0.0},
}


def _fingerprint(settings: Mapping[str, Any]) -> str:
    settings = dict(settings)
    recipe = settings.get("recipe")
    if isinstance(recipe, Mapping):
        recipe = {k: dict(v) if isinstance(v, Mapping) else v for k, v in recipe.items()}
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


# ----------------------------------------------------------------------------- data (per process)
def _spaced(items: Sequence, limit: int) -> list:
    """``limit`` evenly spaced items (all when ``limit`` is 0 or larger than ``len``)."""
    if not limit or len(items) <= limit:
        return list(items)
    idx = np.linspace(0, len(items) - 1, limit).round().astype(int)
    return [items[i] for i in idx]


@functools.cache
def _samples(spec: str, key_every: int | None, limit: int) -> tuple:
    return tuple(_spaced(load_samples(spec, key_every=key_every), limit))


def _windows(spec: str, key_every: int | None, limit: int) -> list:
    return [s.window for s in _samples(spec, key_every, limit)]


def _val_windows(specs: Sequence[str], data: DataSettings) -> list:
    """The ``--val`` windows of ``specs``, as the protocol cuts them (``data.max_eval_windows``
    of each at most)."""
    return [w for spec in specs for w in _windows(spec, None, data.max_eval_windows)]


def block_split(train: Sequence, protocol: Sequence, share: float) -> tuple[list, list, int]:
    """Split one real scene into a training part and a later validation block.

    Args:
        train: the scene's training windows (``TrackWindow``, cut every
            ``train_key_every`` annotation steps).
        protocol: the same scene's windows as the protocol cuts them (every 5 steps).
        share: the share of the protocol key frames, the last ones, that the block covers.

    Returns:
        ``(train windows, validation windows, first frame of the block)``: the block starts
        at the key frame ``cut`` below which ``1 - share`` of the protocol key frames lie; a
        training window is kept when its key frame (its last frame) is before ``cut``, a
        protocol window joins the block when its first frame is at or after ``cut``. So no
        frame is in both, and the windows that would straddle ``cut`` are in neither.
    """
    keys = sorted(int(w.key_frame) for w in protocol)
    if not keys:
        return list(train), [], 0
    cut = keys[min(len(keys) - 1, int(round((1.0 - share) * len(keys))))]
    return (
        [w for w in train if int(w.key_frame) < cut],
        [w for w in protocol if int(w.frames[0]) >= cut],
        cut,
    )


def cell_data(cell: Mapping[str, Any]) -> tuple[list, list, list[dict[str, Any]]]:
    """A cell's training sets, validation windows and, with ``data.val_block``, where each
    real scene was split: ``(TrainingSet list, windows, [{"scene", "cut_frame",
    "train_windows", "val_windows"}])``. Without real validation blocks the validation
    windows are ``--val``'s."""
    from groupdet.train import TrainingSet

    data = cell["recipe"].data
    blocks = data.val_block > 0 and bool(real_specs(cell["train_sets"]))
    sets, val, split = [], [], []
    for spec, weight in cell["train_sets"]:
        windows = _windows(spec, data.train_key_every, 0 if blocks else data.max_windows)
        if blocks and spec.startswith("ucy:"):
            windows, block, cut = block_split(windows, _windows(spec, None, 0), data.val_block)
            windows, block = (
                _spaced(windows, data.max_windows),
                _spaced(block, data.max_eval_windows),
            )
            split.append(
                {
                    "scene": spec,
                    "cut_frame": cut,
                    "train_windows": len(windows),
                    "val_windows": len(block),
                }
            )
            val += block
        elif blocks:
            windows = _spaced(windows, data.max_windows)
        sets.append(TrainingSet(spec, windows, weight))
    if not blocks:
        val = _val_windows(cell["val"], data)
    return sets, val, split


def _init_worker(watch: bool = False) -> None:
    """A worker process's set-up: one torch thread and, in a pool (``watch``), an exit
    within 0.5 s of the script's death (``groupdet.workers.exit_with_parent``: ``kill`` or
    ``kill -9`` of the script, which unlike Ctrl-C does not reach the workers), instead of
    training on into the run folders a rerun would then share with it."""
    import torch

    from groupdet.workers import exit_with_parent

    torch.set_num_threads(1)
    if watch:
        exit_with_parent(os.getppid())


# ----------------------------------------------------------------------------- learned runs
def _scores(report) -> dict[str, dict[str, Any]]:
    """``{"with_groups": {...}, "all": {...}}`` of :data:`METRICS` plus window counts."""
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


def _k_rule(val: bool, k_mode: str | None, select: str = "sim-val", on: str = "--val") -> str:
    if select == "inner":
        return f"fixed by the row: {k_mode}" if k_mode else "best mean F1@2/3 of the inner folds"
    if not val:
        return f"fixed a priori (no --val): {k_mode}"
    return f"fixed by the row: {k_mode}" if k_mode else f"best on {on}"


SELECTIONS = ("inner", "sim-val")
#: The default selection (``--select``), decided on the inner folds' scores (not on a test
#: scene): judged on real training scenes they did not choose on, the (epoch, rule) picked
#: on held-out simulated sequences scored higher than the one picked on the other training
#: scene in 8 of the 9 cells measured, the same in the ninth (benchmarks/results/sim_to_real_log.md, E3).
DEFAULT_SELECTION = "sim-val"
SIM_VAL = "sim-val"


def real_specs(train_sets: Sequence[tuple[str, float]]) -> list[str]:
    """The UCY scenes (``ucy:NAME`` specs) among a cell's ``(spec, weight)`` training sets."""
    return [spec for spec, _ in train_sets if spec.startswith("ucy:")]


def inner_folds(train_sets: Sequence[tuple[str, float]], held_out: str) -> list[dict[str, Any]]:
    """The inner leave-one-scene-out folds of a cell (held-out test scene ``held_out``).

    With real training scenes A and B: fold "score on B" reads the run trained on
    everything but B (the simulated data + A, run name ``A``), fold "score on A" the run
    trained on the simulated data + B (run name ``B``). Simulated data only: both folds read
    the one run on it (run name ``sim``), scored on A and on B. Each fold is
    ``{"run": NAME, "train": [(spec, weight)], "scored_on": "ucy:V"}``; the test scene is
    neither trained on nor read. Runs depend on the training data only, so the three cells
    of a row share them (:func:`inner_runs`).
    """
    real = real_specs(train_sets)
    if not real:
        return [
            {"run": "sim", "train": list(train_sets), "scored_on": f"ucy:{s}"}
            for s in SCENES
            if s != held_out
        ]
    out = []
    for v in real:
        train = [t for t in train_sets if t[0] != v]
        name = "+".join(spec.split(":", 1)[1] for spec in real_specs(train))
        out.append({"run": name, "train": train, "scored_on": v})
    return out


def inner_runs(cells: Sequence[Mapping[str, Any]], runs: Path) -> list[dict[str, Any]]:
    """The inner runs the ``select == "inner"`` cells need, each once (a row's cells share
    them): ``{"row", "seed", "name", "train", "monitor", "recipe", "run_dir"}``. A run is
    scored (``monitor``) on every UCY scene it is not trained on; which of those scores a
    cell reads is :func:`inner_folds`' business (never its own test scene)."""
    out: dict[tuple, dict[str, Any]] = {}
    for c in cells:
        if c["select"] != "inner":
            continue
        for f in inner_folds(c["train_sets"], c["scene"]):
            key = (c["row"], c["seed"], f["run"])
            trained = {spec for spec, _ in f["train"]}
            job = {
                "row": c["row"],
                "seed": c["seed"],
                "name": f["run"],
                "train": f["train"],
                "monitor": [f"ucy:{s}" for s in SCENES if f"ucy:{s}" not in trained],
                "val": c["val"],
                "recipe": c["recipe"],
                "run_dir": str(
                    runs / c["row"] / "inner" / f"seed{c['seed']}" / f"train-{f['run']}"
                ),
            }
            out.setdefault(key, job)
    return list(out.values())


def share_simulated_runs(cells: Sequence[dict[str, Any]]) -> None:
    """Mark the cells that can reuse another cell's training run, in place.

    A row without real training data trains on the same data for every held-out scene
    (unless its simulated specs name :data:`HELD_OUT`, data made per fold); with
    ``--select sim-val`` (or no selection) nothing it chooses depends on that scene either, so
    its cells of one seed are one run. The first such cell (in scene order) trains it; each
    other one gets ``"trained_in"``, the first one's folder, and only scores its checkpoint on
    its own scene (:func:`run_cell`). With ``--select inner`` the epoch and rule depend on the
    held-out scene (the inner folds are the other two), so nothing is shared."""
    owners: dict[tuple, str] = {}
    for c in cells:
        if real_specs(c["train_sets"]) or c["select"] == "inner":
            continue
        # Simulated data made per fold ({held_out} specs) differs between scenes: not shared.
        key = (c["row"], c["seed"], tuple(map(tuple, c["train_sets"])))
        owner = owners.setdefault(key, c["run_dir"])
        if owner != c["run_dir"]:
            c["trained_in"] = owner


def link_initial_runs(cells: Sequence[dict[str, Any]]) -> None:
    """Give every cell of a fine-tuned row (``Row.init_from``) ``"init_run"``, the folder of
    the run it starts from (that row's cell of the same scene and seed, or the run that cell
    shares), in place; call after :func:`share_simulated_runs`. The cell waits for it."""
    by_key = {(c["row"], c["scene"], c["seed"]): c for c in cells}
    for c in cells:
        if c.get("init_from"):
            init = by_key[(c["init_from"], c["scene"], c["seed"])]
            c["init_run"] = init.get("trained_in") or init["run_dir"]


def inner_history(run_dir: str | Path) -> list[dict[str, Any]]:
    return json.loads((Path(run_dir) / "history.json").read_text())


def inner_k_modes(fixed: str | None) -> list[str]:
    """The ways of grouping the inner folds choose among: the k modes, with plain linkage
    (cut at 0.5) replaced by linkage at each of ``groupdet.train.LINKAGE_CUTS``
    (``"linkage@CUT"``); a row that fixes ``k_mode`` keeps it (linkage: its cut is still
    chosen)."""
    from groupdet.train import LINKAGE_CUTS

    cuts = [f"linkage@{c:g}" for c in LINKAGE_CUTS]
    if fixed == "linkage":
        return cuts
    if fixed:
        return [fixed]
    return [m for m in K_MODES if m != "linkage"] + cuts


def split_k_mode(mode: str) -> tuple[str, float | None]:
    """``"linkage@0.4"`` -> ``("linkage", 0.4)``; a plain k mode -> ``(mode, None)``."""
    name, at, cut = mode.partition("@")
    return (name, float(cut)) if at else (name, None)


def inner_curve(
    histories: Sequence[Sequence[Mapping[str, Any]]],
    folds: Sequence[Mapping[str, Any]],
    k_modes: Sequence[str],
) -> dict[str, list[float]]:
    """``{k_mode: [score per epoch]}``: the mean over folds of the monitored F1@2/3 of each
    fold's run on the fold's scene (NaN counts as 0); ``histories[i]`` is fold i's run's."""
    out = {}
    for m in k_modes:
        per_epoch = []
        for e in range(min(len(h) for h in histories)):
            vals = [
                np.nan_to_num(h[e]["monitor"][f["scored_on"]][m], nan=0.0)
                for h, f in zip(histories, folds)
            ]
            per_epoch.append(float(np.mean(vals)))
        out[m] = per_epoch
    return out


def pick_epoch_k(curve: Mapping[str, Sequence[float]]) -> tuple[int, str, float]:
    """``(epoch (1-based), k_mode, score)`` with the best score of ``curve``; ties: the
    earliest epoch, then the first k mode."""
    best = None
    for m, vals in curve.items():
        for e, v in enumerate(vals):
            if best is None or v > best[2] or (v == best[2] and e + 1 < best[0]):
                best = (e + 1, m, float(v))
    assert best is not None
    return best


def selection_comparison(
    histories: Sequence[Sequence[Mapping[str, Any]]],
    folds: Sequence[Mapping[str, Any]],
    k_modes: Sequence[str],
) -> dict[str, Any] | None:
    """How well each selection rule does on the inner folds, judged on real scenes it did
    not choose on (the test scene never enters): for fold i, the (epoch, k) picked by
    (a) the other inner fold's real scene ("inner") and (b) the held-out simulated
    sequences ``--val`` scored by fold i's run ("sim-val"), each scored on fold i's real
    scene. ``None`` without two folds or without ``--val``."""
    if len(folds) != 2 or any(SIM_VAL not in h[0]["monitor"] for h in histories):
        return None
    out: dict[str, Any] = {"inner": [], "sim-val": []}
    for i in range(2):
        h_i, h_j = histories[i], histories[1 - i]
        v_i, v_j = folds[i]["scored_on"], folds[1 - i]["scored_on"]
        own = {m: [np.nan_to_num(r["monitor"][v_i][m], nan=0.0) for r in h_i] for m in k_modes}
        cross = {m: [np.nan_to_num(r["monitor"][v_j][m], nan=0.0) for r in h_j] for m in k_modes}
        sim = {m: [np.nan_to_num(r["monitor"][SIM_VAL][m], nan=0.0) for r in h_i] for m in k_modes}
        for rule, curve in (("inner", cross), ("sim-val", sim)):
            e, m, _ = pick_epoch_k(curve)
            out[rule].append({"fold": v_i, "epoch": e, "k_mode": m, "f1_23": float(own[m][e - 1])})
    for rule in ("inner", "sim-val"):
        out[f"{rule}_mean"] = float(np.mean([x["f1_23"] for x in out[rule]]))
    return out


def inner_settings(job: Mapping[str, Any]) -> dict[str, Any]:
    """What an inner run's folder is made with (its fingerprint). The epoch count is left
    out: at a constant learning rate the first E epochs of a run do not depend on it, so a
    longer or shorter run of the same settings resumes or is cut (the cells read the first
    ``epochs`` of its history)."""
    recipe = job["recipe"].as_dict()
    recipe["train"] = {k: v for k, v in recipe["train"].items() if k != "epochs"}
    return {
        "row": job["row"],
        "seed": job["seed"],
        "recipe": recipe,
        "train": job["train"],
        "monitor": job["monitor"],
        "val": job["val"],
    }


def run_inner(job: dict[str, Any]) -> dict[str, Any]:
    """Train (or resume, or skip) one inner run: ``job["recipe"]``'s epochs on ``job["train"]``,
    scored after every epoch on its ``monitor`` scenes (and ``--val`` as ``"sim-val"``); a
    constant learning rate (no validation drives it), as in the final runs."""
    from groupdet.train import TrainingSet, train

    t0 = time.perf_counter()
    recipe: Recipe = job["recipe"]
    data = recipe.data
    out = Path(job["run_dir"])
    settings = inner_settings(job)
    hist = out / "history.json"
    if hist.is_file() and len(inner_history(out)) >= recipe.train.epochs:
        return {"kind": "inner", "run_dir": str(out), "status": "skipped (done)", "train_s": 0.0}
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(
        out / "run.json",
        json.dumps({**settings, "fingerprint": _fingerprint(settings)}, indent=1, default=str),
    )
    sets = [
        TrainingSet(spec, _windows(spec, data.train_key_every, data.max_windows), w)
        for spec, w in job["train"]
    ]
    monitor = {v: _windows(v, None, data.max_eval_windows) for v in job["monitor"]}
    val = _val_windows(job["val"], data)
    if val:
        monitor[SIM_VAL] = val
    cfg = replace(recipe.train, seed=job["seed"], k_mode=recipe.train.k_mode or A_PRIORI_K_MODE)
    train(
        recipe.model,
        sets,
        [],
        cfg,
        out,
        resume=(out / "last.pt").is_file(),
        progress=False,
        provenance={"benchmark": "sim_to_real", "row": job["row"], "inner_run": job["name"]},
        monitor=monitor,
    )
    return {
        "kind": "inner",
        "run_dir": str(out),
        "status": "trained",
        "train_s": time.perf_counter() - t0,
    }


def run_cell(cell: dict[str, Any]) -> dict[str, Any]:
    """Train (or resume, or skip) one row x scene x seed and score it on the held-out scene."""
    from groupdet.checkpoint import load_checkpoint
    from groupdet.train import train

    t_start = time.perf_counter()
    recipe: Recipe = cell["recipe"]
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
    sets, val, blocks = cell_data(cell)
    init = None
    if cell.get("init_run"):
        init = Path(cell["init_run"]) / "best.pt"
        if not (init.is_file() and (Path(cell["init_run"]) / "done.json").is_file()):
            raise RuntimeError(
                f"{cell['run_dir']}: the run it starts from, {cell['init_run']}, has not finished"
            )
    resume = (out / "last.pt").is_file()
    t0 = time.perf_counter()
    inner = None
    train_cfg = replace(recipe.train, seed=cell["seed"])
    if cell["select"] == "inner":
        folds = inner_folds(cell["train_sets"], cell["scene"])
        k_modes = inner_k_modes(recipe.train.k_mode)
        inner_dir = Path(cell["inner_dir"])
        histories = [
            inner_history(inner_dir / f"train-{f['run']}")[: recipe.train.epochs] for f in folds
        ]
        curve = inner_curve(histories, folds, k_modes)
        epoch_, k_, score_ = pick_epoch_k(curve)
        inner = {
            "folds": [
                {
                    "run": str(inner_dir / f"train-{f['run']}"),
                    "train": [t[0] for t in f["train"]],
                    "scored_on": f["scored_on"],
                }
                for f in folds
            ],
            "curve": curve,
            "epoch": epoch_,
            "k_mode": k_,
            "f1_23": score_,
            "comparison": selection_comparison(histories, folds, k_modes),
        }
        final_k, cut = split_k_mode(k_)
        train_cfg = replace(train_cfg, epochs=epoch_, k_mode=final_k)
        if cut is not None:
            recipe = replace(recipe, model=replace(recipe.model, linkage_cut=cut))
        val = []  # the final run: all training data, the chosen epochs and k rule, constant rate
    result = train(
        recipe.model,
        sets,
        val,
        train_cfg,
        out,
        resume=resume,
        progress=False,
        provenance={
            "benchmark": "sim_to_real",
            "row": cell["row"],
            "held_out": cell["scene"],
            "val": cell["val"],
        },
        init=init,
    )
    train_s = time.perf_counter() - t0
    ckpt = load_checkpoint(result.best_path)
    epoch = int(ckpt.provenance["epoch"])
    by_k = result.history[epoch - 1]["val_f1_23"] if result.history else {}
    if inner is not None:
        by_k = {m: c[epoch - 1] for m, c in inner["curve"].items()}
    held_out, eval_s = _held_out_scores(result.best_path, cell)
    record = {
        "row": cell["row"],
        "scene": cell["scene"],
        "seed": cell["seed"],
        "run_dir": str(out),
        "fingerprint": cell["fingerprint"],
        "train_sets": [
            {"name": s.name, "windows": len(s.windows), "weight": s.weight} for s in sets
        ],
        "val": (
            {"specs": [], "windows": len(val), "real_blocks": blocks}
            if blocks
            else {"specs": list(cell["val"]), "windows": len(val)}
        ),
        **({"init": ckpt.provenance.get("init")} if init is not None else {}),
        "chosen": {
            "epoch": epoch,
            "epochs": recipe.train.epochs,
            "k_mode": ckpt.k_mode,
            "linkage_cut": ckpt.config.linkage_cut if ckpt.k_mode == "linkage" else None,
            "selection": cell["select"],
            "k_rule": _k_rule(
                bool(val),
                recipe.train.k_mode,
                cell["select"],
                "the real validation blocks" if blocks else "--val",
            ),
            "epoch_rule": (
                "best mean F1@2/3 of the inner folds"
                if inner
                else "best on the real validation blocks"
                if blocks
                else "best on --val"
                if val
                else "last epoch (no --val)"
            ),
            "val_f1_23": inner["f1_23"] if inner else (None if not val else result.best_score),
            "val_f1_23_by_k": by_k,
            "inner": inner,
        },
        **held_out,
        "timings": {
            "train_s": train_s,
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
    """A cell of a row that reads another row's runs (``Row.runs_of``): train (or read) its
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
            cell["recipe"].data.max_eval_windows,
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
            "selection": cell["select"],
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
    the lower), and every cut's score (``{"0.5": F1, ...}``). One network pass."""
    from groupdet.checkpoint import load_checkpoint
    from groupdet.train import LINKAGE_CUTS, best_linkage_cut, linkage_cut_f1

    f1 = linkage_cut_f1(
        load_checkpoint(best).build(), _val_windows(cell["val"], cell["recipe"].data)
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
    samples, adapted = held_out_samples(
        cell["scene"], cell["recipe"].data.max_eval_windows, spacing
    )
    report = _evaluate_on(str(best), cell["scene"], samples)
    eval_s = time.perf_counter() - t0
    ground = f"{best}#symmetry=ground" if ground is None else ground
    return {
        "scores": _scores(report),
        "scores_ground": _scores(_evaluate_on(ground, cell["scene"], samples)),
        "jrdb_map": report.as_dict()["jrdb"]["mAP"],
        **({"spacing": adapted} if adapted is not None else {}),
    }, eval_s


def held_out_samples(
    scene: str, limit: int, spacing: float | None = None
) -> tuple[Sequence, dict[str, float] | None]:
    """The protocol samples of UCY scene ``scene`` (``limit`` at most, 0 = all) and, with
    ``spacing`` (meters), adapted to it (``groupdet.spacing.adapt_spacing``): ``(samples,
    None)`` or ``(adapted samples, {"measured_m", "target_m", "factor"})``."""
    from groupdet.spacing import adapt_spacing

    samples = _samples(f"ucy:{scene}", None, limit)
    if spacing is None:
        return samples, None
    out = adapt_spacing(samples, spacing)
    return out.samples, out.as_dict()


def training_spacing(cell: Mapping[str, Any]) -> float:
    """Meters: the median nearest-neighbour key-frame distance over every window of every
    training set of ``cell`` (as :func:`cell_data` cuts them, the sets' weights ignored;
    ``groupdet.train.training_spacing``, what the run's checkpoint records); what a row with
    ``adapt_spacing`` adapts its held-out scene to. No held-out window is read."""
    from groupdet.train import training_spacing as of_sets

    sets, _, _ = cell_data(cell)
    spacing = of_sets(sets)
    if spacing is None:
        raise GroupdetError(
            f"row {cell['row']!r}: no metric training window of two people or more; nothing to adapt to"
        )
    return spacing


def _evaluate_on(model: str, scene: str, samples: Sequence):
    """``groupdet.evaluate.evaluate`` of model spec ``model`` on held-out ``samples`` of ``scene``."""
    from groupdet.evaluate import evaluate
    from groupdet.registry import load_grouper

    return evaluate(samples, load_grouper(model), progress=False, data=f"ucy:{scene}")


def _held_out_report(model: str, cell: Mapping[str, Any]):
    """``groupdet.evaluate.evaluate`` of model spec ``model`` on the cell's held-out scene."""
    return _evaluate_on(
        model,
        cell["scene"],
        held_out_samples(cell["scene"], cell["recipe"].data.max_eval_windows)[0],
    )


def _ground_scores(best: Path, cell: Mapping[str, Any]) -> dict[str, Any]:
    """The held-out scores of the same checkpoint read with ``symmetry="ground"`` (each
    window as the mean over its eight images under turns by 90 degrees and mirrors; an
    inference setting: same weights, epoch and k rule)."""
    return _scores(_held_out_report(f"{best}#symmetry=ground", cell))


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


@functools.cache
def _tuning_grid(name: str, quick: bool, limit: int) -> tuple:
    """Every point of a baseline's grid with its with-groups F1@2/3 on each UCY scene."""
    cls = BASELINES[name]
    samples = {s: _samples(f"ucy:{s}", None, limit) for s in SCENES}
    return tuple(
        {"params": p, "f1": {s: _f1_with_groups(cls(**p), samples[s]) for s in SCENES}}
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
    samples = {s: _samples(f"ucy:{s}", None, limit) for s in SCENES}
    grid = [dict(g) for g in _tuning_grid(name, task["quick"], limit)]
    tune_s = time.perf_counter() - t0
    folds = {}
    for scene in task["scenes"]:
        i = pick_params(grid, scene)
        params = grid[i]["params"]
        report = evaluate(
            samples[scene],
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
            "scores": _scores(report),
            "jrdb_map": report.as_dict()["jrdb"]["mAP"],
        }
        if task.get(
            "adapt_spacing"
        ):  # the same parameters, the held-out scene adapted to the training scenes' spacing
            from groupdet.spacing import median_spacing

            target = median_spacing(s.window for o in others for s in samples[o])
            adapted, how = held_out_samples(scene, limit, target)
            report = evaluate(
                adapted,
                cls(**params),
                progress=False,
                data=f"ucy:{scene}",
                model=f"baseline:{name}",
            )
            folds[scene]["spacing"] = {**how, "scores": _scores(report)}
    return {
        "baseline": name,
        "grid_points": len(grid),
        "folds": folds,
        "grid": grid,
        "timings": {"tune_s": tune_s, "total_s": time.perf_counter() - t0},
    }


# ----------------------------------------------------------------------------- tables and checks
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
    runs: Sequence[Mapping[str, Any]], baselines: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """``{window_set: {row: {scene: {metric: spread}}}}`` over the seeds; baselines as
    ``baseline:NAME`` rows (one value each)."""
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
                groups.setdefault((f"baseline:{b['baseline']}{SPACING_SUFFIX}", scene), []).append(
                    fold["spacing"]["scores"]
                )
    for (row, scene), scores in groups.items():
        for ws in WINDOW_SETS:
            out[ws].setdefault(row, {})[scene] = {
                m: spread([s[ws][m] for s in scores]) for m in METRICS
            }
    return out


def learned_rows(names: Sequence[str], summary: Mapping[str, Any]) -> list[str]:
    """The table's learned rows: each row of ``names`` followed by its ``+ground`` reading,
    those the summary scores."""
    return [
        n for name in names for n in (name, name + GROUND_SUFFIX) if n in summary["with_groups"]
    ]


def mean_table(
    summary: Mapping[str, Any], window_set: str = "with_groups", metric: str = "f1_23"
) -> dict[str, dict[str, float]]:
    """``{row: {scene: mean}}`` for one metric (missing cells left out), references added."""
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
    """Check 1 of :func:`done_checks`: row ``detector`` of a ``{row: {scene: mean F1}}`` table
    beats every row of ``baselines`` present on the scene, strictly, on every scene of
    ``scenes``; ``{"name", "passed": True | False | None, "detail"}``, ``None`` when the
    detector or every baseline is missing on a scene."""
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


def done_checks(
    table: Mapping[str, Mapping[str, float]],
    baselines: Sequence[str],
    scenes: Sequence[str] = SCENES,
    rows: Mapping[str, str] = CHECK_ROWS,
    ratio: float = SIM_RATIO,
) -> list[dict[str, Any]]:
    """The three "Done when" checks of issue 9 on a ``{row: {scene: mean F1}}`` table.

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


def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}".lstrip("0") if v >= 0 else f"{v:.3f}"


def markdown_table(
    summary: Mapping[str, Any], window_set: str, rows: Sequence[str], metric: str = "f1_23"
) -> str:
    """Rows x scenes, ``mean +- std`` over seeds, and the mean over scenes."""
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
            cells.append(
                _fmt(c["mean"]) if c["n"] <= 1 else f"{_fmt(c['mean'])} ± {_fmt(c['std'])}"
            )
        mean = _fmt(float(np.mean(means))) if len(means) == len(SCENES) else "-"
        lines.append(f"| {row} | " + " | ".join(cells) + f" | {mean} |")
    if metric == "f1_23":
        for name, ref in REFERENCE.items():
            vals = [ref[window_set].get(s) for s in SCENES]
            mean = _fmt(float(np.mean(vals))) if None not in vals else "-"
            lines.append(f"| {name} | " + " | ".join(_fmt(v) for v in vals) + f" | {mean} |")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- arguments
def _fail(msg: str) -> None:
    print(f"sim_to_real.py: error: {msg}", file=sys.stderr)
    raise SystemExit(2)


def _bundled_obsmat_hashes() -> dict[str, str]:
    return {
        hashlib.sha256((ucy_scene_dir(s) / "obsmat.txt").read_bytes()).hexdigest(): s
        for s in UCY_SCENES
    }


#: In a ``--sim`` / ``--sim-dr`` spec, replaced by the held-out scene of each cell: simulated
#: data made for that fold (``simcrowd calibrate`` on its two training scenes).
HELD_OUT = "{held_out}"


def for_scene(spec: str, scene: str) -> str:
    """``spec`` with :data:`HELD_OUT` replaced by ``scene``."""
    return spec.replace(HELD_OUT, scene)


def check_spec(
    text: str, option: str, weighted: bool, scenes: Sequence[str] = ()
) -> tuple[str, float]:
    """A --sim / --val spec, checked: parses, exists, and is not (a copy of) a UCY scene.

    A spec with :data:`HELD_OUT` (``--sim``, ``--sim-dr`` only) is checked once per scene of
    ``scenes``, with the scene in its place; it is returned as given."""
    if weighted:
        ws = parse_weighted_spec(text)
        spec, weight = ws.spec, ws.weight
    else:
        spec, weight = text, 1.0
    if HELD_OUT in spec:
        if not weighted:
            raise ValueError(f"{option} {text!r}: {HELD_OUT} is for --sim and --sim-dr only")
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
        obsmat = parsed.path / "obsmat.txt"
        hashes = _bundled_obsmat_hashes()
        ucy_dirs = {ucy_scene_dir(s).resolve() for s in UCY_SCENES}
        if parsed.path.resolve() in ucy_dirs or (
            obsmat.is_file() and hashlib.sha256(obsmat.read_bytes()).hexdigest() in hashes
        ):
            raise ValueError(
                f"{option} {text!r}: is (a copy of) a bundled UCY scene, a test scene of this benchmark"
            )
    return spec, weight


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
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
        help="rows to run (default all: " + ",".join(r.name for r in ROWS) + ")",
    )
    ap.add_argument(
        "--sim",
        action="append",
        default=[],
        metavar="SPEC[@WEIGHT]",
        help="simulated training data (repeatable; {held_out} in SPEC: the held-out scene, data made per fold)",
    )
    ap.add_argument(
        "--sim-dr",
        action="append",
        default=[],
        metavar="SPEC[@WEIGHT]",
        help="domain-randomised simulated training data of the dr rows (repeatable; simcrowd generate --randomize)",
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
        "--select",
        choices=SELECTIONS,
        default=DEFAULT_SELECTION,
        help="how the epoch count and k rule are chosen: 'inner': inner leave-one-scene-out over the two "
        "training scenes, then one run on all training data; 'sim-val' (default): best epoch and k rule on --val",
    )
    ap.add_argument(
        "--epochs",
        type=int,
        default=None,
        metavar="N",
        help=f"epochs of every run (default BASE's, {BASE['epochs']}); with --select inner, the most epochs "
        "the inner folds choose from",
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
    by_name = {r.name: r for r in ROWS}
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
        sim_dr = [check_spec(t, "--sim-dr", weighted=True, scenes=scenes) for t in args.sim_dr]
        val = [check_spec(t, "--val", weighted=False)[0] for t in args.val]
    except (ValueError, GroupdetError) as exc:
        _fail(str(exc))
    for kind, option, given in (("sim", "--sim", sim), ("dr", "--sim-dr", sim_dr)):
        needs = [r.name for r in rows if kind in r.data.split("+")]
        if needs and not given:
            _fail(
                f"rows {', '.join(needs)} train on {option} data: give {option} SPEC (or --rows without them)"
            )
    runs = Path(
        args.runs
        if args.runs is not None
        else ("runs/sim_to_real_quick" if args.quick else "runs/sim_to_real")
    )
    if runs.exists() and not runs.is_dir():
        _fail(f"--runs {runs}: not a folder")
    recipes = {}
    for r in rows:
        if r.data not in DATA_KINDS:
            _fail(f"row {r.name!r}: data {r.data!r}; expected one of {', '.join(DATA_KINDS)}")
        try:
            recipes[r.name] = make_recipe(
                [
                    BASE,
                    r.overrides,
                    {} if args.epochs is None else {"epochs": args.epochs},
                    QUICK if args.quick else {},
                ],
                val=(bool(val) or args.select == "inner") and r.validate,
            )
        except ValueError as exc:
            _fail(f"row {r.name!r}: {exc}")
        if not r.validate and recipes[r.name].train.k_mode is None:
            _fail(f"row {r.name!r}: trains without validation, so it must fix k_mode")
        if args.select == "inner" and recipes[r.name].data.val_block > 0:
            _fail(
                f"row {r.name!r}: validates on real blocks (val_block); --select inner chooses on the inner folds"
            )
        if r.runs_of is not None:
            base = by_name.get(r.runs_of)
            if (
                base is None
                or base.runs_of is not None
                or (base.data, dict(base.overrides)) != (r.data, dict(r.overrides))
            ):
                _fail(
                    f"row {r.name!r}: runs_of {r.runs_of!r} must name a plain row with the same data and overrides"
                )
            kinds = (r.members >= 2) + bool(r.cut_on_val) + (r.blend is not None) + r.adapt_spacing
            if (
                args.select == "inner"
                or kinds != 1
                or ("real" not in r.data.split("+") and not r.adapt_spacing)
            ):
                _fail(
                    f"row {r.name!r}: a row reading another's runs is an ensemble (two or more members), one run "
                    "with its cut chosen on --val, one run blended with a baseline (these with real training data) "
                    "or one run read with the held-out scene's spacing adapted, with --select sim-val"
                )
            if (
                r.adapt_spacing
                and "real" not in r.data.split("+")
                and base.name not in {x.name for x in rows}
            ):
                _fail(
                    f"row {r.name!r}: reads the simulated-only runs of row {base.name!r}, shared across scenes; "
                    "name that row in --rows too"
                )
            if r.blend is not None and r.blend not in BASELINES:
                _fail(
                    f"row {r.name!r}: blend {r.blend!r}: {did_you_mean(r.blend, BASELINES, 'baselines:')}"
                )
            if r.cut_on_val and not val:
                _fail(f"row {r.name!r}: chooses its linkage cut on --val: give --val SPEC")
            recipes[base.name] = recipes[r.name]
    for r in rows:
        if r.init_from is None:
            continue
        init = by_name.get(r.init_from)
        if init is None or init.name not in recipes:
            _fail(
                f"row {r.name!r}: starts from the runs of row {r.init_from!r}; name that row in --rows too"
            )
        if "real" in init.data.split("+") or init.runs_of is not None or init.init_from is not None:
            _fail(
                f"row {r.name!r}: init_from {r.init_from!r} must name a plain row without real data"
            )
        if args.select == "inner" or r.runs_of is not None:
            _fail(
                f"row {r.name!r}: a fine-tuned row needs --select sim-val and trains runs of its own"
            )
        ours, theirs = recipes[r.name].model, recipes[init.name].model
        if replace(theirs, linkage_cut=ours.linkage_cut) != ours:
            _fail(
                f"row {r.name!r}: its architecture differs from that of row {r.init_from!r}, which it starts from"
            )

    def make_cell(r: Row, scene: str, seed: int) -> dict[str, Any]:
        recipe = recipes[r.name]
        train_sets = []
        if "real" in r.data.split("+"):
            train_sets += [(f"ucy:{s}", 1.0) for s in SCENES if s != scene]
        if "sim" in r.data.split("+"):
            train_sets += [(for_scene(t, scene), w) for t, w in sim]
        if "dr" in r.data.split("+"):
            train_sets += [(for_scene(t, scene), w) for t, w in sim_dr]
        cell_val = val if r.validate else []
        settings = {
            "row": r.name,
            "held_out": scene,
            "seed": seed,
            "recipe": recipe.as_dict(),
            "train_sets": train_sets,
            "val": cell_val,
            "quick": args.quick,
            "select": args.select,
        }
        if r.init_from is not None:
            settings["init"] = make_cell(by_name[r.init_from], scene, seed)["fingerprint"]
        fp = _fingerprint(settings)
        run_dir = runs / r.name / scene / f"seed{seed}"
        check_run_folder(run_dir, fp, r.name)
        return {
            "row": r.name,
            "scene": scene,
            "seed": seed,
            "recipe": recipe,
            "train_sets": train_sets,
            "val": cell_val,
            "run_dir": str(run_dir),
            "init_from": r.init_from,
            "settings": settings,
            "fingerprint": fp,
            "inner_dir": str(runs / r.name / "inner" / f"seed{seed}"),
            "select": args.select,
        }

    cells, readings = [], []
    for r, scene, seed in itertools.product(rows, scenes, seeds):
        if r.runs_of is None:
            cells.append(make_cell(r, scene, seed))
            continue
        base = by_name[r.runs_of]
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
    # Reading rows' members after the cells: a simulated-only member shares its row's run
    # (the base row's cell, trained in the phase before the readings).
    share_simulated_runs(cells + [m for r in readings for m in r["members"]])
    link_initial_runs(cells)
    inner = inner_runs(cells, runs)
    for job in inner:
        f = Path(job["run_dir"]) / "run.json"
        if f.is_file():
            settings = inner_settings(job)
            try:
                old = json.loads(f.read_text()).get("fingerprint")
            except ValueError:
                _fail(f"{f}: unreadable; delete {f.parent}")
            if old != _fingerprint(settings):
                _fail(
                    f"{f.parent}: made with other settings than row {job['row']!r} now has; delete it or use another --runs"
                )
    try:
        runs.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _fail(f"--runs {runs}: {exc}")
    limit = QUICK["max_eval_windows"] if args.quick else 0
    adapt = any(r.adapt_spacing for r in rows)  # then every baseline is read adapted too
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
        "select": args.select,
        "seeds": seeds,
        "scenes": scenes,
        "rows": rows,
        "recipes": recipes,
        "sim": sim,
        "sim_dr": sim_dr,
        "val": val,
        "runs": runs,
        "cells": cells,
        "readings": readings,
        "inner": inner,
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
        if (
            r.get("members") is not None
            or r.get("trained_in")
            or chosen.get("selection") == "inner"
        ):
            continue
        if chosen.get("epoch") == 1 and (chosen.get("epochs") or 0) > 1:
            out.append(f"{r['row']}/{r['scene']}/seed{r['seed']}")
    return out


def _print_checks(checks: Sequence[Mapping[str, Any]]) -> None:
    for c in checks:
        word = {True: "PASS", False: "FAIL", None: "SKIP"}[c["passed"]]
        family = f"[{c['family']}] " if c.get("family") else ""
        print(f"{word}  {family}{c['name']}: {c['detail']}")


def cell_cost(recipe: Recipe) -> int:
    """A cell's relative training cost, for scheduling the longest cells first: epochs x
    graph layers x width squared (the transformer's share of an epoch)."""
    return recipe.train.epochs * recipe.model.layers * recipe.model.dim**2


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    p = plan(args)
    t_start = time.perf_counter()
    cells = sorted(p["cells"], key=lambda c: -cell_cost(c["recipe"]))
    runs: list[dict] = []
    baselines: list[dict] = []
    total = len(p["inner"]) + len(cells) + len(p["readings"]) + len(p["base_tasks"])
    bar = tqdm(total=total, desc="sim_to_real", unit="run")

    inner_done: list[dict] = []

    def collect(kind: str, result: dict) -> None:
        {"run": runs, "baseline": baselines, "inner": inner_done}[kind].append(result)
        if kind == "run":
            bar.set_postfix_str(
                f"{result['row']}/{result['scene']}/seed{result['seed']} "
                f"F1 {_fmt(result['scores']['with_groups']['f1_23'])}"
            )
        bar.update(1)

    # Three phases: the inner runs first (the cells read their histories), then the cells
    # and the baselines, then the rows that read other rows' runs (ensembles, cut readings:
    # their members may be cells of this run). A cell that scores another cell's run waits
    # for that one.
    waiting: dict[str, list[dict]] = {}
    for c in cells:
        after = c.get("trained_in") or c.get("init_run")
        if after:
            waiting.setdefault(after, []).append(c)
    phases = [
        [("inner", run_inner, j) for j in p["inner"]],
        [("run", run_cell, c) for c in cells if not (c.get("trained_in") or c.get("init_run"))]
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
    summary = summarize(runs, baselines)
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
        "command": "python benchmarks/sim_to_real.py "
        + " ".join(shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)),
        "quick": args.quick,
        "protocol": {
            "scenes": p["scenes"],
            "mode": "world",
            "boxes": "gt",
            "headline": "windows with a labelled group (with_groups), group match F1 at T = 2/3",
            "chosen_where": {
                "selection": p["select"],
                "epoch": "best mean F1@2/3 of the inner folds (leave one training scene out; sim only: scored on "
                "both training scenes), then trained on all training data for that many epochs"
                if p["select"] == "inner"
                else "best on --val"
                if p["val"]
                else "last epoch (no --val)",
                "k_rule": "with the epoch, on the inner folds (unless a row fixes k_mode)"
                if p["select"] == "inner"
                else "best on --val per epoch (unless a row fixes k_mode)"
                if p["val"]
                else f"fixed a priori: the row's k_mode, else {A_PRIORI_K_MODE}",
                "learning_rate_drops": "none (constant)"
                if p["select"] == "inner" or not p["val"]
                else "plateau of the --val score",
                "baseline_params": "best mean with-groups F1@2/3 on the two training scenes",
                "settings": "fixed in benchmarks/sim_to_real.py (BASE, ROWS) before the runs",
                "check_rows": CHECK_ROWS,
                "check_families": CHECK_FAMILIES,
            },
            "sim": [{"spec": s, "weight": w} for s, w in p["sim"]],
            "sim_dr": [{"spec": s, "weight": w} for s, w in p["sim_dr"]],
            "val": p["val"],
            "seeds": p["seeds"],
        },
        "rows": [
            {
                "name": r.name,
                "data": r.data,
                "overrides": dict(r.overrides),
                "description": r.description,
                "recipe": p["recipes"][r.name].as_dict(),
            }
            for r in p["rows"]
        ],
        "base": BASE,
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
            "inner_train_s": sum(j["train_s"] for j in inner_done),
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
