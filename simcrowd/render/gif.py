"""Animated GIFs written one frame at a time, with Pillow (imported lazily).

Pillow's own ``Image.save(..., save_all=True, append_images=...)`` converts every frame
before it writes the first one, so its memory grows with the number of frames (about 0.6 MB
per 900 x 620 frame, on top of the frames the caller keeps to hand it a list). A
:class:`GifWriter` takes one RGB frame at a time and writes each frame as soon as the next
distinct one arrives (a frame identical to the one before only lengthens that one's
duration), so it holds a few frames whatever the length of the animation (the last distinct
one converted, the one not yet written, and the first while it is the only distinct one).
:func:`write_gif` converts the next few frames to their palettes in threads while one is
written (the conversion is most of the time spent, and Pillow runs it without holding the
interpreter lock).

The bytes are those of Pillow's ``save_all``: every step is Pillow's own (the adaptive
palette of each frame, the bounding box of what changed since the frame before, the
unchanged pixels made transparent, the frame's header and LZW data), taken in the order
Pillow takes them. Whether the installed Pillow can be followed this way is checked once per
process, by writing a small animation both ways and comparing the bytes; where it cannot
(another Pillow version), the frames are collected and handed to Pillow's ``save_all`` at
the end: the same file, without the flat memory.
"""

from __future__ import annotations

import functools
import io
import os
from collections import deque
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any, BinaryIO, NamedTuple

__all__ = ["GifWriter", "write_gif", "streams", "default_threads"]


def _pil():
    try:
        from PIL import GifImagePlugin, Image
    except ImportError as exc:  # pragma: no cover
        raise ImportError("rendering needs Pillow: pip install pillow") from exc
    return Image, GifImagePlugin


class _Frame(NamedTuple):
    im: Any  # PIL.Image, mode "P"
    bbox: tuple[int, int, int, int] | None  # None: the first frame, drawn whole
    encoderinfo: dict


