"""The camera view: what the detector sees, drawn with Pillow.

Each frame of a :class:`~simcrowd.sensors.records.Recording` becomes an image of the
camera (scaled by ``scale``): a plain background (sky above the horizon row, ground below),
every ground-truth person's box outlined in the colour of their group (the colours of the
top-down renderer :func:`simcrowd.render.topdown.group_colour`; people alone in a neutral grey here,
so that they do not look like the white detections), severely occluded people dashed, fully
occluded ones (no camera sees them) dotted and dimmed, and the noisy detections as thin
white boxes with their track ids. The title sits on a dark strip. With ``predicted`` (a
detector's groups at some frames), each predicted box gets a solid band in the colour of
its predicted group (grey when predicted alone), so right and wrong groupings can be told
apart at a glance. Boxes across the panorama seam are drawn on both edges.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence

import numpy as np

from ..sensors.records import Recording
from .topdown import group_colour

__all__ = ["iter_camera_frames", "render_camera_frames", "save_frames"]

_SKY = (46, 52, 64)
_GROUND = (70, 66, 60)
_DET = (255, 255, 255)
_ALONE = (125, 125, 125)  # people alone (the top-down view's grey-blue is too close to white)
_TITLE_BG = (20, 22, 28)
_PRED_PALETTE = [
    (255, 225, 25),
    (0, 200, 255),
    (255, 80, 200),
    (120, 255, 120),
    (255, 150, 40),
    (180, 130, 255),
    (255, 255, 255),
    (0, 255, 190),
    (255, 100, 100),
    (160, 220, 40),
]


def _pil():
    try:
        from PIL import Image, ImageDraw
    except ImportError as exc:  # pragma: no cover
        raise ImportError("rendering needs Pillow: pip install pillow") from exc
    return Image, ImageDraw


def _copies(box: np.ndarray, width: float, wrap: bool) -> list[np.ndarray]:
    if wrap and box[2] > width:
        return [box, box - np.array([width, 0, width, 0])]
    return [box]


def _dashed_rect(draw, xy, fill, dash: int = 4, gap: int | None = None) -> None:
    x1, y1, x2, y2 = xy
    gap = dash if gap is None else gap
    for a, b, horizontal, at in (
        (x1, x2, True, y1),
        (x1, x2, True, y2),
        (y1, y2, False, x1),
        (y1, y2, False, x2),
    ):
        t = a
        while t < b:
            e = min(t + dash, b)
            draw.line([(t, at), (e, at)] if horizontal else [(at, t), (at, e)], fill=fill)
            t += dash + gap


def _dim(colour, background, amount: float = 0.55):
    return tuple(int(round(c * (1 - amount) + b * amount)) for c, b in zip(colour, background))


def iter_camera_frames(
    rec: Recording,
    frames: Sequence[int] | None = None,
    predicted: Mapping[int, Mapping[int, int]] | None = None,
    predicted_on: str = "detections",
    scale: float = 0.4,
    show_detections: bool = True,
    title: str | None = None,
) -> Iterator:
    """Draw camera frames of ``rec``, one at a time (each is drawn when asked for).

    Args:
        rec: a sensed sequence.
        frames: frame indices to draw (default: every frame of ``rec``).
        predicted: frame -> {id: predicted group label}: ids are track ids
            (``predicted_on="detections"``) or person ids (``"gt"``).
        predicted_on: which boxes ``predicted`` refers to.
        scale: image scale (0.4 turns the 3760 x 480 panorama into 1504 x 192).
        show_detections: draw the tracker's boxes.
        title: text in the top-left corner (the frame index is appended).

    Returns:
        An iterator of ``PIL.Image`` s (RGB), one per frame.

    Raises:
        ValueError: a bad ``predicted_on`` or ``scale`` (at once, before the first frame).
    """
    if predicted_on not in ("detections", "gt"):
        raise ValueError(f"predicted_on: expected 'detections' or 'gt', got {predicted_on!r}")
    if not scale > 0:
        raise ValueError(f"scale: expected > 0, got {scale}")
    return _camera_frames(rec, frames, predicted, predicted_on, scale, show_detections, title)


def _camera_frames(rec, frames, predicted, predicted_on, scale, show_detections, title) -> Iterator:
    Image, ImageDraw = _pil()

    W, H = rec.image_size
    size = (max(1, int(round(W * scale))), max(1, int(round(H * scale))))
    horizon = int(size[1] * 0.5)
    frames = rec.frames.tolist() if frames is None else [int(f) for f in frames]
    gt, det = rec.gt, rec.detections
    g0, g1 = np.searchsorted(gt.frame, frames, "left"), np.searchsorted(gt.frame, frames, "right")
    d0, d1 = np.searchsorted(det.frame, frames, "left"), np.searchsorted(det.frame, frames, "right")
    for f, ga, gb, da, db in zip(frames, g0.tolist(), g1.tolist(), d0.tolist(), d1.tolist()):
        img = Image.new("RGB", size, _GROUND)
        draw = ImageDraw.Draw(img)
        draw.rectangle([0, 0, size[0], horizon], fill=_SKY)
        pred = predicted.get(f) if predicted is not None else None
        band = {}
        if pred is not None:
            sizes = Counter(pred.values())
            # A predicted group of one (a person alone) gets the grey of people alone.
            band = {
                i: (_ALONE if sizes[lab] == 1 else _PRED_PALETTE[lab % len(_PRED_PALETTE)])
                for i, lab in pred.items()
            }
        # Farthest first, so nearer people are drawn on top.
        for r in sorted(range(ga, gb), key=lambda r: -gt.range[r]):
            group = int(gt.group[r])
            colour = group_colour(group) if group >= 0 else _ALONE
            for b in _copies(gt.boxes[r], W, rec.wrap):
                xy = (b * scale).tolist()
                if gt.occlusion[r] >= 3:
                    _dashed_rect(
                        draw, xy, _dim(colour, _SKY if xy[1] < horizon else _GROUND), dash=1, gap=3
                    )
                elif gt.occlusion[r] == 2:
                    _dashed_rect(draw, xy, colour)
                else:
                    draw.rectangle(xy, outline=colour, width=2)
                if predicted_on == "gt" and int(gt.person_id[r]) in band:
                    draw.rectangle(
                        [xy[0], xy[1], xy[2], xy[1] + 4], fill=band[int(gt.person_id[r])]
                    )
        for r in range(da, db):
            tid = int(det.track_id[r])
            for b in _copies(det.boxes[r], W, rec.wrap):
                xy = (b * scale).tolist()
                if show_detections:
                    draw.rectangle(xy, outline=_DET, width=1)
                    draw.text((xy[0] + 1, xy[3] - 11), str(tid), fill=_DET)
                if predicted_on == "detections" and tid in band:
                    draw.rectangle([xy[0], xy[1] - 5, xy[2], xy[1] - 1], fill=band[tid])
        label = f"frame {f}" if title is None else f"{title}  |  frame {f}"
        box = draw.textbbox((4, 3), label)
        draw.rectangle([0, 0, box[2] + 4, box[3] + 3], fill=_TITLE_BG)
        draw.text((4, 3), label, fill=(255, 255, 255))
        yield img


def render_camera_frames(
    rec: Recording,
    frames: Sequence[int] | None = None,
    predicted: Mapping[int, Mapping[int, int]] | None = None,
    predicted_on: str = "detections",
    scale: float = 0.4,
    show_detections: bool = True,
    title: str | None = None,
) -> list:
    """:func:`iter_camera_frames` as a list of ``PIL.Image`` s (RGB), one per frame."""
    return list(
        iter_camera_frames(rec, frames, predicted, predicted_on, scale, show_detections, title)
    )


def save_frames(
    images: Iterable,
    path,
    fps: float = 3.0,
    progress: bool = False,
    total: int | None = None,
    threads: int | None = None,
) -> None:
    """Write images as a PNG (the first) or an animated GIF (``.gif``), atomically.

    ``images`` may be any iterable (e.g. :func:`iter_camera_frames`): a GIF's frames are
    written one at a time as they are drawn (:func:`simcrowd.render.gif.write_gif`), with a
    progress bar on stderr when ``progress`` (on a terminal only; ``total``: the number of images);
    ``threads``: see :func:`~simcrowd.render.gif.write_gif`.
    """
    from pathlib import Path

    from groupdet.fileio import atomic_path

    from .gif import write_gif

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".png"):
        raise ValueError(f"{path}: expected a .gif or .png file name")
    images = iter(images)
    first = next(images, None)
    if first is None:
        raise ValueError("save_frames: no images")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        write_gif(
            path,
            itertools.chain([first], images),
            duration=int(1000 / fps),
            total=total,
            progress=progress,
            desc="render camera",
            threads=threads,
        )
    else:
        with atomic_path(path) as tmp:
            first.save(tmp, format="PNG")
