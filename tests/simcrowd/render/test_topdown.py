"""Top-down GIFs: drawn and written one frame at a time (the number of frames alive does not
grow with the animation's length), with a progress bar on a terminal; the camera view's
GIFs likewise."""

from __future__ import annotations

import io
import weakref

import pytest

from simcrowd.cli import main
from simcrowd.crowd.simulation import simulate
from simcrowd.render import camera, topdown
from simcrowd.render.gif import default_threads
from simcrowd.scenario import load_scenario

# Two walkers crossing a small square and a robot: every frame differs from the one before.
TINY = """name: tiny
duration: 4
fps: 10
world: {bounds: [0, 0, 8, 6]}
sinks:
  east: [7, 0, 8, 6]
sources:
  - {name: west, area: [0.5, 1, 1.5, 5], rate: 0, initial: 2, route: [east]}
robot: {path: [[1, 3], [7, 3]], speed: 0.5}
sensor:
  noise: clean
"""


@pytest.fixture()
def tiny(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY)
    return p


_DRAW = topdown.Painter.draw


class _Tracked:
    """Wraps a frame source: every image it hands out is watched (weakly); ``peak`` is the
    most images alive at once, counted each time a new one is drawn."""

    def __init__(self):
        self.refs: list[weakref.ref] = []
        self.peak = 0

    @property
    def drawn(self) -> int:
        return len(self.refs)

    def watch(self, img):
        self.refs.append(weakref.ref(img))
        self.peak = max(self.peak, sum(r() is not None for r in self.refs))
        return img


def _topdown_peak(monkeypatch, scenario, frames, out) -> _Tracked:
    tracked = _Tracked()
    monkeypatch.setattr(
        topdown.Painter, "draw", lambda self, *a, **k: tracked.watch(_DRAW(self, *a, **k))
    )
    topdown.render(frames, scenario, out, width=160)
    return tracked


def test_topdown_gif_frames_alive_do_not_grow_with_the_number_of_frames(
    tiny, tmp_path, monkeypatch
):
    scenario = load_scenario(tiny)
    frames = list(simulate(scenario, 0, 4.0))  # 41 frames
    short = _topdown_peak(monkeypatch, scenario, frames[:20], tmp_path / "short.gif")
    long = _topdown_peak(monkeypatch, scenario, frames, tmp_path / "long.gif")
    assert (short.drawn, long.drawn) == (20, 41)
    # The frames converted ahead (one per thread), the one handed to the writer, the first
    # frame (kept while it is the only one) and the one just drawn.
    bound = default_threads() + 3
    assert long.peak <= bound and long.peak == short.peak, (short.peak, long.peak)


def test_camera_gif_frames_alive_do_not_grow_with_the_number_of_frames(tiny, tmp_path, monkeypatch):
    from simcrowd.datasets.record import simulate_and_sense

    rec = simulate_and_sense(load_scenario(tiny), 0, 4.0).recording
    peaks = []
    for n in (12, 24):
        tracked = _Tracked()
        images = (
            tracked.watch(img)
            for img in camera.iter_camera_frames(rec, rec.frames[:n].tolist(), scale=0.1)
        )
        camera.save_frames(images, tmp_path / f"c{n}.gif", fps=5)
        assert tracked.drawn == n
        peaks.append(tracked.peak)
    assert peaks[1] == peaks[0] <= default_threads() + 3, peaks


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_render_shows_frames_written_on_a_terminal_and_not_with_no_progress(
    tiny, tmp_path, monkeypatch, capsys
):
    run = tmp_path / "run"
    assert main(["run", str(tiny), "--out", str(run), "--no-progress"]) == 0
    err = _Terminal()
    monkeypatch.setattr("sys.stderr", err)
    # 41 frames at 10 fps, drawn at 5 fps: 21 frames.
    assert main(["render", str(run), "--out", str(tmp_path / "a.gif")]) == 0
    assert "render tiny" in err.getvalue() and "21/21 [" in err.getvalue(), err.getvalue()
    quiet = _Terminal()
    monkeypatch.setattr("sys.stderr", quiet)
    assert main(["render", str(run), "--out", str(tmp_path / "b.gif"), "--no-progress"]) == 0
    assert quiet.getvalue() == ""
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
    # Not a terminal (a file, a pipe): no bar either.
    plain = io.StringIO()
    monkeypatch.setattr("sys.stderr", plain)
    assert main(["render", str(run), "--camera", "--out", str(tmp_path / "c.gif")]) == 0
    assert plain.getvalue() == ""
    monkeypatch.setattr("sys.stderr", err)
    assert main(["render", str(run), "--camera", "--out", str(tmp_path / "c.gif")]) == 0
    assert "render camera" in err.getvalue()


def test_threads_do_not_change_the_file_and_must_be_positive(tiny, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["run", str(tiny), "--out", str(run), "--no-progress"]) == 0
    assert main(["render", str(run), "--out", str(tmp_path / "one.gif"), "--threads", "1"]) == 0
    assert main(["render", str(run), "--out", str(tmp_path / "three.gif"), "--threads", "3"]) == 0
    assert (tmp_path / "one.gif").read_bytes() == (tmp_path / "three.gif").read_bytes()
    capsys.readouterr()
    assert main(["render", str(run), "--out", str(tmp_path / "zero.gif"), "--threads", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads: expected a positive integer, got 0" in err[0]
    assert not (tmp_path / "zero.gif").exists()
