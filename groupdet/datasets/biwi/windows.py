"""Detector windows of an ETH/UCY scene folder (:func:`load_biwi`, :func:`scene_samples`) and
its statistics: the evaluation protocol's windows, footprint boxes in meters or pixels."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np

from ...errors import ConfigError, DataError
from ...params import Interval, Options, check_params
from ...tracks import Sample, TrackWindow, key_frame_boxes
from .files import (
    FOOTPRINT_M,
    IMAGE_SIZE,
    ObsMat,
    default_homography,
    read_groups,
    read_homography,
    read_obsmat,
    world_to_image,
)


def _footprint_boxes(
    positions: np.ndarray, mode: str, H: np.ndarray | None, body_height: float | None
) -> np.ndarray:
    """``float64[N, 4]`` xyxy boxes (meters or pixels) of the 0.6 m footprints at ``positions``."""
    half = FOOTPRINT_M / 2
    if mode == "world":
        return np.concatenate([positions - half, positions + half], axis=1)
    offsets = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    corners = world_to_image(H, positions[:, None, :] + offsets[None])  # [N, 4, 2] (x, y) px
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    boxes = np.concatenate([lo, hi], axis=1)
    if body_height is not None:
        x, y = corners[..., 0], corners[..., 1]
        area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
        scale = np.sqrt(area) / FOOTPRINT_M  # px per meter at the person
        boxes[:, 1] -= body_height * scale
    return boxes


def _scene_files(scene_dir: Path) -> tuple[Path, Path]:
    if not scene_dir.is_dir():
        raise DataError(
            f"{scene_dir}: not a scene folder (expected a folder with obsmat.txt and groups.txt)"
        )
    obsmat, groups = scene_dir / "obsmat.txt", scene_dir / "groups.txt"
    for f in (obsmat, groups):
        if not f.is_file():
            raise DataError(
                f"{scene_dir}: missing {f.name} (a BIWI/UCY scene folder has obsmat.txt and groups.txt)"
            )
    return obsmat, groups


#: Accepted values of :func:`load_biwi`'s options (:mod:`groupdet.params`).
LOAD_CONSTRAINTS = {
    "mode": [Options("world", "image")],
    "window_steps": [Interval(int, 1, None)],
    "key_every": [Interval(int, 1, None)],
    "body_height": [None, Interval(float, 0, math.inf, closed="neither")],
}


def load_biwi(
    scene_dir: str | Path,
    mode: str = "world",
    homography: str | Path | None = None,
    body_height: float | None = None,
    window_steps: int = 15,
    key_every: int = 5,
    progress: bool = False,
    image_size: tuple[int, int] = IMAGE_SIZE,
) -> list[Sample]:
    """Load a BIWI/UCY scene folder as detector windows (see the module doc for the protocol).

    Args:
        scene_dir: folder with ``obsmat.txt``, ``groups.txt`` and (for ``mode="image"``) a
            homography file.
        mode: ``"world"`` (0.6 m square footprints in meters) or ``"image"`` (their enclosing
            pixel boxes through the homography).
        homography: image mode only: a file name inside ``scene_dir`` or a path; default
            :func:`default_homography` (``H-old.txt`` if present, else ``H.txt``).
        body_height: image mode only: extend each box upwards by this height in meters at the
            local scale (1.7 for oblique views); ``None`` keeps the footprint box.
        window_steps: annotation steps per window, key frame included (15 = 6 s).
        key_every: annotation steps between key frames (5 = 2 s).
        progress: show a tqdm progress bar over key frames.
        image_size: image mode only: ``(width, height)`` in pixels (720 x 576 for UCY).

    Returns:
        Samples sorted by key frame; ``window.frames`` are video frame indices (``fps`` =
        video frames per second, 25 for UCY), ``source="biwi"``, ``sequence`` = the folder
        name; ``gt`` = the key-frame boxes with the group labels.
    """
    check_params(
        {
            "mode": mode,
            "window_steps": window_steps,
            "key_every": key_every,
            "body_height": body_height,
        },
        LOAD_CONSTRAINTS,
    )
    if mode == "world" and (homography is not None or body_height is not None):
        raise ConfigError("mode", "homography and body_height apply to mode='image' only")
    scene_dir = Path(scene_dir)
    obsmat_path, groups_path = _scene_files(scene_dir)
    obs = read_obsmat(obsmat_path)
    H = None
    if mode == "image":
        if homography is None:
            hpath = default_homography(scene_dir)
        else:
            hpath = Path(homography)
            if not hpath.is_absolute() and (scene_dir / hpath).is_file():
                hpath = scene_dir / hpath
        if not hpath.is_file():
            raise DataError(f"{hpath}: homography file not found")
        H = read_homography(hpath)
    groups = read_groups(groups_path, known_ids=obs.ids)
    return scene_samples(
        obs,
        groups,
        scene_dir.name,
        mode=mode,
        homography=H,
        body_height=body_height,
        window_steps=window_steps,
        key_every=key_every,
        progress=progress,
        image_size=image_size,
    )


def scene_samples(
    obs: ObsMat,
    groups: list[list[int]],
    sequence: str,
    mode: str = "world",
    homography: np.ndarray | None = None,
    body_height: float | None = None,
    window_steps: int = 15,
    key_every: int = 5,
    progress: bool = False,
    image_size: tuple[int, int] = IMAGE_SIZE,
) -> list[Sample]:
    """The protocol's windows of a scene already in memory: the one implementation behind
    :func:`load_biwi` (which reads the files first) and the simulator's in-memory ETH/UCY
    export (``simcrowd generate --formats windows``).

    Args:
        obs: the rows (:func:`read_obsmat` or :func:`obsmat_from_rows`).
        groups: the groups, lists of person ids (:func:`read_groups` or :func:`merge_groups`,
            restricted to ``obs.ids``).
        sequence: the windows' ``sequence`` name (``load_biwi``: the folder's name).
        mode, body_height, window_steps, key_every, progress, image_size: as
            :func:`load_biwi`.
        homography: image mode: the ``float64[3, 3]`` image -> world matrix; None in world mode.

    Returns:
        Samples sorted by key frame (see :func:`load_biwi`), ``source="biwi"``.
    """
    check_params(
        {
            "mode": mode,
            "window_steps": window_steps,
            "key_every": key_every,
            "body_height": body_height,
        },
        LOAD_CONSTRAINTS,
    )
    if mode == "image" and homography is None:
        raise ConfigError("homography", "mode='image' needs the image -> world homography")
    if mode == "world" and (homography is not None or body_height is not None):
        raise ConfigError("mode", "homography and body_height apply to mode='image' only")
    H = homography
    label_of = {pid: g for g, members in enumerate(groups) for pid in members}

    boxes_all = _footprint_boxes(obs.positions, mode, H, body_height).astype(np.float32)
    step = obs.frame_step
    first = int(obs.frames[0])
    step_idx = obs.steps  # int64[N], the annotation step of each row (off-grid frames snapped)
    n_steps = int(step_idx[-1]) + 1
    # Row lookup per step: rows are sorted by frame, so each step is a contiguous slice.
    starts = np.searchsorted(step_idx, np.arange(n_steps + 1))
    key_steps = range(window_steps - 1, n_steps, key_every)

    unit = "pixels" if mode == "image" else "meters"
    size = (float(image_size[0]), float(image_size[1])) if mode == "image" else None
    iterator = key_steps
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(key_steps, desc=f"biwi {sequence}", unit="window", disable=None)
    samples: list[Sample] = []
    T = window_steps
    for ks in iterator:
        lo, hi = starts[ks], starts[ks + 1]
        people = obs.person_ids[lo:hi]  # sorted ids present at the key frame
        n = people.shape[0]
        if n == 0:
            continue  # nobody annotated: nothing to group, not a window
        boxes = np.full((n, T, 4), np.nan, np.float32)
        present = np.zeros((n, T), bool)
        w0 = ks - T + 1
        rlo, rhi = starts[max(w0, 0)], hi
        if n:
            rows = np.arange(rlo, rhi)
            col = np.searchsorted(people, obs.person_ids[rows])
            col_ok = (col < n) & (people[np.minimum(col, n - 1)] == obs.person_ids[rows])
            rows, col = rows[col_ok], col[col_ok]
            t = step_idx[rows] - w0
            boxes[col, t] = boxes_all[rows]
            present[col, t] = True
        groups_w = _window_groups(people, label_of)
        window = TrackWindow(
            boxes=boxes,
            present=present,
            person_ids=people,
            frames=first + step * np.arange(w0, ks + 1),
            groups=groups_w,
            image_size=size,
            wrap=False,
            units=unit,
            fps=obs.fps,
            source="biwi",
            sequence=sequence,
        )
        samples.append(Sample(window=window, gt=key_frame_boxes(window)))
    return samples


def _window_groups(people: np.ndarray, label_of: dict[int, int]) -> np.ndarray:
    """``int64[n]`` labels: the labelled groups restricted to ``people``, the rest singletons.

    A labelled group with a single member present is a singleton too. Labels are the
    canonical 0, 1, ... in order of first appearance."""
    raw = [label_of.get(int(p), -1 - k) for k, p in enumerate(people.tolist())]
    counts = Counter(raw)
    out = np.empty(len(raw), np.int64)
    seen: dict[object, int] = {}
    for k, lab in enumerate(raw):
        key = lab if (lab >= 0 and counts[lab] >= 2) else ("alone", k)
        out[k] = seen.setdefault(key, len(seen))
    return out


def scene_statistics(scene_dir: str | Path) -> dict:
    """The statistics of a scene folder, as tabulated in ``groupdet/data/ucy/README.md``.

    Returns a dict:
        ``people``: distinct person ids in ``obsmat.txt``;
        ``groups``: groups of >= 2 people (after merging overlapping lines);
        ``group_sizes``: ``{size: count}``;
        ``alone``: people in no group;
        ``mean_people_per_step``: rows / distinct annotated frames;
        ``median_group_distance_m``: median over the pairs of members of a group of their
            mean distance (meters) over the frames both are annotated in (pairs never
            annotated together are left out).
    """
    scene_dir = Path(scene_dir)
    obsmat_path, groups_path = _scene_files(scene_dir)
    obs = read_obsmat(obsmat_path)
    ids = obs.ids
    groups = read_groups(groups_path, known_ids=ids)
    # Position table [person, step] for the pair distances.
    step_idx = obs.steps
    col = np.searchsorted(ids, obs.person_ids)
    table = np.full((ids.size, int(step_idx[-1]) + 1, 2), np.nan)
    table[col, step_idx] = obs.positions
    pair_means = []
    for members in groups:
        rows = table[np.searchsorted(ids, members)]
        for a in range(len(members)):
            for b in range(a + 1, len(members)):
                d = np.linalg.norm(rows[a] - rows[b], axis=1)
                d = d[np.isfinite(d)]
                if d.size:
                    pair_means.append(float(d.mean()))
    in_groups = sum(len(g) for g in groups)
    return {
        "people": int(ids.size),
        "groups": len(groups),
        "group_sizes": dict(sorted(Counter(len(g) for g in groups).items())),
        "alone": int(ids.size - in_groups),
        "mean_people_per_step": len(obs) / int(np.unique(obs.frames).size),
        "median_group_distance_m": float(np.median(pair_means)) if pair_means else float("nan"),
    }
