"""Panorama windows lifted to the ground plane: a 360-degree image read as a top view.

In a 360-degree cylindrical panorama (JRDB's stitched image; ``simcrowd``'s
``PanoramaCamera``) the geometry follows from the image width W alone: ``f = W / (2 pi)``
pixels per radian, a box centred at column u is at bearing ``phi = (W / 2 - u) / f`` from the
camera's forward direction, and an upright person of height H at ground distance rho has a
box ``f H / rho`` pixels tall, whatever the camera's height and the horizon row (the top is
at ``cy - f (H - h_cam) / rho``, the feet at ``cy + f h_cam / rho``). So a person's place on the
ground, in the camera's frame, is ``(rho cos phi, rho sin phi)`` meters with
``rho = f H / h``, H read as :data:`PERSON_HEIGHT_M`.

Read in the image, a stranger at the same bearing 1.5-2.5 m deeper is a small box inside a
nearer one, and a neighbour at the same depth is a box beside it: the image makes depth
neighbours of strangers. Read on the ground, the window is what a top view (the ETH/UCY
scenes, the simulator's world view) shows, with the range's two errors:

- a person 10 % taller or shorter than H reads 10 % farther or nearer. The feet row tells a
  person's height: in a level panorama ``(y2 - cy) / h = h_cam / H`` whatever the range, so
  :func:`height_ratios` reads each person's height against the window's average person from
  the frames whose feet are in the image (log E60);
- box jitter moves the range by its relative size (6 % a frame on the ``jrdb-like`` preset:
  0.5 m at 8 m, which from frame to frame reads as walking), which :func:`lift_panorama`
  removes by reading each kept frame's range from a least-squares line of the person's log
  box height against time over the window (log E59).

:func:`lift_panorama` returns a metric window, as the ETH/UCY world mode gives it: 0.6 m
footprints (:data:`FOOTPRINT_M`) centred on the lifted positions, its frames every
``step_seconds`` back from the key frame (the metric windows' 0.4 s) and padded with leading
frames in which nobody is seen to ``frames`` (their 15), so that a network trained on top
views reads it as one. The detector applies it where its inference setting
``DetectorConfig.panorama_lift`` is ``"ground"`` (``groupdet.detector``). Other pixel windows
are returned unchanged, except, with ``pinhole=True`` (``DetectorConfig.pinhole_lift``), those
that carry their pinhole camera's intrinsics (``TrackWindow.intrinsics``: a level camera's
focal lengths and principal point), read the same way with the pinhole's geometry.
A robot-mounted camera's motion is not removed: positions are in the camera's frame at each
frame, as its pixels were.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .tracks import TrackWindow

__all__ = [
    "FOOTPRINT_M",
    "PERSON_HEIGHT_M",
    "PANORAMA_LIFTS",
    "lift_panorama",
    "ground_positions",
    "height_ratios",
]

#: The side of the square footprint a lifted box gets, meters (the ETH/UCY world mode's).
FOOTPRINT_M = 0.6
#: The height a person is read as, meters.
PERSON_HEIGHT_M = 1.7
#: Height over width of a person's box where a window has no box uncut by the image edge.
DEFAULT_HEIGHT_RATIO = 3.4
#: How a kept frame's range is read (:func:`lift_panorama`).
RANGE_FITS = ("line", "mean")
#: How a person's height is read (:func:`lift_panorama`).
HEIGHTS = ("prior", "calibrated", "calibrated-mid")
#: The spread of adults' log height about its mean (0.09 m sd at 1.7 m).
LOG_HEIGHT_SD = 0.053
#: Calibrated heights are kept in this range, meters.
HEIGHT_RANGE_M = (1.45, 2.0)
#: ``DetectorConfig.panorama_lift`` values: ``none`` (read the image) or ``ground``.
PANORAMA_LIFTS = ("none", "ground")


def ground_positions(
    window: TrackWindow, person_height: float = PERSON_HEIGHT_M, height: str = "calibrated-mid"
) -> np.ndarray:
    """``float64[n, T, 2]`` ground positions (meters, camera frame: x forward, y to the left)
    of a panorama window's boxes, frame by frame (no smoothing), NaN where absent.

    A box cut by the image's top or bottom edge (a person near the camera) takes its height
    from its width times the window's median height-to-width ratio of its uncut boxes.
    ``height`` as in :func:`lift_panorama`.

    Raises:
        ValueError: ``window`` is neither a wrapping pixel window nor one with its pinhole
            intrinsics, or ``height`` is unknown.
    """
    _check_option("ground_positions", "height", height, HEIGHTS)
    log_h, phi, f = _log_heights(window, person_height, height)
    return _ground_xy(f * person_height, log_h, phi, pinhole=not window.wrap)


def _liftable(window: TrackWindow, pinhole: bool) -> bool:
    """Whether :func:`lift_panorama` lifts ``window``: a panorama's pixel window, or with
    ``pinhole`` one that carries its pinhole camera's intrinsics."""
    if window.units != "pixels":
        return False
    return window.wrap or (pinhole and window.intrinsics is not None)