class GifWriter:
    """An animated GIF written to ``fp`` frame by frame: :meth:`append` each RGB frame, then
    :meth:`close` (which writes the end of the file; ``fp`` itself stays open).

    Args:
        fp: a binary file open for writing.
        duration: milliseconds per frame.
        loop: the NETSCAPE loop count (0: forever).
        stream: write frame by frame (the default where :func:`streams` holds), else keep the
            frames and hand them to Pillow's ``save_all`` at :meth:`close` (the same bytes).
    """

    def __init__(self, fp: BinaryIO, duration: int, loop: int = 0, stream: bool | None = None):
        if not (isinstance(duration, int) and duration >= 0):
            raise ValueError(
                f"duration: expected a non-negative integer of milliseconds, got {duration!r}"
            )
        self._fp = fp
        self._duration = duration
        self._loop = loop
        self._stream = streams() if stream is None else bool(stream)
        # What Pillow's save puts in the first image's encoderinfo (no palette given: optimize).
        self._info: dict = {"duration": duration, "loop": loop, "optimize": True}
        self._first = None  # the first RGB frame, kept while it is the only distinct frame
        self._kept: list = []  # stream=False: every frame
        self._previous = None  # the last distinct frame, converted (what the next is compared to)
        self._pending: _Frame | None = None  # converted, not yet written (its duration may grow)
        self._written = 0
        self._size: tuple[int, int] | None = None  # (W, H) pixels of every frame
        self.frames = 0  #: frames appended so far
        self._closed = False

    @staticmethod
    def convert(image):
        """``image`` in the palette mode Pillow writes (its adaptive palette of at most 256
        colours): the slow step of writing a frame, which Pillow runs without holding the
        interpreter lock, so threads can convert the next frames while one is written."""
        _, G = _pil()
        return G._normalize_mode(image)

    def append(self, image, converted=None) -> None:
        """Add one frame: a ``PIL.Image`` in mode ``"RGB"`` of the animation's size;
        ``converted``: :meth:`convert` of it, if already done."""
        if self._closed:
            raise ValueError("GifWriter: append after close")
        if image.mode != "RGB":
            raise ValueError(f"GifWriter: expected an RGB image, got mode {image.mode!r}")
        if self._size is None:
            self._size = image.size
        elif image.size != self._size:
            raise ValueError(
                f"GifWriter: frame of {image.size[0]} x {image.size[1]} pixels after frames of "
                f"{self._size[0]} x {self._size[1]}"
            )
        self.frames += 1
        if not self._stream:
            self._kept.append(image)
            if self._first is None:
                self._first = image
            return
        _, G = _pil()
        im_frame = self.convert(image) if converted is None else converted  # a new image
        if self._first is None:
            self._first = image
            for k, v in im_frame.info.items():
                if k != "transparency" and isinstance(k, str):
                    self._info.setdefault(k, v)
        encoderinfo = self._info.copy()
        if "transparency" in im_frame.info:
            encoderinfo.setdefault("transparency", im_frame.info["transparency"])
        im_frame = G._normalize_palette(im_frame, None, encoderinfo)
        diff_frame = None
        if self._pending is not None and self._previous is not None:
            delta, bbox = G._getbbox(self._previous, im_frame)
            if not bbox:  # identical to the frame before: that one lasts longer
                if encoderinfo.get("duration"):
                    pending = self._pending.encoderinfo
                    pending["duration"] = pending.get("duration", 0) + encoderinfo["duration"]
                return
            if self._pending.encoderinfo.get("disposal") == 2:  # pragma: no cover - never asked for
                raise ValueError("GifWriter: disposal 2 is not supported")
            if encoderinfo.get("optimize") and im_frame.mode != "1":
                if "transparency" not in encoderinfo:
                    try:
                        encoderinfo["transparency"] = im_frame.palette._new_color_index(im_frame)
                    except ValueError:  # all 256 colours in use: no index left for "unchanged"
                        pass
                if "transparency" in encoderinfo:
                    from PIL import ImageChops

                    if delta.mode == "RGBA":
                        r, g, b, a = delta.split()
                        delta = ImageChops.lighter(
                            ImageChops.lighter(r, g), ImageChops.lighter(b, a)
                        )
                    unchanged = delta.point([255, *(0,) * 255], "1")
                    diff_frame = im_frame.copy()
                    diff_frame.paste(encoderinfo["transparency"], mask=unchanged)
        else:
            bbox = None
        self._previous = im_frame
        if self._pending is not None:
            self._write(self._pending)
            self._first = None
        self._pending = _Frame(diff_frame or im_frame, bbox, encoderinfo)

    def _write(self, frame: _Frame) -> None:
        _, G = _pil()
        im_frame = frame.im
        if not frame.bbox:
            for s in G._get_global_header(im_frame, frame.encoderinfo):
                self._fp.write(s)
            offset = (0, 0)
        else:
            frame.encoderinfo["include_color_table"] = True
            if frame.bbox != (0, 0, *im_frame.size):
                im_frame = im_frame.crop(frame.bbox)
            offset = frame.bbox[:2]
        G._write_frame_data(self._fp, im_frame, offset, frame.encoderinfo)
        self._written += 1

    def close(self) -> None:
        """Write what is pending and the end of the file (``fp`` stays open)."""
        if self._closed:
            return
        if not self.frames:
            raise ValueError("GifWriter: no frames")
        self._closed = True
        if not self._stream:
            first, rest = self._kept[0], self._kept[1:]
            self._kept = []
            first.save(
                self._fp,
                format="GIF",
                save_all=True,
                append_images=rest,
                duration=self._duration,
                loop=self._loop,
            )
            return
        if self._written == 0:
            # One distinct frame: Pillow writes a still image lasting all the frames' time.
            assert self._pending is not None
            self._first.save(
                self._fp,
                format="GIF",
                save_all=True,
                duration=self._pending.encoderinfo["duration"],
                loop=self._loop,
            )
        else:
            self._write(self._pending)
            self._fp.write(b";")
            if hasattr(self._fp, "flush"):
                self._fp.flush()
        self._pending = self._previous = self._first = None


