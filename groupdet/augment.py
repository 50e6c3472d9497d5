"""Training augmentations for track windows, drawn from a seeded ``numpy.random.Generator``.

Each returns a new :class:`~groupdet.tracks.TrackWindow`; group labels are untouched, since
none of these changes who walks with whom:

- horizontal flip (pixels: ``x -> W - x``; meters: ``x -> -x``);
- rotation of the ground plane about the key-frame centroid (meters only: a top view has no
  preferred direction; boxes stay axis-aligned squares of the same size);
- circular shift of a 360-degree panorama (``wrap``) by a random offset;
- box jitter: centres move by Gaussian noise of ``jitter`` x the box size, sizes scale by
  ``exp(N(0, jitter))``;
- frame dropout: every non-key-frame box is dropped with probability ``dropout`` (a track
  gap, as a tracker would leave);
- identity switch (``switch``: probability per window): a person and their nearest
  neighbour at the key frame swap their tracks' frames before a random frame, as a tracker
  that confused the two there would report them; the key-frame person, and so the label,
  of each track is kept;
- truncation (``truncate``: probability per window): only the last L frames are kept, L
  uniform in 2..T, as a shorter window (or a track born late) gives them;
- hiding (``hide``: probability per window): each person is left out of the window with
  probability :data:`HIDE_SHARE` (at least one kept), as people hidden behind others for
  the whole window are; a subset of a group is still a group, so the labels stay exact,
  and two members whose mates between them are hidden stay together;
- hiding members (``hide_members``: probability per window): as ``hide``, but only members
  of the window's groups of three or more, each such group keeping at least two; pairs and
  people alone are never hidden, so a window loses no pair's label;
- crop (``crop`` = m > 0): a window of more than m people keeps the m people whose
  key-frame centres are nearest to a randomly chosen person's (around the panorama for
  ``wrap``), i.e. a local view of a dense crowd. A subset of a group is still a group, so
  the labels stay exact; it matches dense simulated crowds to the few people in view of a
  real scene and bounds the cost of a training step (dense ``m x m`` edges).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any, ClassVar

import numpy as np

from .params import Interval, Validated
from .tracks import TrackWindow

__all__ = [
    "AugmentConfig",
    "augment_window",
    "flip",
    "rotate",
    "circular_shift",
    "jitter_boxes",
    "drop_frames",
    "crop_nearest",
    "switch_identities",
    "truncate",
    "hide_people",
    "hide_members",
    "HIDE_SHARE",
]

#: The share of a window's people that ``hide`` leaves out (each one independently).
HIDE_SHARE = 0.3


@dataclass(frozen=True)
class AugmentConfig(Validated):
    """Augmentation probabilities and strengths (0 switches one off).

    Args:
        flip: probability of a horizontal flip.
        rotate: probability of a uniform random rotation (meters only).
        shift: probability of a circular shift (panoramas only).
        jitter: box jitter, relative to the box size.
        dropout: per-box probability of dropping a non-key frame.
        crop: most people per window (0 = no crop): larger windows keep the ``crop`` people
            nearest to a random one at the key frame.
        switch: probability of one identity switch in a window (:func:`switch_identities`).
        truncate: probability of keeping only the window's last L frames, L uniform in
            2..T (:func:`truncate`).
        hide: probability of leaving each person out with probability :data:`HIDE_SHARE`
            (:func:`hide_people`).
        hide_members: probability of leaving members of groups of three or more out
            (:func:`hide_members`).

    ``switch`` and ``truncate`` draw from the generator only when above 0, so a recipe
    without them trains bit for bit as before they existed.
    """

    flip: float = 0.5
    rotate: float = 1.0
    shift: float = 1.0
    jitter: float = 0.03
    dropout: float = 0.1
    crop: int = 0
    switch: float = 0.0
    truncate: float = 0.0
    hide: float = 0.0
    hide_members: float = 0.0

    constraints: ClassVar = {
        "flip": [Interval(float, 0, 1)],
        "rotate": [Interval(float, 0, 1)],
        "shift": [Interval(float, 0, 1)],
        "jitter": [Interval(float, 0, 1)],
        "dropout": [Interval(float, 0, 1)],
        "crop": [Interval(int, 0, None)],
        "switch": [Interval(float, 0, 1)],
        "truncate": [Interval(float, 0, 1)],
        "hide": [Interval(float, 0, 1)],
        "hide_members": [Interval(float, 0, 1)],
    }

    @classmethod
    def disabled(cls, crop: int = 0) -> AugmentConfig:
        """Every augmentation off; ``crop`` (most people per window, 0 = no crop) kept."""
        return cls(**{**{f.name: 0 for f in fields(cls)}, "crop": crop})

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain mapping (read back with :func:`groupdet.params.from_mapping`)."""
        return asdict(self)