def _check_option(who: str, name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{who}: {name}: expected one of {choices}, got {value!r}")


def _ground_xy(fh: float, log_h: np.ndarray, phi: np.ndarray, pinhole: bool = False) -> np.ndarray:
    """``float64[..., 2]``: the ground places of boxes ``exp(log_h)`` pixels tall at bearings
    ``phi`` (radians), ``fh`` the focal length times the height they are read as. In a
    pinhole image (``pinhole``) a box's height gives the depth along the optical axis, not
    the range, and ``phi`` holds the bearing's tangent ``(cx - u) / fx``."""
    rho = fh / np.exp(log_h)
    if pinhole:
        return np.stack([rho, rho * phi], axis=-1)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi)], axis=-1)


def _log_heights(window: TrackWindow, person_height: float, height: str):
    """``(log_h float64[n, T], phi float64[n, T], f)``: each box's log height (NaN where
    absent; a box cut by the image's edge from its width, see :func:`ground_positions`),
    less the person's log height ratio unless ``height`` is ``"prior"`` (so that
    ``f person_height / exp(log_h)`` is the range), its bearing and the focal length; for a
    pinhole window (``intrinsics``), the bearing's tangent and the vertical focal length
    ``fy`` (``f person_height / exp(log_h)`` is then the depth)."""
    if not _liftable(window, pinhole=True) or window.image_size is None:
        raise ValueError(
            "lift: expected a wrapping (360-degree panorama) pixel window or a pixel window "
            "with its pinhole camera's intrinsics"
        )
    W, H = (float(v) for v in window.image_size)
    f = W / (2 * math.pi) if window.wrap else window.intrinsics[1]
    b = window.boxes.astype(np.float64)
    p = window.present
    width = b[..., 2] - b[..., 0]
    box_h = b[..., 3] - b[..., 1]
    cut = p & ((b[..., 1] <= 0.5) | (b[..., 3] >= H - 1.0))
    uncut = p & ~cut & (width > 0) & (box_h > 0)
    ratio = float(np.median(box_h[uncut] / width[uncut])) if uncut.any() else DEFAULT_HEIGHT_RATIO
    h = np.where(cut, np.maximum(box_h, width * ratio), box_h)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_h = np.where(p & (h > 0), np.log(np.where(h > 0, h, 1.0)), np.nan)
    u = (b[..., 0] + b[..., 2]) / 2
    if window.wrap:
        phi = (W / 2 - u) / f
    else:
        fx, _, cx, _ = window.intrinsics
        phi = (cx - u) / fx
    if height != "prior":
        # rho = f H_i / h = f H exp(r_i) / h: the person's box reads as exp(-r_i) times as tall.
        log_h = log_h - height_ratios(window, person_height, height == "calibrated")[:, None]
    return log_h, phi, f


