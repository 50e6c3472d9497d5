"""Animated GIFs written frame by frame: the bytes of Pillow's ``save_all``, whatever the
frames (repeated ones, palettes that change, all 256 colours in use, frames over 512 x 512
pixels whose palettes Pillow does not shrink), with or without threads converting ahead."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from simcrowd.render.gif import GifWriter, _probe_frames, streams, write_gif


def _pillow(frames, duration=200):
    buf = io.BytesIO()
    frames[0].save(
        buf, format="GIF", save_all=True, append_images=frames[1:], duration=duration, loop=0
    )
    return buf.getvalue()


def _ours(frames, duration=200):
    buf = io.BytesIO()
    w = GifWriter(buf, duration, 0, stream=True)
    for f in frames:
        w.append(f)
    w.close()
    return buf.getvalue()


def _large(n: int) -> list:
    """``n`` frames of 620 x 450 pixels (over 512 x 512): a disc moving over a background."""
    rng = np.random.default_rng(3)
    base = np.full((450, 620, 3), (252, 252, 248), np.uint8)
    base[40:80, 30:600] = (170, 170, 170)
    out = []
    for k in range(n):
        a = base.copy()
        x = 40 + 37 * k
        a[200:230, x : x + 30] = (230, 25, 75)
        a[300 + k : 310 + k, 100:140] = rng.integers(0, 256, 3)
        out.append(Image.fromarray(a, "RGB"))
    return out


SEQUENCES = {
    "probe": _probe_frames(),
    "repeats at the end": _probe_frames() + [_probe_frames()[-1]] * 3,
    "one frame": _probe_frames()[:1],
    "one frame repeated": _probe_frames()[:1] * 4,
    "large": _large(5),
    "large with a repeat": (lambda f: [f[0], f[1], f[1], f[2]])(_large(3)),
}


@pytest.mark.parametrize("name", sorted(SEQUENCES))
def test_frame_by_frame_bytes_are_pillows(name):
    frames = SEQUENCES[name]
    assert _ours(frames) == _pillow(frames)
    assert _ours(frames, duration=67) == _pillow(frames, duration=67)


def test_the_installed_pillow_is_followed_frame_by_frame():
    assert streams()


@pytest.mark.parametrize("threads", [1, 3])
def test_write_gif_from_a_generator_with_threads_gives_the_same_file(tmp_path, threads):
    frames = _large(6) + _probe_frames()[:0]
    out = write_gif(tmp_path / "a.gif", (f for f in frames), duration=200, threads=threads)
    assert out.read_bytes() == _pillow(frames)


def test_without_streaming_the_frames_go_to_pillow_at_the_end():
    frames = SEQUENCES["probe"]
    buf = io.BytesIO()
    w = GifWriter(buf, 200, 0, stream=False)
    for f in frames:
        w.append(f)
    assert buf.getvalue() == b""  # nothing written before close
    w.close()
    assert buf.getvalue() == _pillow(frames)


def test_bad_frames_and_no_frames_are_errors(tmp_path):
    w = GifWriter(io.BytesIO(), 100)
    with pytest.raises(ValueError, match="RGB"):
        w.append(Image.new("L", (8, 8)))
    w.append(Image.new("RGB", (8, 8)))
    with pytest.raises(ValueError, match="4 x 4 pixels after frames of 8 x 8"):
        w.append(Image.new("RGB", (4, 4)))
    with pytest.raises(ValueError, match="no frames"):
        GifWriter(io.BytesIO(), 100).close()
    with pytest.raises(ValueError, match="no frames"):
        write_gif(tmp_path / "e.gif", iter([]), duration=100)
    assert not list(tmp_path.iterdir())  # nothing left behind