def _probe_frames() -> list:
    """A small animation exercising each step of the writer: a repeated frame, changes of
    palette, a frame with every one of 256 colours (no index left for transparency)."""
    import numpy as np

    Image, _ = _pil()
    rng = np.random.default_rng(0)
    a = np.zeros((24, 40, 3), np.uint8)
    a[:12] = (46, 52, 64)
    a[12:] = (70, 66, 60)
    b = a.copy()
    b[3:9, 5:15] = (230, 25, 75)
    c = b.copy()
    c[14:20, 22:30] = (60, 180, 75)
    full = np.stack(np.meshgrid(np.arange(16) * 16, np.arange(16) * 16, indexing="ij"), -1).reshape(
        256, 2
    )
    d = np.zeros((16, 16, 3), np.uint8)
    d.reshape(256, 3)[:, :2] = full
    d.reshape(256, 3)[:, 2] = rng.integers(0, 256, 256)
    d = np.pad(d, ((4, 4), (12, 12), (0, 0)), mode="edge")
    return [Image.fromarray(x, "RGB") for x in (a, a, b, c, c, c, d, a)]


@functools.cache
def streams() -> bool:
    """Whether :class:`GifWriter` writes frame by frame with the installed Pillow: checked
    once per process by writing a small animation both ways and comparing the bytes."""
    frames = _probe_frames()
    ref = io.BytesIO()
    frames[0].save(ref, format="GIF", save_all=True, append_images=frames[1:], duration=200, loop=0)
    ours = io.BytesIO()
    try:
        w = GifWriter(ours, 200, 0, stream=True)
        for f in frames:
            w.append(f)
        w.close()
    except Exception:  # another Pillow's helpers: collect and let Pillow write
        return False
    return ours.getvalue() == ref.getvalue()


def default_threads() -> int:
    """Threads converting frames ahead of the writer: the usable CPU cores, at most 4."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))


def _with_conversions(images: Iterable, threads: int) -> Iterator[tuple[Any, Any]]:
    """``(image, GifWriter.convert(image) or None)`` in the order of ``images``: with
    ``threads`` > 1 the conversions run in that many threads, at most ``threads`` frames ahead
    of the one handed out (so at most ``threads + 1`` frames are alive here)."""
    if threads <= 1 or not streams():
        for image in images:
            yield image, None
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(threads, thread_name_prefix="gif-convert") as pool:
        ahead: deque = deque()
        for image in images:
            ahead.append((image, pool.submit(GifWriter.convert, image)))
            if len(ahead) > threads:
                image, job = ahead.popleft()
                yield image, job.result()
        while ahead:
            image, job = ahead.popleft()
            yield image, job.result()


def write_gif(
    path: str | Path,
    images: Iterable,
    duration: int,
    loop: int = 0,
    total: int | None = None,
    progress: bool = False,
    desc: str = "render",
    threads: int | None = None,
) -> Path:
    """Write the RGB ``images`` (any iterable: each is drawn when asked for) as an animated GIF
    at ``path``, atomically: nothing is left at ``path`` when drawing fails part-way.

    Args:
        duration: milliseconds per frame.
        loop: loop count (0: forever).
        total: the number of images, for the progress bar.
        progress: a progress bar (frames written) on stderr, shown on a terminal only.
        desc: the progress bar's label.
        threads: threads converting frames to their palettes ahead of the writer (default
            :func:`default_threads`; the bytes do not depend on it).

    Raises:
        ValueError: no images.
    """
    from tqdm import tqdm

    from groupdet.fileio import atomic_path

    path = Path(path)
    threads = default_threads() if threads is None else int(threads)
    with atomic_path(path) as tmp, open(tmp, "wb") as fp:
        writer = GifWriter(fp, duration, loop)
        with tqdm(total=total, unit="frame", desc=desc, disable=None if progress else True) as bar:
            for image, converted in _with_conversions(images, threads):
                writer.append(image, converted)
                bar.update(1)
        writer.close()
    return path