def _with_boxes(
    window: TrackWindow, boxes: np.ndarray, present: np.ndarray | None = None
) -> TrackWindow:
    present = window.present if present is None else present
    return replace(
        window,
        boxes=np.where(present[..., None], boxes, np.nan).astype(np.float32),
        present=present,
    )


def flip(window: TrackWindow) -> TrackWindow:
    """Mirror x: about the image width for pixels, about 0 for meters."""
    b = window.boxes.astype(np.float64)
    ref = window.image_size[0] if window.units == "pixels" else 0.0
    out = b.copy()
    out[..., 0] = ref - b[..., 2]
    out[..., 2] = ref - b[..., 0]
    return _with_boxes(window, out)


def rotate(window: TrackWindow, angle: float) -> TrackWindow:
    """Rotate box centres by ``angle`` radians about the key-frame centroid (meters only)."""
    if window.units != "meters" or window.n == 0:
        return window
    b = window.boxes.astype(np.float64)
    c = (b[..., :2] + b[..., 2:]) / 2
    half = (b[..., 2:] - b[..., :2]) / 2
    kc = c[:, -1].mean(axis=0)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    c = (c - kc) @ rot.T + kc
    return _with_boxes(window, np.concatenate([c - half, c + half], axis=-1))


def circular_shift(window: TrackWindow, offset: float) -> TrackWindow:
    """Shift a panorama by ``offset`` pixels; boxes whose centre passes the seam wrap around."""
    if not window.wrap:
        return window
    W = window.image_size[0]
    b = window.boxes.astype(np.float64).copy()
    b[..., [0, 2]] += offset
    cx = (b[..., 0] + b[..., 2]) / 2
    b[..., [0, 2]] -= (np.floor(cx / W) * W)[..., None]
    return _with_boxes(window, b)


def jitter_boxes(window: TrackWindow, rng: np.random.Generator, strength: float) -> TrackWindow:
    """Gaussian centre noise (``strength`` x size) and log-normal size noise."""
    b = window.boxes.astype(np.float64)
    size = b[..., 2:] - b[..., :2]
    c = (b[..., :2] + b[..., 2:]) / 2 + rng.normal(0.0, strength, size.shape) * size
    size = size * np.exp(rng.normal(0.0, strength, size.shape))
    return _with_boxes(window, np.concatenate([c - size / 2, c + size / 2], axis=-1))


def drop_frames(window: TrackWindow, rng: np.random.Generator, rate: float) -> TrackWindow:
    """Drop each non-key-frame box with probability ``rate``."""
    keep = rng.random(window.present.shape) >= rate
    keep[:, -1] = True
    return _with_boxes(window, window.boxes, window.present & keep)


def truncate(window: TrackWindow, length: int) -> TrackWindow:
    """The window's last ``length`` frames (``length >= 1``; the window itself if it has no
    more): every person is present at the key frame, so everyone stays."""
    if length >= window.T:
        return window
    if length < 1:
        raise ValueError(f"truncate: length must be >= 1, got {length}")
    cut = slice(window.T - length, None)
    return replace(
        window,
        boxes=window.boxes[:, cut],
        present=window.present[:, cut],
        frames=window.frames[cut],
        scores=None if window.scores is None else window.scores[:, cut],
    )


def switch_identities(window: TrackWindow, i: int, j: int, frame: int) -> TrackWindow:
    """Persons ``i`` and ``j`` swap their tracks' frames before window frame ``frame`` (boxes,
    presence, scores; ``1 <= frame <= T - 1``), as a tracker that switched their ids there
    would report them: each track ends on its own key-frame person, so the labels stand."""
    if i == j or not 1 <= frame < window.T:
        raise ValueError(
            f"switch_identities: expected two people and 1 <= frame < T, got {i}, {j}, {frame}"
        )

    def swap(a: np.ndarray) -> np.ndarray:
        out = a.copy()
        out[i, :frame], out[j, :frame] = a[j, :frame], a[i, :frame]
        return out

    return replace(
        window,
        boxes=swap(window.boxes),
        present=swap(window.present),
        scores=None if window.scores is None else swap(window.scores),
    )


def _key_centres(window: TrackWindow) -> np.ndarray:
    """``float64[n, 2]``: each person's centre at their last present frame."""
    c = window.centers.astype(np.float64)
    last = np.where(
        window.present.any(axis=1),
        window.T - 1 - np.argmax(window.present[:, ::-1], axis=1),
        window.T - 1,
    )
    out = c[np.arange(window.n), last]
    return np.nan_to_num(out, nan=0.0)


