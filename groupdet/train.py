"""Training the detector (Jahangard et al. 2023, Sec. IV-A): Adam, reduce-on-plateau,
validation every epoch, best checkpoint kept, resumable, reproducible from a seed.

An epoch draws from each training set ``round(weight * len(set))`` windows (a random
subset for weights below 1, repeats for weights above), shuffles them, augments every
window (:mod:`groupdet.augment`) and feeds padded batches of ``batch_size`` graphs to the
network. After each epoch the model is scored on the validation windows with group match
F1 at T = 2/3 (:class:`groupdet.metrics.GroupingScores`) with each way of choosing k
(:data:`groupdet.checkpoint.K_MODES`); the best score is the epoch's validation score, and
the best k mode is stored in the checkpoint (or, with ``TrainConfig.k_mode``, one fixed
mode scores every epoch and is stored). The learning rate drops by ``lr_factor``
when the validation score has not improved for ``lr_patience`` epochs.

Without validation windows (and with a fixed ``TrainConfig.k_mode``) nothing is chosen on
data: the learning rate stays constant and the last epoch is the best checkpoint.

Files in the output folder: ``best.pt`` (best validation score), ``last.pt`` (with the
optimizer, scheduler and generator states for ``resume``), ``history.json`` (per epoch:
losses, validation scores, learning rate, seconds). All written atomically.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from tqdm.auto import tqdm

from . import __version__
from .augment import AugmentConfig, augment_window
from .checkpoint import K_MODE, K_MODES, load_checkpoint, save_checkpoint
from .clustering import average_linkage
from .detector import Detector
from .environment import software
from .errors import ConfigError, GroupdetError
from .fileio import atomic_write_text
from .losses import LossConfig, detector_loss
from .metrics import GroupingScores
from .nn.config import DetectorConfig
from .nn.features import collate, edge_distance
from .nn.model import GroupDetectorNet
from .params import Interval, Options, Satisfies, Validated
from .symmetry import canonical_image
from .tracks import TrackWindow

__all__ = [
    "TrainConfig",
    "TrainingSet",
    "StreamingSet",
    "TrainResult",
    "train",
    "validate",
    "build_net",
    "LINKAGE_CUTS",
    "linkage_cut_f1",
    "best_linkage_cut",
]


@dataclass(frozen=True)
class TrainConfig(Validated):
    """Optimisation settings. Paper: Adam (0.9, 0.999, 1e-8), lr 1e-4, reduce on plateau by
    0.1, 50 epochs, one key frame per step.

    Args:
        epochs: number of epochs.
        lr: initial learning rate.
        batch_size: graphs per step (padded).
        lr_factor: learning-rate multiplier on a plateau.
        lr_patience: epochs without improvement before the rate drops.
        grad_clip: gradient norm clip (0 = off).
        affinity_prior: the affinity every pair starts at: the affinity MLP's output bias
            is initialised to ``log(p / (1 - p))`` (the prior initialisation of Lin et al.
            2017, "Focal loss for dense object detection"); 0 = off (PyTorch's default
            initialisation, the paper's). Same-group pairs are a few percent of all pairs, so
            at the default initialisation the first updates' quickest way down the BCE is to
            push every logit down, which switches off the hidden units that would have
            carried "these two are close" for good.
        seed: seeds initialisation, sampling, augmentation.
        threads: torch threads during training.
        loss: loss weights.
        augment: augmentations.
        k_mode: a fixed way of choosing k (one of :data:`groupdet.checkpoint.K_MODES`): the
            best epoch is the best validation score with that mode and the checkpoint
            stores it. ``None`` (the default): each epoch's best mode on validation.
        symmetry: the image of a metric window the network is trained and validated on:
            ``"none"`` (the augmented window as it is; the default) or ``"canonical"`` (its
            canonical image, :func:`groupdet.symmetry.canonical_image`: the network only
            ever sees windows whose net motion points between +x and the diagonal, and is
            read that way, ``inference.symmetry: canonical``, exactly invariant under the
            eight turns and mirrors of the ground at one network pass). Pixel windows are
            unchanged.
    """

    epochs: int = 50
    lr: float = 1e-4
    batch_size: int = 16
    lr_factor: float = 0.1
    lr_patience: int = 5
    grad_clip: float = 5.0
    affinity_prior: float = 0.0
    seed: int = 0
    threads: int = 1
    loss: LossConfig = field(default_factory=LossConfig)
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    k_mode: str | None = None
    symmetry: str = "none"

    constraints: ClassVar = {
        "epochs": [Interval(int, 1, None)],
        "lr": [Interval(float, 0, None, closed="neither")],
        "batch_size": [Interval(int, 1, None)],
        "lr_factor": [Interval(float, 0, 1, closed="neither")],
        "lr_patience": [Interval(int, 1, None)],
        "affinity_prior": [Interval(float, 0, 1, closed="left")],
        "grad_clip": [Interval(float, 0, None)],
        "seed": [Interval(int, 0, None)],
        "threads": [Interval(int, 1, None)],
        "loss": [Satisfies(lambda v: isinstance(v, LossConfig), "a LossConfig")],
        "augment": [Satisfies(lambda v: isinstance(v, AugmentConfig), "an AugmentConfig")],
        "k_mode": [None, K_MODE],
        "symmetry": [Options("none", "canonical")],
    }

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class TrainingSet(Validated):
    """Windows of one training source and its sampling weight (windows per epoch / size).

    Attributes:
        name: the source's name in messages and the history (its data spec).
        windows: the training windows (at least one).
        weight: windows drawn per epoch as a multiple of ``len(windows)`` (> 0).
    """

    name: str
    windows: Sequence[TrackWindow]
    weight: float = 1.0

    constraints: ClassVar = {"weight": [Interval(float, 0, None, closed="neither")]}

    def check(self) -> None:
        try:
            super().check()
        except ConfigError as exc:
            raise ConfigError(exc.key, f"{exc.message} (training set {self.name})") from None
        if len(self.windows) == 0:
            raise GroupdetError(f"training set {self.name}: no windows")


class StreamingSet:
    """A training source whose windows are made anew for every epoch (a plugin's data
    source, e.g. simcrowd's ``sim:``; :mod:`groupdet.datasets.sources`).

    An epoch draws from it as from a :class:`TrainingSet` holding that epoch's windows;
    the windows depend only on the epoch (and on what ``draw`` closes over, the run's
    seed), not on the training generator, so a resumed run sees the windows an unbroken
    one would.

    Args:
        name: the source's name in messages and the history (its data spec).
        draw: ``draw(epoch) -> windows`` (0-based epoch; at least one window, in a fixed
            order).
        weight: windows drawn per epoch as a multiple of the epoch's windows (> 0).
    """

    def __init__(
        self, name: str, draw: Callable[[int], Sequence[TrackWindow]], weight: float = 1.0
    ) -> None:
        if not (isinstance(weight, (int, float)) and not isinstance(weight, bool) and weight > 0):
            raise ConfigError(
                "weight", f"expected a number > 0, got {weight!r} (training set {name})"
            )
        self.name, self.weight, self._draw = name, float(weight), draw
        self._cache: tuple[int, list[TrackWindow]] | None = None

    def epoch(self, epoch: int) -> TrainingSet:
        """The windows of ``epoch`` as a :class:`TrainingSet` (the last epoch's are kept)."""
        if self._cache is None or self._cache[0] != epoch:
            self._cache = (epoch, list(self._draw(epoch)))
        return TrainingSet(self.name, self._cache[1], self.weight)

    @property
    def windows(self) -> list[TrackWindow]:
        """The first epoch's windows (what the provenance counts and measures)."""
        return list(self.epoch(0).windows)


def _epoch_sets(sets: Sequence[TrainingSet | StreamingSet], epoch: int) -> Sequence[TrainingSet]:
    if not any(isinstance(s, StreamingSet) for s in sets):
        return sets
    return [s.epoch(epoch) if isinstance(s, StreamingSet) else s for s in sets]


@dataclass(frozen=True)
class TrainResult:
    """Outcome: checkpoint paths, the best validation score and its epoch, the history."""

    best_path: Path
    last_path: Path
    best_score: float
    best_epoch: int
    k_mode: str
    history: list[dict[str, Any]]


def training_spacing(sets: Sequence[TrainingSet | StreamingSet]) -> float | None:
    """Meters: the median nearest-neighbour key-frame distance over every metric window of
    ``sets`` (their weights ignored; a streaming set's first epoch;
    :func:`groupdet.spacing.median_spacing`), or None when
    no metric window holds two people. Checkpoints record it (``provenance["spacing_m"]``)
    for ``groupdet eval --spacing model``."""
    from .spacing import median_spacing

    windows = [w for s in sets for w in s.windows if w.units == "meters" and w.n >= 2]
    return median_spacing(windows) if windows else None


def build_net(config: DetectorConfig, seed: int, affinity_prior: float = 0.0) -> GroupDetectorNet:
    """A freshly initialised network; the initial weights depend only on ``seed``. With
    ``affinity_prior`` p > 0 the affinity MLP's output bias starts at ``log(p / (1 - p))``
    (:attr:`TrainConfig.affinity_prior`); the other weights are the same as without it."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        net = GroupDetectorNet(config)
    if affinity_prior > 0:
        with torch.no_grad():
            net.affinity_mlp[-1].bias.fill_(math.log(affinity_prior / (1.0 - affinity_prior)))
    return net


def validate(
    net: GroupDetectorNet | Sequence[GroupDetectorNet],
    windows: Sequence[TrackWindow],
    cuts: Sequence[float] = (),
    symmetry: str = "none",
) -> dict[str, dict[str, Any]]:
    """Group-match scores on ``windows`` for each k mode: ``{k_mode: GroupingScores.summary()}``,
    and for each of ``cuts`` average linkage cut there (``"linkage@CUT"``, the
    ``DetectorConfig.linkage_cut`` it stands for); one network pass, reading the windows with
    ``symmetry`` (:class:`~groupdet.detector.Detector`'s; a network trained on canonical
    images is validated on them, ``TrainConfig.symmetry``)."""
    out = {}
    det_by_mode = {m: Detector(net, k_mode=m, threads=None, symmetry=symmetry) for m in K_MODES}
    for det in det_by_mode.values():
        # Selection reads the windows as the network learns them: panoramas as pixels.
        det.config = replace(det.config, panorama_lift="none")
    raw = det_by_mode["count"].forward_windows(windows)
    for mode, det in det_by_mode.items():
        scores = GroupingScores()
        for w, (aff, count) in zip(windows, raw):
            scores.add(det.groups_from(aff, count).labels, w.groups)
        out[mode] = scores.summary()
    for cut in cuts:
        scores = GroupingScores()
        for w, (aff, _count) in zip(windows, raw):
            scores.add(average_linkage(aff, cut), w.groups)
        out[f"linkage@{cut:g}"] = scores.summary()
    for n in [net] if isinstance(net, GroupDetectorNet) else net:
        n.train()
    return out


#: The linkage cuts (``DetectorConfig.linkage_cut``) :func:`linkage_cut_f1` scores, as k
#: modes ``"linkage@CUT"`` of :func:`validate`.
LINKAGE_CUTS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)


def linkage_cut_f1(
    net: GroupDetectorNet | Sequence[GroupDetectorNet], windows: Sequence[TrackWindow]
) -> dict[float, float | None]:
    """Group match F1@2/3 on ``windows`` of average linkage at each cut of
    :data:`LINKAGE_CUTS` (``None`` where undefined); one pass of the network (or of each of
    several, their affinities averaged; :func:`validate`)."""
    scores = validate(net, windows, LINKAGE_CUTS)
    return {c: scores[f"linkage@{c:g}"]["group_match"]["2/3"]["f1"] for c in LINKAGE_CUTS}


def best_linkage_cut(f1_by_cut: Mapping[float, float | None]) -> float:
    """The cut with the highest F1 (``None`` counts as -1); a tie goes to the cut nearest 0.5
    (``DetectorConfig``'s default), then to the lower one."""
    if not f1_by_cut:
        raise ValueError("best_linkage_cut: no cuts")
    score = {c: -1.0 if f is None else float(f) for c, f in f1_by_cut.items()}
    return max(score, key=lambda c: (score[c], -abs(c - 0.5), -c))


def _val_f1(summary: dict[str, Any]) -> float:
    f = summary["group_match"]["2/3"]["f1"]
    return float("nan") if f is None else float(f)


def _epoch_plan(sets: Sequence[TrainingSet], rng: np.random.Generator) -> list[tuple[int, int]]:
    plan: list[tuple[int, int]] = []
    for s_i, s in enumerate(sets):
        m = len(s.windows)
        want = max(1, int(round(s.weight * m)))
        idx: list[int] = []
        while len(idx) < want:
            perm = rng.permutation(m)
            idx.extend(perm[: want - len(idx)].tolist())
        plan.extend((s_i, i) for i in idx)
    order = rng.permutation(len(plan))
    return [plan[i] for i in order]


def _optimiser(net: GroupDetectorNet, config: TrainConfig) -> tuple[Any, Any]:
    """Adam (0.9, 0.999, 1e-8) on every parameter and its reduce-on-plateau schedule."""
    opt = torch.optim.Adam(net.parameters(), config.lr, (0.9, 0.999), 1e-8)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(
        opt, mode="max", factor=config.lr_factor, patience=config.lr_patience
    )
    return opt, sched


def _write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=1))


def train(
    model_config: DetectorConfig,
    train_sets: Sequence[TrainingSet | StreamingSet],
    val_windows: Sequence[TrackWindow],
    config: TrainConfig,
    out_dir: str | os.PathLike,
    resume: bool = False,
    progress: bool = True,
    provenance: dict[str, Any] | None = None,
    checkpoint: Mapping[str, Any] | None = None,
) -> TrainResult:
    """Train a detector and keep its best checkpoint.

    Args:
        model_config: the architecture (ignored on ``resume``: the checkpoint's is used,
            and a different one is an error).
        train_sets: training windows with weights (:class:`TrainingSet`), or sources drawn
            anew every epoch (:class:`StreamingSet`).
        val_windows: validation windows (labelled); empty: no validation, the last epoch is
            kept (``config.k_mode`` must then be set, the k rule being fixed a priori).
        config: optimisation settings.
        out_dir: output folder (created).
        resume: continue from ``out_dir/last.pt``.
        progress: show tqdm bars.
        provenance: extra facts to store in the checkpoints (command line, data specs).
        checkpoint: keyword arguments of every ``save_checkpoint`` call (``recipe``,
            ``symmetry``; ``k_mode`` fixes the stored k rule instead of the one chosen).

    Returns:
        :class:`TrainResult`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not val_windows and config.k_mode is None:
        raise GroupdetError(
            "validation: no windows to validate on; without validation data fix the k rule "
            "(TrainConfig.k_mode, a recipe's selection.k) and the last epoch is kept"
        )
    last_path, best_path = out / "last.pt", out / "best.pt"
    rng = np.random.default_rng(config.seed)
    net = build_net(model_config, config.seed, config.affinity_prior)
    opt, sched = _optimiser(net, config)
    history: list[dict[str, Any]] = []
    best_score, best_epoch, best_k = -1.0, -1, "count"
    start_epoch = 0
    torch_state = None
    if resume:
        ckpt = load_checkpoint(last_path)
        if ckpt.training is None:
            raise GroupdetError(f"checkpoint {last_path}: has no training state to resume from")
        if ckpt.config != model_config:
            raise GroupdetError(
                f"--resume: {last_path} was trained with a different model config ({ckpt.config}); "
                "resume with the same options or use another --out"
            )
        net = ckpt.build()
        tr = ckpt.training
        opt, sched = _optimiser(net, config)
        opt.load_state_dict(tr["optimizer"])
        sched.load_state_dict(tr["scheduler"])
        rng.bit_generator.state = json.loads(tr["numpy_rng"])
        torch_state = tr["torch_rng"]
        start_epoch = int(tr["epoch"]) + 1
        best_score, best_epoch, best_k = (
            float(tr["best_score"]),
            int(tr["best_epoch"]),
            str(tr["best_k"]),
        )
        history = json.loads(tr["history"])
    prov = {
        "groupdet_version": __version__,
        "software": software("torch"),
        "train_config": config.to_dict(),
        "train_sets": [
            {
                "name": s.name,
                "windows": len(s.windows),
                "weight": s.weight,
                **({"new_every_epoch": True} if isinstance(s, StreamingSet) else {}),
            }
            for s in train_sets
        ],
        "val_windows": len(val_windows),
        **({"spacing_m": spacing} if (spacing := training_spacing(train_sets)) is not None else {}),
        **(provenance or {}),
    }
    old_threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        with torch.random.fork_rng(devices=[]):
            if torch_state is not None:
                torch.set_rng_state(torch_state)
            else:
                torch.manual_seed(config.seed)
            epochs = range(start_epoch, config.epochs)
            bar = tqdm(
                epochs,
                desc="train",
                unit="epoch",
                disable=not progress,
                initial=start_epoch,
                total=config.epochs,
            )
            for epoch in bar:
                t0 = time.perf_counter()
                net.train()
                sets = _epoch_sets(train_sets, epoch)
                plan = _epoch_plan(sets, rng)
                sums = {"total": 0.0, "bce": 0.0, "eig": 0.0, "count": 0.0}
                steps = 0
                inner = tqdm(
                    range(0, len(plan), config.batch_size),
                    desc=f"epoch {epoch + 1}",
                    leave=False,
                    disable=not progress,
                )
                for start in inner:
                    items = plan[start : start + config.batch_size]
                    windows = [
                        augment_window(sets[s].windows[i], rng, config.augment) for s, i in items
                    ]
                    if config.symmetry == "canonical":
                        windows = [canonical_image(w) for w in windows]
                    dists = (
                        None
                        if model_config.no_motion
                        else [edge_distance(w, model_config) for w in windows]
                    )
                    batch = collate(windows, net.config, with_labels=True, distances=dists)
                    res = net(batch.x, batch.dist, batch.mask)
                    terms = detector_loss(res.logits, res.count, batch.labels, config.loss)
                    opt.zero_grad(set_to_none=True)
                    terms.total.backward()
                    if config.grad_clip > 0:
                        torch.nn.utils.clip_grad_norm_(net.parameters(), config.grad_clip)
                    opt.step()
                    for k in sums:
                        sums[k] += float(getattr(terms, k).detach())
                    steps += 1
                    inner.set_postfix(loss=f"{sums['total'] / steps:.4f}")
                if val_windows:
                    net.eval()
                    val = validate(net, val_windows, symmetry=config.symmetry)
                    if config.k_mode is None:
                        mode = max(K_MODES, key=lambda m: np.nan_to_num(_val_f1(val[m]), nan=-1.0))
                    else:
                        mode = config.k_mode
                    score = _val_f1(val[mode])
                    sched.step(np.nan_to_num(score, nan=-1.0))
                else:  # no validation: constant learning rate, the last epoch is kept
                    val, mode, score = {}, config.k_mode, float("nan")
                row = {
                    "epoch": epoch + 1,
                    "loss": {k: v / max(steps, 1) for k, v in sums.items()},
                    "val_f1_23": {m: _val_f1(v) for m, v in val.items()},
                    "val_f1_1": {m: v["group_match"]["1"]["f1"] for m, v in val.items()},
                    "lr": opt.param_groups[0]["lr"],
                }
                row["seconds"] = time.perf_counter() - t0
                history.append(row)
                improved = score > best_score or not val_windows
                if improved:
                    best_score, best_epoch, best_k = score, epoch + 1, mode
                    save_checkpoint(
                        best_path,
                        net,
                        **{"k_mode": mode, **(checkpoint or {})},
                        provenance={**prov, "epoch": epoch + 1, "val_f1_23": score, "val_k": mode},
                    )
                training = {
                    "optimizer": opt.state_dict(),
                    "scheduler": sched.state_dict(),
                    "numpy_rng": json.dumps(rng.bit_generator.state),
                    "torch_rng": torch.get_rng_state(),
                    "epoch": epoch,
                    "best_score": best_score,
                    "best_epoch": best_epoch,
                    "best_k": best_k,
                    "history": json.dumps(history),
                }
                save_checkpoint(
                    last_path,
                    net,
                    **{"k_mode": mode, **(checkpoint or {})},
                    provenance={**prov, "epoch": epoch + 1},
                    training=training,
                )
                _write_json(out / "history.json", history)
                bar.set_postfix(
                    loss=f"{row['loss']['total']:.4f}",
                    val_f1=f"{score:.3f}",
                    best=f"{best_score:.3f}",
                )
    finally:
        torch.set_num_threads(old_threads)
    if best_epoch < 0:
        raise GroupdetError(
            f"training: no epoch was run (epochs={config.epochs}, resumed at {start_epoch})"
        )
    return TrainResult(best_path, last_path, best_score, best_epoch, best_k, history)