def height_ratios(
    window: TrackWindow, person_height: float = PERSON_HEIGHT_M, fit_horizon: bool = True
) -> np.ndarray:
    """``float64[n]``: each person's log height over ``person_height``, from the feet row.

    In a level cylindrical panorama a box's feet row is ``y2 = cy + f h_cam / rho`` and its
    height ``h = f H / rho``, so ``(y2 - cy) / h = h_cam / H`` (in a level pinhole image the
    same with the depth for rho and its principal point's row for cy). The window's boxes whose feet
    are in the image give ``y2 = cy + s h`` by least squares (cy the horizon row, s for the
    average person), or, where their heights span less than a ratio 1.3 or they are fewer
    than 8 (or ``fit_horizon`` is false), cy the image's middle row (a pinhole window's
    principal point row) and s the median of
    ``(y2 - cy) / h``. A person's ratio
    ``log(s h / (y2 - cy))`` over the frames its feet are more than a fifth of its box height
    below cy: their median, shrunk towards 0 by its precision against the spread of adults'
    heights (:data:`LOG_HEIGHT_SD`), and kept within :data:`HEIGHT_RANGE_M`; 0 for a person
    with no such frame.
    """
    n = window.n
    out = np.zeros(n)
    if n == 0:
        return out
    H_img = float(window.image_size[1])
    b = window.boxes.astype(np.float64)
    p = window.present
    h = b[..., 3] - b[..., 1]
    y2 = b[..., 3]
    uncut = p & (b[..., 1] > 0.5) & (y2 < H_img - 1.0) & (h > 0)
    if not uncut.any():
        return out
    hs, ys = h[uncut], y2[uncut]
    # the horizon row of a level camera: a panorama's middle row, a pinhole's principal point
    cy = H_img / 2 if window.intrinsics is None else float(window.intrinsics[3])
    slope = None
    if fit_horizon and hs.size >= 8 and hs.max() >= 1.3 * hs.min():
        a, c = np.polyfit(hs, ys, 1)
        if a > 0:
            slope, cy = float(a), float(c)
    if slope is None:
        ratio = (ys - cy) / hs
        slope = float(np.median(ratio))
        if not slope > 0:
            return out
    feet = uncut & (y2 - cy > 0.2 * h)
    lo, hi = (math.log(v / person_height) for v in HEIGHT_RANGE_M)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.log(slope * h / (y2 - cy))
    count = feet.sum(axis=1)
    seen = count > 0
    if not seen.any():
        return out
    v = np.where(feet, r, np.nan)[seen]
    c = count[seen]
    med = _row_medians(v, c)
    mad = _row_medians(np.abs(v - med[:, None]), c)
    sd = np.where(c >= 3, 1.4826 * mad, 0.2)
    var = (math.pi / 2) * sd * sd / c
    w = LOG_HEIGHT_SD**2 / (LOG_HEIGHT_SD**2 + var)
    out[seen] = np.clip(w * med, lo, hi)
    return out


