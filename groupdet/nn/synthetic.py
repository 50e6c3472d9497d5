"""Synthetic track windows: groups walking together as random walks.

For tests, benchmarks and smoke trainings when no dataset is at hand. Each group gets a
random start and heading and walks with a constant speed plus noise; its members keep
small offsets from the group centre (about 0.4-0.8 m), singletons walk alone. Boxes are
0.6 m squares in meters, or projected to pixels at a fixed scale.
"""

from __future__ import annotations

import numpy as np

from ..tracks import TrackWindow

__all__ = ["random_walk_window", "random_walk_windows"]


def random_walk_window(
    rng: np.random.Generator,
    n: int,
    T: int = 15,
    units: str = "meters",
    gap_rate: float = 0.1,
    area: float = 20.0,
    fps: float = 2.5,
) -> TrackWindow:
    """One window of ``n`` people in random groups (sizes 1-4).

    Args:
        rng: the random generator (all draws come from it).
        n: number of people.
        T: frames per window.
        units: ``"meters"`` (0.6 m boxes) or ``"pixels"`` (40 px per meter, 1000 x 800 image).
        gap_rate: probability that a person is missing at a non-key frame.
        area: side of the square scene in meters.
        fps: frame rate.
    """
    sizes: list[int] = []
    while sum(sizes) < n:
        sizes.append(int(min(rng.choice([1, 1, 2, 2, 3, 4]), n - sum(sizes))))
    groups = np.repeat(np.arange(len(sizes)), sizes)
    dt = 1.0 / fps
    centres = np.zeros((n, T, 2))
    for g, size in enumerate(sizes):
        start = rng.uniform(0, area, 2)
        heading = rng.uniform(0, 2 * np.pi)
        speed = rng.uniform(0.6, 1.5)
        vel = speed * np.array([np.cos(heading), np.sin(heading)])
        steps = vel * dt + rng.normal(0, 0.05, (T, 2))
        path = start + np.cumsum(steps, axis=0)
        offsets = rng.normal(0, 0.5, (size, 2)) if size > 1 else np.zeros((1, 2))
        members = np.flatnonzero(groups == g)
        centres[members] = path[None] + offsets[:, None] + rng.normal(0, 0.03, (size, T, 2))
    half = 0.3
    boxes = np.concatenate([centres - half, centres + half], axis=-1)
    image_size = None
    if units == "pixels":
        boxes = boxes * 40.0
        image_size = (1000.0, 800.0)
    present = rng.random((n, T)) >= gap_rate
    present[:, -1] = True
    order = rng.permutation(n)
    return TrackWindow(
        boxes=boxes[order].astype(np.float32),
        present=present[order],
        person_ids=np.arange(n),
        frames=np.arange(T),
        groups=groups[order],
        image_size=image_size,
        units=units,
        fps=fps,
        source="synthetic",
        sequence="random_walk",
    )


def random_walk_windows(
    rng: np.random.Generator, count: int, n: int | tuple[int, int], **kwargs
) -> list[TrackWindow]:
    """``count`` windows; ``n`` people each, or a number drawn from ``[lo, hi]``."""
    out = []
    for _ in range(count):
        size = n if isinstance(n, int) else int(rng.integers(n[0], n[1] + 1))
        out.append(random_walk_window(rng, size, **kwargs))
    return out