def _distances_from(window: TrackWindow, anchor: int) -> np.ndarray:
    """``float64[n]``: each person's distance from person ``anchor`` at their last sighting
    (``units``; along the panorama's circle for ``wrap``)."""
    c = _key_centres(window)
    d = c - c[anchor]
    if window.wrap:
        W = float(window.image_size[0])
        d[:, 0] = (d[:, 0] + W / 2) % W - W / 2
    return np.hypot(d[:, 0], d[:, 1])


def _nearest(window: TrackWindow, i: int) -> int:
    """The person nearest to ``i`` at the key frame (around the panorama for ``wrap``)."""
    dist = _distances_from(window, i)
    dist[i] = np.inf
    return int(np.argmin(dist))


def crop_nearest(window: TrackWindow, anchor: int, size: int) -> TrackWindow:
    """Keep the ``size`` people nearest to person ``anchor`` (key-frame centres; along the
    panorama's circle for ``wrap``, the anchor first among ties); unchanged if ``n <= size``.
    People keep their original order."""
    if window.n <= size:
        return window
    dist = _distances_from(window, anchor)
    dist[anchor] = -1.0
    keep = np.sort(np.argsort(dist, kind="stable")[:size])
    return window.subset(keep)


def hide_people(window: TrackWindow, u: np.ndarray) -> TrackWindow:
    """``window`` without the people ``i`` whose ``u[i]`` (``float[n]`` uniforms in [0, 1)) is
    below :data:`HIDE_SHARE`; the one with the largest ``u`` is kept if all would go. People
    keep their order and labels."""
    keep = np.asarray(u) >= HIDE_SHARE
    if not keep.any():
        keep[int(np.argmax(u))] = True
    return window if keep.all() else window.subset(np.flatnonzero(keep))


def hide_members(window: TrackWindow, u: np.ndarray) -> TrackWindow:
    """``window`` without the members ``i`` of groups of three or more (labels >= 0) whose
    ``u[i]`` (``float[n]`` uniforms in [0, 1)) is below :data:`HIDE_SHARE`, each group keeping
    at least two (its two largest ``u`` where fewer would stay). Pairs, people alone and
    unknown labels are never hidden; people keep their order and labels."""
    u = np.asarray(u)
    g = window.groups
    keep = np.ones(window.n, bool)
    for label in np.unique(g[g >= 0]):
        members = np.flatnonzero(g == label)
        if members.size < 3:
            continue
        stay = u[members] >= HIDE_SHARE
        if stay.sum() < 2:
            stay[np.argsort(-u[members], kind="stable")[:2]] = True
        keep[members[~stay]] = False
    return window if keep.all() else window.subset(np.flatnonzero(keep))


def augment_window(
    window: TrackWindow, rng: np.random.Generator, config: AugmentConfig
) -> TrackWindow:
    """Apply the augmentations of ``config`` in a fixed order, every draw from ``rng``.

    The number of draws does not depend on the window's content, only on its shape and the
    config, so the same seed gives the same augmentations bit for bit. The crop (if any)
    comes first, so the other augmentations draw for the cropped window only.
    """
    if window.n == 0:
        return window
    if config.crop > 0:
        window = crop_nearest(window, min(int(rng.random() * window.n), window.n - 1), config.crop)
    if config.hide > 0:
        u, who = rng.random(), rng.random(window.n)
        if u < config.hide:
            window = hide_people(window, who)
    if config.hide_members > 0:
        u, who = rng.random(), rng.random(window.n)
        if u < config.hide_members:
            window = hide_members(window, who)
    u = rng.random(3)
    angle = rng.uniform(0.0, 2.0 * np.pi)
    offset = rng.uniform(0.0, window.image_size[0]) if window.image_size is not None else 0.0
    if u[0] < config.flip:
        window = flip(window)
    if u[1] < config.rotate:
        window = rotate(window, angle)
    if u[2] < config.shift:
        window = circular_shift(window, offset)
    if config.jitter > 0:
        window = jitter_boxes(window, rng, config.jitter)
    if config.dropout > 0:
        window = drop_frames(window, rng, config.dropout)
    if config.switch > 0:
        u, who, when = rng.random(3)
        if u < config.switch and window.n >= 2 and window.T >= 2:
            i = min(int(who * window.n), window.n - 1)
            window = switch_identities(
                window, i, _nearest(window, i), 1 + int(when * (window.T - 1))
            )
    if config.truncate > 0:
        u, size = rng.random(2)
        if u < config.truncate and window.T > 2:
            window = truncate(window, 2 + min(int(size * (window.T - 1)), window.T - 2))
    return window