def _row_medians(v: np.ndarray, count: np.ndarray) -> np.ndarray:
    """The median of each row's ``count`` finite values (NaN elsewhere, ``count`` >= 1):
    ``np.nanmedian(v, axis=1)``, without its masked arrays."""
    s = np.sort(v, axis=1)  # NaN last
    rows = np.arange(len(s))
    return (s[rows, (count - 1) // 2] + s[rows, count // 2]) / 2


def _kept_frames(window: TrackWindow, step_seconds: float) -> np.ndarray:
    """Indices of the key frame and of the frames ``step_seconds``, 2 ``step_seconds``, ...
    before it (each the nearest within half a frame step); every frame without ``fps``."""
    T = window.T
    if window.fps is None or T < 2:
        return np.arange(T)
    times = (window.frames - window.frames[-1]) / float(window.fps)
    half = float(np.median(np.diff(times))) / 2 + 1e-9
    kept: list[int] = []
    j = 0
    while True:
        target = -j * step_seconds
        k = int(np.argmin(np.abs(times - target)))
        if abs(times[k] - target) > half or (kept and k >= kept[-1]):
            break
        kept.append(k)
        j += 1
    return np.array(kept[::-1], dtype=np.int64)


def _line_log_heights(log_h: np.ndarray, p: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``float64[n, T]``: per person, the least-squares line of ``log_h`` against ``times``
    over the frames ``p`` marks, evaluated at every frame (the mean under 3 frames)."""
    w = p.astype(np.float64)
    y = np.where(p, log_h, 0.0)
    count = w.sum(axis=1)
    safe = np.maximum(count, 1.0)
    t_mean = (w * times).sum(axis=1) / safe
    y_mean = y.sum(axis=1) / safe
    dt = np.where(p, times - t_mean[:, None], 0.0)
    var = (dt * dt).sum(axis=1)
    cov = (dt * (y - y_mean[:, None] * w)).sum(axis=1)
    slope = np.where((count >= 3) & (var > 0), cov / np.where(var > 0, var, 1.0), 0.0)
    return y_mean[:, None] + slope[:, None] * (times[None, :] - t_mean[:, None])


def _mean_near(
    log_h: np.ndarray, p: np.ndarray, times: np.ndarray, t: float, seconds: float
) -> np.ndarray:
    """``float64[n]``: each person's mean ``log_h`` over the frames within ``seconds`` of
    ``t`` they are seen in (NaN where none)."""
    near = np.abs(times - t) <= seconds + 1e-9
    count = p[:, near].sum(axis=1)
    total = np.where(p[:, near], log_h[:, near], 0.0).sum(axis=1)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def lift_panorama(
    window: TrackWindow,
    *,
    person_height: float = PERSON_HEIGHT_M,
    step_seconds: float = 0.4,
    frames: int = 15,
    range_seconds: float = 0.2,
    range_fit: str = "line",
    height: str = "calibrated-mid",
    pinhole: bool = False,
) -> TrackWindow:
    """A 360-degree panorama window as a metric one (the module docstring); with ``pinhole``
    also a pinhole camera's window that carries its intrinsics; any other window unchanged.

    Args:
        window: n people over T frames; lifted if ``units == "pixels"`` and ``wrap``, or,
            with ``pinhole``, ``intrinsics`` are given (a level pinhole camera's: a box's
            height ``fy H / Z`` gives the depth Z along the optical axis, its centre column
            u the lateral offset ``Z (cx - u) / fx``; the feet row calibrates heights
            against the principal point's row as a panorama's against its middle row).
        person_height: meters a box's height is read as.
        step_seconds: seconds between the lifted window's frames, back from the key frame
            (nearest frames within half a frame step; every frame if the window has no fps).
        frames: the lifted window's length: padded at the front with frames in which nobody
            is seen (frame indices continuing the step backwards), never cut.
        range_fit: ``"line"`` (the default; log E59): a kept frame's range is read from a
            least-squares line of log box height against time over every frame of the window
            the person is seen in (their mean where fewer than 3 are); ``"mean"``: from the
            mean log box height over the frames within ``range_seconds`` of it (log E58).
        range_seconds: see ``range_fit="mean"`` (0: the kept frame's own box).
        height: ``"calibrated-mid"`` (the default; log E60): each person's height from the
            feet row (:func:`height_ratios`) with the horizon at the image's middle row, as a
            level panorama has it; ``"calibrated"``: the same with the horizon row fitted to
            the window's boxes (for a panorama whose horizon is elsewhere); ``"prior"``: every
            person ``person_height`` tall.

    Returns:
        A ``units="meters"`` window with the same people, ids, groups and key-frame scores:
        boxes ``float32[n, T', 4]`` (0.6 m footprints), ``T' = max(frames, kept frames)``.
    """
    if window.n == 0 or not _liftable(window, pinhole):
        return window
    _check_option("lift_panorama", "height", height, HEIGHTS)
    _check_option("lift_panorama", "range_fit", range_fit, RANGE_FITS)
    log_h, phi, f = _log_heights(window, person_height, height)
    kept = _kept_frames(window, step_seconds)
    p = window.present
    timed = window.fps is not None and window.T > 1
    times = (window.frames - window.frames[-1]) / float(window.fps) if timed else None
    if range_fit == "line" and timed:
        kept_log_h = _line_log_heights(log_h, p, times)[:, kept]
    elif range_seconds > 0 and timed:
        kept_log_h = np.stack(
            [_mean_near(log_h, p, times, times[k], range_seconds) for k in kept], 1
        )
    else:
        kept_log_h = log_h[:, kept]
    xy = _ground_xy(f * person_height, kept_log_h, phi[:, kept], pinhole=not window.wrap)
    present = p[:, kept]
    half = FOOTPRINT_M / 2
    boxes = np.concatenate([xy - half, xy + half], axis=-1)
    boxes[~present] = np.nan
    out_frames = window.frames[kept]
    scores = None if window.scores is None else window.scores[:, kept]
    extra = frames - len(kept)
    if extra > 0:
        stride = int(np.median(np.diff(out_frames))) if len(out_frames) > 1 else 1
        lead = out_frames[0] - stride * np.arange(extra, 0, -1)
        out_frames = np.concatenate([lead, out_frames])
        boxes = np.concatenate([np.full((window.n, extra, 4), np.nan), boxes], axis=1)
        present = np.concatenate([np.zeros((window.n, extra), bool), present], axis=1)
        if scores is not None:
            pad = np.full((window.n, extra), np.nan, np.float32)
            scores = np.concatenate([pad, scores], axis=1)
    return replace(
        window,
        boxes=boxes.astype(np.float32),
        present=present,
        frames=out_frames,
        scores=scores,
        image_size=None,
        wrap=False,
        intrinsics=None,
        units="meters",
        key_frame=int(out_frames[-1]),
    )
