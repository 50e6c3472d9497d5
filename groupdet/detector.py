"""Running the detector: track windows in, groups, affinity and confidences out.

:class:`Detector` implements :class:`groupdet.grouper.Grouper`. Per window:

0. with ``DetectorConfig.fill_gaps`` > 0 (an inference setting, 0 by default), each track's
   missed boxes between two sightings at most that many seconds apart are filled in
   (:func:`groupdet.tracks.fill_gaps`, linear in time, causal), so that a detector's misses
   do not read as the person being away: the track distance counts a frame where only one
   of two people has a box as far apart as they can be;
1. the track distance D (:func:`groupdet.distance.track_distance`) and the node inputs
   (:mod:`groupdet.nn.features`);
2. the network (:class:`groupdet.nn.GroupDetectorNet`) under ``torch.inference_mode``,
   many windows per call, padded;
3. spectral clustering (:func:`groupdet.clustering.spectral_clustering`) of the predicted
   affinity Y' with k = the cardinality head's count rounded and clipped to [1, n]
   (``k_mode="count"``), k picked by the largest eigengap (``k_mode="eigengap"``), or k =
   the number of connected components of the graph of pairs with ``Y' > 0.5``
   (``k_mode="components"``: the number of groups the pairwise decisions imply); or,
   instead of spectral clustering, average-linkage clustering of ``1 - Y'`` cut at ``1 - DetectorConfig.linkage_cut`` (0.5)
   (``k_mode="linkage"``, :func:`groupdet.clustering.average_linkage`: no k to choose;
   a pixel window at ``DetectorConfig.pixel_linkage_cut`` where it is set, higher for a
   pixel window shorter than the network's where ``pixel_cut_per_halving`` is set:
   :meth:`Detector.cut_for`).
   Deterministic: the same window always gives the same groups.

With ``symmetry="ground"`` a metric window goes through the network as its eight images
under the exact symmetries of the ground plane (:mod:`groupdet.symmetry`: turns by 90
degrees and mirrors) and their affinities and counts are averaged, so that turning or
mirroring a scene cannot change its groups; pixel windows keep their single view. The
images' node inputs are the window's own, turned and mirrored (the track distance D is the
same for all eight), and all eight go through the network in one batched call (several
where they exceed :data:`EDGE_BUDGET`). With ``symmetry="canonical"`` a metric window goes
through as the one image its net motion picks (:func:`groupdet.symmetry.canonical_maps`),
which is as exact and costs one pass.

**Ensembles.** A detector may hold several networks of one architecture (``Detector(nets)``,
model spec ``ensemble:A.pt,B.pt,...``, :func:`load_ensemble`): each window's affinity and
count are the mean of theirs (with ``symmetry="ground"``, over every network and every
image), then grouped once. Networks trained from different seeds make different mistakes,
and averaging their affinities removes part of them (a deep ensemble, Lakshminarayanan et
al. 2017); it costs one network pass per member.

**Confidence per person** (``GroupPrediction.scores``, the det file's box score that the
JRDB-Act AP ranks by): the inference setting ``score`` (:data:`groupdet.scoring.SCORE_RULES`,
:func:`groupdet.scoring.person_scores`). The default, ``product``, is the key-frame box
score times :func:`groupdet.grouper.person_confidence` of the predicted affinity (the
baselines' definition too): for a member of a predicted group of two or more, the mean
affinity to the other members of its group; for a person predicted alone, one minus the
largest affinity to anyone else; 1 for a window of one person. ``group`` uses
:func:`groupdet.scoring.group_confidence` instead (the affinity inside the predicted group
against the largest across it, the same for every member), ``odds`` combines that with the
box score as the probability of a true positive, ``box`` is the box score alone.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from typing import ClassVar

import numpy as np
import torch

from .blend import top_view_affinity
from .checkpoint import K_MODE, Checkpoint, load_checkpoint
from .clustering import average_linkage, eigengap_k, spectral_clustering
from .errors import ConfigError, GroupdetError
from .grouper import GroupPrediction, person_confidence
from .lift import lift_panorama
from .modelspec import (  # ModelSpec and checkpoint_for: this module's API, kept here too
    ENSEMBLE_PREFIX,
    InferenceOptions,
    ModelSpec,
    checkpoint_for,
    parse_model_spec,
    pretrained_path,
)
from .nn.features import pad_features, window_features
from .nn.model import DetectorOutput, GroupDetectorNet
from .nn.stacked import StackedNets
from .params import Interval, Options, check_params
from .scoring import SCORE_RULES, person_scores
from .symmetry import (
    GROUND_MAPS,
    SYMMETRY,
    canonical_maps,
    canonical_pair_maps,
    combine,
    view_features,
)
from .tracks import TrackWindow, fill_gaps, frame_seconds

__all__ = [
    "Detector",
    "ModelSpec",
    "load_detector",
    "load_ensemble",
    "ensemble_members",
    "checkpoint_for",
    "pretrained_path",
    "person_confidence",
    "choose_k",
    "count_components",
    "ENSEMBLE_PREFIX",
]


#: Upper bound of B * N * N per network call (memory of the dense edge tensors).
EDGE_BUDGET = 1 << 17


def choose_k(affinity: np.ndarray, count: float, k_mode: str) -> int:
    """Number of groups for one window: the rounded count clipped to [1, n], the eigengap's
    choice, or the number of components of ``affinity > 0.5`` (``k_mode``)."""
    n = affinity.shape[0]
    if n <= 1:
        return n
    if k_mode == "eigengap":
        return eigengap_k(affinity)
    if k_mode == "components":
        return count_components(affinity > 0.5)
    return int(min(max(int(np.rint(count)), 1), n))


def count_components(adjacency: np.ndarray) -> int:
    """Number of connected components of the undirected graph ``bool[n, n]``.

    Min-label propagation in numpy (a few vectorised passes for the small graphs of a key
    frame; scipy's ``connected_components`` spends most of its time validating input here).
    """
    n = adjacency.shape[0]
    adj = np.asarray(adjacency, bool) | np.asarray(adjacency, bool).T | np.eye(n, dtype=bool)
    labels = np.arange(n)
    while True:
        new = np.where(adj, labels[None, :], n).min(axis=1)
        new = new[new]  # pointer jumping: follow the labels' own labels
        if np.array_equal(new, labels):
            return int(np.unique(labels).size)
        labels = new


def _mean_of(parts: Sequence[tuple[np.ndarray, float]]) -> tuple[np.ndarray, float]:
    """The one ``(affinity, count)`` of ``parts`` (one network, one view) as it is, or their
    order-independent mean (:func:`groupdet.symmetry.combine`)."""
    return parts[0] if len(parts) == 1 else combine([a for a, _ in parts], [c for _, c in parts])


@contextmanager
def _threads(n: int | None) -> Iterator[None]:
    if n is None:
        yield
        return
    old = torch.get_num_threads()
    if old != n:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if old != n:
            torch.set_num_threads(old)


class Detector:
    """The learned group detector as a :class:`~groupdet.grouper.Grouper`.

    Args:
        net: the network (put in eval mode), or a sequence of networks with the same
            :class:`~groupdet.nn.DetectorConfig` (an ensemble: their affinities and counts
            are averaged before grouping; ``self.net`` is the first).
        k_mode: ``"count"``, ``"eigengap"``, ``"components"`` or ``"linkage"`` (see the
            module docstring).
        batch_size: most windows per network call in :meth:`predict_many`.
        threads: torch intra-op threads during a call (restored afterwards); None leaves
            torch's setting. One thread is fastest for the small graphs of a key frame.
        name: the name reported in evaluations.
        symmetry: ``"none"``, ``"ground"``: metric windows are read as the mean over their
            eight images under turns by 90 degrees and mirrors (:mod:`groupdet.symmetry`;
            eight times the network's work for them), so those maps cannot change the
            groups; or ``"canonical"``: as their one image that the window's net motion
            picks (:func:`groupdet.symmetry.canonical_maps`; exactly invariant too, one
            network pass, the tied images averaged where the choice ties); or
            ``"canonical2"``: the mean over that image and its mirror across the motion
            axis (:func:`groupdet.symmetry.canonical_pair_maps`; two passes).
        score: the score per person, one of :data:`groupdet.scoring.SCORE_RULES` (see the
            module docstring; ``"product"`` by default).

    Raises:
        ConfigError: an option outside :attr:`constraints` (``"Detector.k_mode: ..."``).
    """

    #: The inference options' accepted values (:mod:`groupdet.params`).
    constraints: ClassVar = {
        "k_mode": [K_MODE],
        "batch_size": [Interval(int, 1, None)],
        "threads": [None, Interval(int, 1, None)],
        "symmetry": [SYMMETRY],
        "score": [Options(*SCORE_RULES)],
    }

    def __init__(
        self,
        net: GroupDetectorNet | Sequence[GroupDetectorNet],
        k_mode: str = "count",
        batch_size: int = 128,
        threads: int | None = 1,
        name: str = "detector",
        symmetry: str = "none",
        score: str = "product",
    ) -> None:
        check_params(
            {
                "k_mode": k_mode,
                "batch_size": batch_size,
                "threads": threads,
                "symmetry": symmetry,
                "score": score,
            },
            self.constraints,
            "Detector",
        )
        nets = [net] if isinstance(net, GroupDetectorNet) else list(net)
        if not nets:
            raise ConfigError("Detector.net", "an empty ensemble; expected at least one network")
        for i, other in enumerate(nets[1:], start=1):
            if other.config != nets[0].config:
                raise ConfigError(
                    f"Detector.net[{i}]",
                    f"config {other.config} differs from the first network's "
                    f"{nets[0].config}; an ensemble's networks must share one architecture and input",
                )
        self.nets = [n.eval() for n in nets]
        self.net = self.nets[0]
        self.config = self.net.config
        self.k_mode = k_mode
        self.batch_size = batch_size
        self.threads = threads
        self.name = name
        self.symmetry = symmetry
        self.score = score
        self._stackable = StackedNets.supports(self.nets)
        self._stacked: StackedNets | None = None  # built on first use (_outputs)

    @classmethod
    def from_checkpoint(
        cls,
        ckpt: Checkpoint,
        k_mode: str | None = None,
        symmetry: str | None = None,
        score: str | None = None,
        **kwargs,
    ) -> Detector:
        """The detector of a checkpoint, with its own k rule, symmetry and score rule unless
        overridden."""
        name = kwargs.pop("name", None)
        if name is None:
            name = "detector" if ckpt.path is None else f"detector:{ckpt.path.name}"
        return cls(
            ckpt.build_all(),
            k_mode=ckpt.k_mode if k_mode is None else k_mode,
            name=name,
            symmetry=ckpt.symmetry if symmetry is None else symmetry,
            score=ckpt.score if score is None else score,
            **kwargs,
        )

    # ------------------------------------------------------------------ inference
    def forward_windows(self, windows: Sequence[TrackWindow]) -> list[tuple[np.ndarray, float]]:
        """Affinity ``float32[n, n]`` (diagonal 1) and predicted count per window (with
        ``symmetry="ground"``, of a metric window: the mean over its eight images; with
        ``"canonical"``, its canonical image's, :func:`groupdet.symmetry.canonical_maps`; with
        ``"canonical2"``, the mean over that image and its mirror across the motion axis)."""
        return self._forward_read(self.read_as(windows))

    def read_as(self, windows: Sequence[TrackWindow]) -> list[TrackWindow]:
        """The windows as the network reads them: missed boxes filled in
        (``DetectorConfig.fill_gaps``), then panoramas lifted to the ground plane where
        ``DetectorConfig.panorama_lift`` is ``"ground"`` (:func:`groupdet.lift.lift_panorama`),
        and pinhole windows with their intrinsics where ``DetectorConfig.pinhole_lift`` is;
        the same people in the same order."""
        windows = list(windows)
        if self.config.fill_gaps > 0:
            windows = [fill_gaps(w, self.config.fill_gaps) for w in windows]
        panoramas = self.config.panorama_lift == "ground"
        pinholes = self.config.pinhole_lift == "ground"
        if panoramas or pinholes:
            windows = [
                lift_panorama(w, pinhole=True)
                if (w.wrap and panoramas) or (w.intrinsics is not None and pinholes)
                else w
                for w in windows
            ]
        return windows

    def _forward_read(self, windows: list[TrackWindow]) -> list[tuple[np.ndarray, float]]:
        """:meth:`forward_windows` of windows already read (:meth:`read_as`)."""
        if self.symmetry == "none" or all(w.units != "meters" or w.n == 0 for w in windows):
            return self._forward(windows)
        feats, owner = [], []
        for i, w in enumerate(windows):
            if w.units != "meters" or w.n == 0:
                maps = [(0, False)]
            elif self.symmetry == "ground":
                maps = GROUND_MAPS
            elif self.symmetry == "canonical2":
                maps = canonical_pair_maps(w)
            else:
                maps = canonical_maps(w)
            # D depends on the boxes' sizes and overlaps only, the same for every image; the
            # node input of an image is the image of the node input (see view_features).
            x, d = window_features(w, self.config)
            views = [x] if list(maps) == [(0, False)] else view_features(x, maps)
            feats += [(v, d) for v in views]
            owner += [i] * len(views)
        raw = self._run(feats)
        parts: list[list[tuple[np.ndarray, float]]] = [[] for _ in windows]
        for i, r in zip(owner, raw):
            parts[i].append(r)
        return [_mean_of(p) for p in parts]

    def _forward(self, windows: list[TrackWindow]) -> list[tuple[np.ndarray, float]]:
        """One view per window: the network's affinity and count."""
        if len(windows) == 1 and windows[0].n > 0:
            return [self._forward_one(windows[0])]
        return self._run([window_features(w, self.config) for w in windows])

    def _run(self, feats: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[np.ndarray, float]]:
        """The network's affinity and count for each input ``(x float32[n, T, 5], d float32[n,
        n])`` (:func:`groupdet.nn.features.window_features`), batched by size: windows sorted
        by n, at most ``batch_size`` per call and :data:`EDGE_BUDGET` padded edges. Only
        windows of the same length T share a call: padding a shorter one in time would give
        its people leading absent frames, and the network's result would differ from the
        window's own (affinities up to 0.5 apart on camera windows of 3-16 frames)."""
        out: list[tuple[np.ndarray, float] | None] = [None] * len(feats)
        sizes = [x.shape[0] for x, _ in feats]
        lengths = [x.shape[1] for x, _ in feats]
        order = sorted(range(len(feats)), key=lambda i: (lengths[i], sizes[i]))
        with _threads(self.threads), torch.inference_mode():
            start = 0
            while start < len(order):
                nmax = max(sizes[order[start]], 1)
                stop = start + 1
                while (
                    stop < len(order)
                    and stop - start < self.batch_size
                    and lengths[order[stop]] == lengths[order[start]]
                ):
                    nmax = max(nmax, sizes[order[stop]])
                    if (stop - start + 1) * nmax * nmax > EDGE_BUDGET:
                        break
                    stop += 1
                idx = order[start:stop]
                x, dist, mask = pad_features([feats[i] for i in idx])
                per_net = [
                    (res.affinity.numpy(), res.count.numpy())
                    for res in self._outputs(x, dist, mask)
                ]
                for b, i in enumerate(idx):
                    n = sizes[i]
                    members = []
                    for aff, count in per_net:
                        a = aff[b, :n, :n]
                        a = (a + a.T) * np.float32(0.5)
                        np.fill_diagonal(a, 1.0)
                        members.append((a.astype(np.float32), float(count[b])))
                    out[i] = _mean_of(members)
                start = stop
        return out  # type: ignore[return-value]

    def _forward_one(self, window: TrackWindow) -> tuple[np.ndarray, float]:
        """:meth:`_forward` of one window with n >= 1 people: the batch of one is the
        window itself (no padding, no collate), everything else as in the batched path."""
        n = window.n
        x, d = window_features(window, self.config)
        members = []
        with _threads(self.threads), torch.inference_mode():
            outputs = self._outputs(
                torch.from_numpy(x)[None],
                torch.from_numpy(d)[None],
                torch.ones(1, n, dtype=torch.bool),
            )
            for res in outputs:
                a = torch.sigmoid(res.logits[0]).numpy()
                a = (a + a.T) * np.float32(0.5)
                np.fill_diagonal(a, 1.0)
                members.append((a, float(res.count[0])))
        return _mean_of(members)

    def _outputs(
        self, x: torch.Tensor, dist: torch.Tensor, mask: torch.Tensor
    ) -> list[DetectorOutput]:
        """Every network's output of one padded batch (under ``torch.inference_mode``): in
        one stacked pass where :class:`~groupdet.nn.stacked.StackedNets` covers the batch
        (several networks, small graphs), else network by network."""
        if self._stackable:
            stacked = self._stacked
            if stacked is None or not stacked.is_current():
                stacked = self._stacked = StackedNets(self.nets)
            if stacked.covers(mask):
                return stacked(x, dist, mask)
        return [net(x, dist, mask) for net in self.nets]

    def cut_for(
        self, units: str | None = None, frames: int | None = None, step: float | None = None
    ) -> float:
        """The linkage cut of a window of ``units`` with ``frames`` frames ``step`` seconds
        apart (None: unknown): ``linkage_cut``; for ``"pixels"``, ``pixel_linkage_cut`` where
        it is set, raised by ``pixel_cut_per_halving`` for each halving of the window's
        length below the network's (at most 0.95). The length is ``frames`` against
        ``pixel_window_frames``, or, with ``pixel_window_seconds`` set, ``frames * step``
        seconds against it (``step`` None: ``pixel_window_seconds / pixel_window_frames``)."""
        config = self.config
        if units != "pixels":
            return config.linkage_cut
        cut = config.linkage_cut if config.pixel_linkage_cut is None else config.pixel_linkage_cut
        if config.pixel_cut_per_halving <= 0 or frames is None or frames <= 0:
            return cut
        full, length = float(config.pixel_window_frames), float(frames)
        if config.pixel_window_seconds is not None:
            full = config.pixel_window_seconds
            length *= full / config.pixel_window_frames if step is None else step
        if length < full:
            cut = min(0.95, cut + config.pixel_cut_per_halving * math.log2(full / length))
        return cut

    def groups_from(
        self,
        affinity: np.ndarray,
        count: float,
        box_scores: np.ndarray | None = None,
        units: str | None = None,
        frames: int | None = None,
        step: float | None = None,
    ) -> GroupPrediction:
        """Groups from one window's affinity ``float32[n, n]`` and predicted count.

        ``box_scores`` (``float32[n]``, the key-frame detection confidences) enter the score
        per person as the ``score`` rule says (``product``: they multiply the grouping
        confidence, so that in the toolkit's det file a doubtful box ranks low). ``units``,
        ``frames`` and ``step`` (the window's units, length T and frame step in seconds,
        :func:`groupdet.tracks.frame_seconds`): average linkage cuts at :meth:`cut_for` of
        them; None for all groups at ``linkage_cut``.
        """
        if self.k_mode == "linkage":
            labels = average_linkage(affinity, self.cut_for(units, frames, step))
        else:
            labels = spectral_clustering(affinity, k=choose_k(affinity, count, self.k_mode))
        scores = person_scores(self.score, affinity, labels, box_scores)
        return GroupPrediction(labels=labels, scores=scores, affinity=affinity)

    def predict(self, window: TrackWindow) -> GroupPrediction:
        """Groups of one window."""
        return self.predict_many([window])[0]

    def predict_many(self, windows: Iterable[TrackWindow]) -> list[GroupPrediction]:
        """Groups of many windows, batched through the network; same results as :meth:`predict`.

        With ``DetectorConfig.top_view_blend`` > 0 a window given in meters is grouped by the
        network's affinity averaged with ``baseline:proximity``'s
        (:func:`groupdet.blend.top_view_affinity`)."""
        given = list(windows)
        windows = self.read_as(given)
        weight = self.config.top_view_blend
        out = []
        for w0, w, (a, c) in zip(given, windows, self._forward_read(windows)):
            if weight > 0:
                a = top_view_affinity(w0, a, weight)
            p = self.groups_from(a, c, w.key_scores, w.units, w.T, frame_seconds(w))
            if p.affinity.dtype != np.float32:  # blended: float64
                p = replace(p, affinity=p.affinity.astype(np.float32))
            out.append(p)
        return out

    def __repr__(self) -> str:
        members = f", members={len(self.nets)}" if len(self.nets) > 1 else ""
        members += f", score={self.score!r}" if self.score != "product" else ""
        return (
            f"Detector(name={self.name!r}, k_mode={self.k_mode!r}, symmetry={self.symmetry!r}{members}, "
            f"config={self.config})"
        )


def load_detector(
    spec: str, k_mode: str | None = None, symmetry: str | None = None, **kwargs
) -> Detector:
    """A :class:`Detector` from a model spec.

    Args:
        spec: ``"pretrained"`` (the shipped checkpoint) or a checkpoint path; either may end
            in ``#count``, ``#eigengap``, ``#components`` or ``#linkage`` to choose how k is
            picked and ``#symmetry=none|ground|canonical|canonical2`` (default: the checkpoint's own choices, made
            when it was written); see :func:`checkpoint_for`.
        k_mode: overrides the spec's choice.
        symmetry: overrides the spec's choice.
        **kwargs: passed to :class:`Detector` (``batch_size``, ``threads``).

    Raises:
        GroupdetError: unknown k mode or symmetry, missing or invalid checkpoint.
    """
    parsed = checkpoint_for(spec)
    opts = parsed.options
    ckpt = _with_inference(load_checkpoint(parsed.path), opts)
    if opts.network is not None:
        ckpt = _one_network(ckpt, opts.network, spec)
    return Detector.from_checkpoint(
        ckpt,
        k_mode=k_mode if k_mode is not None else opts.k_mode,
        symmetry=symmetry if symmetry is not None else opts.symmetry,
        score=kwargs.pop("score", None) or opts.score,
        name=parsed.name,
        **kwargs,
    )


#: The :class:`~groupdet.modelspec.InferenceOptions` that set the
#: :class:`~groupdet.nn.DetectorConfig` field of their name as they are (the cuts are set
#: together, :func:`_with_inference`).
_CONFIG_OPTIONS = (
    "fill_gaps",
    "panorama_lift",
    "pinhole_lift",
    "top_view_blend",
    "attention_neighbours",
)


def _with_inference(ckpt: Checkpoint, spec: InferenceOptions) -> Checkpoint:
    """The checkpoint with the inference settings ``spec`` gives (the network is the same):
    ``DetectorConfig.linkage_cut``, ``pixel_linkage_cut``, ``pixel_cut_per_halving`` and the
    fields of :data:`_CONFIG_OPTIONS`; those the spec leaves None unchanged, except that a
    ``linkage_cut`` given alone is every window's, whatever its length
    (``pixel_linkage_cut`` None, ``pixel_cut_per_halving`` 0)."""
    config = ckpt.config
    cut, pixel_cut, halving = spec.linkage_cut, spec.pixel_linkage_cut, spec.pixel_cut_per_halving
    if cut is not None:
        config = replace(
            config,
            linkage_cut=cut,
            pixel_linkage_cut=pixel_cut,
            pixel_cut_per_halving=0.0 if halving is None else halving,
        )
    else:
        if pixel_cut is not None:
            config = replace(config, pixel_linkage_cut=pixel_cut)
        if halving is not None:
            config = replace(config, pixel_cut_per_halving=halving)
    given = {k: getattr(spec, k) for k in _CONFIG_OPTIONS if getattr(spec, k) is not None}
    if given:
        config = replace(config, **given)
    return ckpt if config == ckpt.config else replace(ckpt, config=config)


def _one_network(ckpt: Checkpoint, k: int, spec: str) -> Checkpoint:
    """The checkpoint with its ``k``-th network only (``#network=K``)."""
    if k >= ckpt.networks:
        raise GroupdetError(
            f"model spec {spec!r}: '#network={k}': {ckpt.path} holds {ckpt.networks} "
            f"network(s), numbered from 0"
        )
    weights = (ckpt.state_dict, *ckpt.members)[k]
    return replace(ckpt, state_dict=weights, members=())


def ensemble_members(spec: str) -> tuple[list[str], str]:
    """``"ensemble:A.pt,B.pt#linkage"`` -> ``(["A.pt", "B.pt"], "#linkage")``: the member
    specs (stripped; an empty one stays empty) and the inference options, ``#`` included
    (``""`` when none).

    Raises:
        GroupdetError: ``spec`` does not start with :data:`ENSEMBLE_PREFIX`.
    """
    parsed = parse_model_spec(spec)
    if parsed.kind != "ensemble":
        raise GroupdetError(
            f"model spec {spec!r}: an ensemble spec starts with {ENSEMBLE_PREFIX!r}"
        )
    return list(parsed.members), "".join("#" + o for o in parsed.options)


def load_ensemble(
    spec: str, k_mode: str | None = None, symmetry: str | None = None, **kwargs
) -> Detector:
    """A :class:`Detector` averaging several checkpoints of one architecture.

    Args:
        spec: ``ensemble:A.pt,B.pt[,...]``, checkpoint paths (``~`` expanded; ``pretrained``
            names the shipped one) separated by commas, optionally followed by the inference
            options of :func:`checkpoint_for` (``#linkage``, ``#symmetry=ground``, ...), which
            apply to the ensemble.
        k_mode: overrides the spec's choice. Default: the k rule most members' checkpoints
            store (a tie: the first member's among the tied).
        symmetry: overrides the spec's choice. Default: the first member's.
        **kwargs: passed to :class:`Detector` (``batch_size``, ``threads``).

    The ensemble groups with the first member's ``linkage_cut``; every member must have
    the same :class:`~groupdet.nn.DetectorConfig`.

    Raises:
        GroupdetError: fewer than two paths, an unknown option, a missing or invalid
            checkpoint, or members of different configs (the message names the member).
    """
    paths, options = ensemble_members(spec)
    if len(paths) < 2 or not all(paths):
        raise GroupdetError(
            f"model spec {spec!r}: expected {ENSEMBLE_PREFIX}A.pt,B.pt[,...] (two or more checkpoint paths)"
        )
    # the spec's options are the first member's, and apply to every member
    specs = [checkpoint_for(p + (options if i == 0 else "")) for i, p in enumerate(paths)]
    first = specs[0].options
    if first.network is not None:
        raise GroupdetError(
            f"model spec {spec!r}: '#network=K' picks one network of a checkpoint; an "
            "ensemble reads every network of every member"
        )
    mode, sym, score = first.k_mode, first.symmetry, first.score
    ckpts = [_with_inference(load_checkpoint(s.path), first) for s in specs]
    for i, c in enumerate(ckpts[1:], start=1):
        if c.config != ckpts[0].config:
            raise GroupdetError(
                f"model spec {spec!r}: member {paths[i]!r} has another config than {paths[0]!r} "
                f"({c.config} against {ckpts[0].config}); an ensemble's members must share one"
            )
    votes = [c.k_mode for c in ckpts]
    majority = max(votes, key=lambda v: (votes.count(v), -votes.index(v)))
    k = k_mode if k_mode is not None else mode if mode is not None else majority
    sy = symmetry if symmetry is not None else sym if sym is not None else ckpts[0].symmetry
    sc = kwargs.pop("score", None) or score or ckpts[0].score
    name = kwargs.pop("name", f"ensemble:{len(ckpts)}x{ckpts[0].path.name}")
    return Detector(
        [n for c in ckpts for n in c.build_all()],
        k_mode=k,
        symmetry=sy,
        score=sc,
        name=name,
        **kwargs,
    )
