"""Top-down drawings of a run: PNG (one frame) or animated GIF, with Pillow.

Walls and obstacles grey, sinks and spawn areas faint, each social group in its own
colour with thin lines joining its members, people alone in light grey-blue. A walking
person is a ring with a short tail (where they were 1 s ago) and a heading tick; a
standing person is a filled disc with a heading tick, so standing groups read as
clusters of solid dots facing each other. The robot is a black triangle.

Pillow is imported lazily (the simulator does not need it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from groupdet.fileio import atomic_path

from ..crowd.state import FrameState
from ..scenario import Scenario

__all__ = ["group_colour", "draw_frame", "Painter", "render", "view_transform"]

_PALETTE = [
    (230, 25, 75),
    (60, 180, 75),
    (0, 130, 200),
    (245, 130, 48),
    (145, 30, 180),
    (70, 200, 200),
    (240, 50, 230),
    (150, 170, 20),
    (170, 110, 40),
    (128, 0, 0),
    (0, 128, 128),
    (0, 0, 128),
    (200, 150, 0),
    (100, 100, 255),
    (255, 90, 90),
    (30, 110, 30),
]
_ALONE = (150, 165, 190)
_STANDING_SPEED = 0.2  # m/s: slower counts as standing in the drawing


def _pil():
    try:
        from PIL import Image, ImageDraw
    except ImportError as exc:  # pragma: no cover
        raise ImportError("rendering needs Pillow: pip install pillow") from exc
    return Image, ImageDraw


def group_colour(group_id: int) -> tuple[int, int, int]:
    """The drawing colour of a group id (people alone: grey-blue)."""
    return _ALONE if group_id < 0 else _PALETTE[(group_id * 7) % len(_PALETTE)]


class _View:
    def __init__(self, scenario: Scenario, width: int):
        b = scenario.bounds
        self.x0, self.y1 = b.x0, b.y1
        self.scale = (width - 20) / (b.x1 - b.x0)
        self.size = (width, int(round((b.y1 - b.y0) * self.scale)) + 20)

    def __call__(self, x: float, y: float) -> tuple[float, float]:
        return (10 + (x - self.x0) * self.scale, 10 + (self.y1 - y) * self.scale)


def view_transform(scenario: Scenario, width: int = 900):
    """``(to_pixels, scale, size)`` of :func:`draw_frame`'s picture: ``to_pixels(x, y)`` maps
    meters to pixel coordinates, ``scale`` is pixels per meter, ``size`` the image's ``(W, H)``
    (to draw more on a frame, e.g. a navigation environment's group spaces and goal)."""
    view = _View(scenario, width)
    return view, view.scale, view.size


class Painter:
    """Draws top-down frames of one scenario at one width: the static layers (sinks, spawn
    areas, obstacles, walls) are drawn once and copied under each frame's people."""

    def __init__(self, scenario: Scenario, width: int = 900):
        Image, ImageDraw = _pil()
        self.scenario = scenario
        self.view = view = _View(scenario, width)
        img = Image.new("RGB", view.size, (252, 252, 248))
        dr = ImageDraw.Draw(img)
        s = view.scale
        for sink in scenario.sinks.values():
            r = sink.area
            dr.rectangle([view(r.x0, r.y1), view(r.x1, r.y0)], fill=(236, 242, 236))
        for src in scenario.sources:
            r = src.area
            dr.rectangle([view(r.x0, r.y1), view(r.x1, r.y0)], fill=(242, 238, 230))
        for poly in scenario.obstacles:
            dr.polygon([view(x, y) for x, y in poly], fill=(170, 170, 170), outline=(110, 110, 110))
        for line in scenario.walls:
            dr.line([view(x, y) for x, y in line], fill=(110, 110, 110), width=max(2, int(0.1 * s)))
        self._background = img

    def draw(self, state: FrameState, past: FrameState | None = None, label: str | None = None):
        """One top-down ``PIL.Image`` (RGB, :attr:`view` ``.size`` pixels) of ``state``; ``past``
        (an earlier frame) gives the walkers' tails."""
        _, ImageDraw = _pil()
        scenario, view = self.scenario, self.view
        img = self._background.copy()
        dr = ImageDraw.Draw(img)
        s = view.scale
        if state.n:
            speed = np.linalg.norm(state.velocity, axis=1)
            prev = {}
            if past is not None:
                prev = {int(p): past.position[k] for k, p in enumerate(past.ids)}
            # links between members of a group
            for g in np.unique(state.group[state.group >= 0]):
                idx = np.flatnonzero(state.group == g)
                pts = state.position[idx]
                c = group_colour(int(g))
                for a in range(len(idx)):
                    d = np.linalg.norm(pts - pts[a], axis=1)
                    d[a] = np.inf
                    b = int(np.argmin(d))
                    dr.line([view(*pts[a]), view(*pts[b])], fill=c, width=max(1, int(0.04 * s)))
            for k in range(state.n):
                x, y = state.position[k]
                r = state.radius[k] * s
                c = group_colour(int(state.group[k]))
                cx, cy = view(x, y)
                pid = int(state.ids[k])
                standing = speed[k] < _STANDING_SPEED
                if not standing and pid in prev:
                    dr.line(
                        [view(*prev[pid]), (cx, cy)],
                        fill=tuple(int(v * 0.5 + 127) for v in c),
                        width=max(1, int(0.08 * s)),
                    )
                box = [cx - r, cy - r, cx + r, cy + r]
                if standing:
                    dr.ellipse(box, fill=c, outline=(40, 40, 40), width=max(1, int(0.03 * s)))
                else:
                    dr.ellipse(box, fill=(255, 255, 255), outline=c, width=max(2, int(0.07 * s)))
                h = state.heading[k]
                dr.line(
                    [(cx, cy), (cx + 1.4 * r * math.cos(h), cy - 1.4 * r * math.sin(h))],
                    fill=(30, 30, 30),
                    width=max(1, int(0.04 * s)),
                )
        if state.robot is not None:
            rb = state.robot
            cx, cy = view(rb.x, rb.y)
            L = 0.5 * s
            pts = [
                (cx + L * math.cos(rb.yaw + a), cy - L * math.sin(rb.yaw + a))
                for a in (0.0, 2.5, -2.5)
            ]
            dr.polygon(pts, fill=(20, 20, 20))
        dr.text(
            (12, 12),
            label
            if label is not None
            else f"{scenario.name}  t = {state.time:6.1f} s  n = {state.n}",
            fill=(20, 20, 20),
        )
        return img


def draw_frame(
    state: FrameState,
    scenario: Scenario,
    width: int = 900,
    past: FrameState | None = None,
    label: str | None = None,
):
    """One top-down ``PIL.Image`` of ``state``; ``past`` (an earlier frame) gives the walkers' tails.
    (To draw many frames of one scenario, :class:`Painter` draws the static layers once.)"""
    return Painter(scenario, width).draw(state, past, label)


def render(
    frames: Sequence[FrameState],
    scenario: Scenario,
    out: str | Path,
    fps: float | None = None,
    width: int = 900,
    progress: bool = False,
    threads: int | None = None,
) -> Path:
    """Draw ``frames`` to ``out``: a ``.png`` gets the last frame, a ``.gif`` all of them.

    ``fps`` of the GIF (default: the frames' own rate). The GIF's frames are drawn and written
    one at a time (:func:`simcrowd.render.gif.write_gif`: memory does not grow with their
    number); ``progress`` shows a bar of frames written on stderr (on a terminal only);
    ``threads``: see :func:`~simcrowd.render.gif.write_gif`.
    Written atomically.
    """
    from .gif import write_gif

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".png", ".gif"):
        raise ValueError(f"{out}: expected a .png or .gif file name")
    if not frames:
        raise ValueError("nothing to draw: no frames")
    rate = scenario.fps if fps is None else fps
    # the tail: where each walker was one second earlier
    lag = max(1, int(round(scenario.fps * 1.0)))
    times = [f.time for f in frames]
    dt_frames = (times[1] - times[0]) if len(times) > 1 else 1.0 / scenario.fps
    lag = max(1, int(round(1.0 / max(dt_frames, 1e-9)))) if len(times) > 1 else lag
    painter = Painter(scenario, width)
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".png":
        img = painter.draw(frames[-1], frames[max(0, len(frames) - 1 - lag)])
        with atomic_path(out) as tmp:
            img.save(tmp, format="PNG")
        return out
    images = (painter.draw(f, frames[max(0, i - lag)]) for i, f in enumerate(frames))
    return write_gif(
        out,
        images,
        duration=int(round(1000 / rate)),
        total=len(frames),
        progress=progress,
        desc=f"render {scenario.name}",
        threads=threads,
    )
