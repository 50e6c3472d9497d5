"""The camera view: what the detector sees, drawn with Pillow.

Each frame of a :class:`~simcrowd.sensors.pipeline.Recording` becomes an image of the
camera (scaled by ``scale``): a plain background (sky above the horizon row, ground below),
every ground-truth person's box outlined in the colour of their group (people alone
grey-blue, the colours of the top-down renderer :func:`simcrowd.render.group_colour`),
occluded people dashed, and the noisy detections as thin white boxes with their track
ids. With ``predicted`` (a detector's groups at some frames), each predicted box gets a
solid band in the colour of its predicted group, so right and wrong groupings can be
told apart at a glance. Boxes across the panorama seam are drawn on both edges.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from .pipeline import Recording

__all__ = ["render_camera_frames", "save_frames"]

_SKY = (46, 52, 64)
_GROUND = (70, 66, 60)
_DET = (235, 235, 235)
_PRED_PALETTE = [
    (255, 225, 25), (0, 200, 255), (255, 80, 200), (120, 255, 120), (255, 150, 40), (180, 130, 255),
    (255, 255, 255), (0, 255, 190), (255, 100, 100), (160, 220, 40),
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


def _dashed_rect(draw, xy, fill, dash: int = 4) -> None:
    x1, y1, x2, y2 = xy
    for a, b, horizontal, at in ((x1, x2, True, y1), (x1, x2, True, y2), (y1, y2, False, x1), (y1, y2, False, x2)):
        t = a
        while t < b:
            e = min(t + dash, b)
            draw.line([(t, at), (e, at)] if horizontal else [(at, t), (at, e)], fill=fill)
            t += 2 * dash


def render_camera_frames(
    rec: Recording,
    frames: Sequence[int] | None = None,
    predicted: Mapping[int, Mapping[int, int]] | None = None,
    predicted_on: str = "detections",
    scale: float = 0.4,
    show_detections: bool = True,
    title: str | None = None,
) -> list:
    """Draw camera frames of ``rec``.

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
        ``PIL.Image`` s (RGB), one per frame.
    """
    if predicted_on not in ("detections", "gt"):
        raise ValueError(f"predicted_on: expected 'detections' or 'gt', got {predicted_on!r}")
    if not scale > 0:
        raise ValueError(f"scale: expected > 0, got {scale}")
    Image, ImageDraw = _pil()
    from ..render import group_colour

    W, H = rec.image_size
    size = (max(1, int(round(W * scale))), max(1, int(round(H * scale))))
    horizon = int(size[1] * 0.5)
    frames = rec.frames.tolist() if frames is None else [int(f) for f in frames]
    gt, det = rec.gt, rec.detections
    g0, g1 = np.searchsorted(gt.frame, frames, "left"), np.searchsorted(gt.frame, frames, "right")
    d0, d1 = np.searchsorted(det.frame, frames, "left"), np.searchsorted(det.frame, frames, "right")
    images = []
    for f, ga, gb, da, db in zip(frames, g0.tolist(), g1.tolist(), d0.tolist(), d1.tolist()):
        img = Image.new("RGB", size, _GROUND)
        draw = ImageDraw.Draw(img)
        draw.rectangle([0, 0, size[0], horizon], fill=_SKY)
        pred = predicted.get(f) if predicted is not None else None
        # Farthest first, so nearer people are drawn on top.
        for r in sorted(range(ga, gb), key=lambda r: -gt.range[r]):
            colour = group_colour(int(gt.group[r]))
            for b in _copies(gt.boxes[r], W, rec.wrap):
                xy = (b * scale).tolist()
                if gt.occlusion[r] >= 2:
                    _dashed_rect(draw, xy, colour)
                else:
                    draw.rectangle(xy, outline=colour, width=2)
                if pred is not None and predicted_on == "gt" and int(gt.person_id[r]) in pred:
                    lab = pred[int(gt.person_id[r])]
                    draw.rectangle([xy[0], xy[1], xy[2], xy[1] + 4], fill=_PRED_PALETTE[lab % len(_PRED_PALETTE)])
        for r in range(da, db):
            tid = int(det.track_id[r])
            for b in _copies(det.boxes[r], W, rec.wrap):
                xy = (b * scale).tolist()
                if show_detections:
                    draw.rectangle(xy, outline=_DET, width=1)
                    draw.text((xy[0] + 1, xy[3] - 11), str(tid), fill=_DET)
                if pred is not None and predicted_on == "detections" and tid in pred:
                    lab = pred[tid]
                    draw.rectangle([xy[0], xy[1] - 5, xy[2], xy[1] - 1], fill=_PRED_PALETTE[lab % len(_PRED_PALETTE)])
        label = f"frame {f}" if title is None else f"{title}  frame {f}"
        draw.text((4, 3), label, fill=(255, 255, 255))
        images.append(img)
    return images


def save_frames(images: list, path, fps: float = 3.0) -> None:
    """Write images as a PNG (the first) or an animated GIF (``.gif``), atomically."""
    import os
    import tempfile
    from pathlib import Path

    path = Path(path)
    if not images:
        raise ValueError("save_frames: no images")
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".png"):
        raise ValueError(f"{path}: expected a .gif or .png file name")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        if suffix == ".gif":
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        else:
            images[0].save(tmp, format="PNG")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
