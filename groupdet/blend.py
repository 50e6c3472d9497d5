"""A blend of group detectors: their pair affinities averaged, then grouped once.

Every detector of the package returns a same-group affinity per pair with the same
calibration point: the learned detector groups by average linkage at ``linkage_cut``
(0.5 by default), and the baselines ``baseline:proximity`` and ``baseline:threshold`` map
their tuned cut to affinity 0.5 (``0.5 ** (distance / threshold)``). A weighted mean of
such affinities, grouped by average linkage at 0.5, is therefore a product-of-experts
style combination in which neither member's scale dominates. It asks whether a learned
detector adds to a hand-made rule (and the rule to it): members that make different
mistakes gain where the other is unsure. Row ``prior per-window + proximity`` of
``benchmarks/sim_to_real.py`` measures it (log E21).

Model spec (``groupdet.registry.load_grouper``): ``blend:SPEC;SPEC[;...]``, members with
equal weights, grouped at 0.5, e.g.
``blend:pretrained#symmetry=ground;baseline:proximity?threshold=2.25``.

:func:`top_view_affinity` is the same mean inside the learned detector, for the windows
given in meters only (``DetectorConfig.top_view_blend``, log E69-E70): blended with
``baseline:proximity`` the shipped recipe's network scores .850 on the real scenes held out
(nine fold models) against .829 alone, and on the campus panoramas .715 against .795,
where the rule's body widths are read in pixels; so pixel windows are left to the network.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from .baselines import ProximityBaseline
from .clustering import average_linkage
from .errors import ConfigError, SpecError
from .grouper import Grouper, GroupPrediction, person_confidence
from .modelspec import BLEND_PREFIX, parse_model_spec
from .tracks import TrackWindow

__all__ = ["Blend", "BLEND_PREFIX", "blend_members", "top_view_affinity"]


def blend_members(spec: str) -> list[str]:
    """``"blend:A;B"`` -> ``["A", "B"]``: the member model specs (stripped).

    Raises:
        SpecError: ``spec`` is not a blend, has fewer than two members, an empty one, or a
            member that is itself a blend.
    """
    parsed = parse_model_spec(spec)
    if parsed.kind != "blend":
        raise SpecError(f"model spec {spec!r}: a blend spec starts with {BLEND_PREFIX!r}")
    parts = list(parsed.members)
    if len(parts) < 2 or not all(parts):
        raise SpecError(
            f"model spec {spec!r}: expected blend:SPEC;SPEC[;...], two or more non-empty model specs"
        )
    if any(parse_model_spec(p).kind == "blend" for p in parts):
        raise SpecError(f"model spec {spec!r}: a blend's members cannot be blends")
    return parts


class Blend:
    """Group detectors whose affinities are averaged, then grouped by average linkage.

    Args:
        members: two or more detectors whose predictions carry an affinity
            (``GroupPrediction.affinity``, ``float[n, n]`` in [0, 1]).
        weights: one positive weight per member (normalised to sum to 1); default equal.
        cut: the mean blended affinity an average-linkage merge needs, in (0, 1).

    Each window's affinity is ``sum_i w_i A_i``; its groups are
    ``groupdet.clustering.average_linkage(A, cut)``; each person's score is
    :func:`groupdet.grouper.person_confidence` of the blend. Deterministic when the members
    are.
    """

    def __init__(
        self, members: Sequence[Grouper], weights: Sequence[float] | None = None, cut: float = 0.5
    ):
        members = list(members)
        if len(members) < 2:
            raise ConfigError(f"Blend: expected two or more members, got {len(members)}")
        w = np.ones(len(members)) if weights is None else np.asarray(list(weights), np.float64)
        if w.shape != (len(members),) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ConfigError(
                f"Blend: expected one positive weight per member ({len(members)}), got {list(weights or [])}"
            )
        if not 0.0 < float(cut) < 1.0:
            raise ConfigError(f"Blend: cut: expected a number in (0, 1), got {cut}")
        self.members = members
        self.weights = w / w.sum()
        self.cut = float(cut)
        self.name = (
            "blend("
            + ", ".join(f"{m.name} x {wi:.3g}" for m, wi in zip(members, self.weights))
            + f"; cut {self.cut:g})"
        )

    def _combine(self, window: TrackWindow, preds: Sequence[GroupPrediction]) -> GroupPrediction:
        n = window.n
        total = np.zeros((n, n), np.float64)
        for member, w, p in zip(self.members, self.weights, preds):
            if p.affinity is None:
                raise ConfigError(
                    f"Blend: member {member.name} returns no affinity; only detectors with one can be blended"
                )
            a = np.asarray(p.affinity, np.float64)
            if a.shape != (n, n):
                raise ConfigError(
                    f"Blend: member {member.name} returned an affinity of shape {a.shape} for {n} people"
                )
            total += w * a
        total = np.clip((total + total.T) / 2.0, 0.0, 1.0)
        labels = average_linkage(total, self.cut)  # one label per person; none for an empty window
        return GroupPrediction(labels, person_confidence(total, labels), total.astype(np.float32))

    def predict(self, window: TrackWindow) -> GroupPrediction:
        return self._combine(window, [m.predict(window) for m in self.members])

    def predict_many(self, windows: Iterable[TrackWindow]) -> list[GroupPrediction]:
        windows = list(windows)
        by_member = [m.predict_many(windows) for m in self.members]
        return [self._combine(w, preds) for w, preds in zip(windows, zip(*by_member))]

    def __repr__(self) -> str:
        return self.name


def top_view_affinity(window: TrackWindow, affinity: np.ndarray, weight: float) -> np.ndarray:
    """A detector's affinity ``float[n, n]`` for ``window`` averaged with
    ``baseline:proximity``'s (its defaults) where the window is given in meters.

    The mean is :class:`Blend`'s, members weighted ``1 - weight`` and ``weight``:
    ``(1 - weight) A + weight P``, made symmetric and clipped to [0, 1] (``float64[n, n]``).
    A window in pixels, one of fewer than two people or ``weight`` 0 gives ``affinity``
    back unchanged (the same array). ``window`` is the window as given (the rule reads its
    boxes, gaps and all, as it would alone).
    """
    if weight <= 0 or window.units != "meters" or window.n < 2:
        return affinity
    rule = ProximityBaseline().affinity(window).astype(np.float64)
    total = (1.0 - weight) * np.asarray(affinity, np.float64) + weight * rule
    return np.clip((total + total.T) / 2.0, 0.0, 1.0)
