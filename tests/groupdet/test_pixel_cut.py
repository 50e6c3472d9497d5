"""``DetectorConfig.pixel_linkage_cut`` (recipe ``inference.pixel_linkage_cut``, model spec
``#pixel_linkage@CUT``): pixel windows are grouped by average linkage at their own cut,
metric windows at ``linkage_cut``; ``#linkage@CUT`` alone is every window's cut. A pixel
window shorter than ``pixel_window_frames`` is cut higher by ``pixel_cut_per_halving`` per
halving (``#pixel_halving@S``), its length counted in frames or, with
``pixel_window_seconds``, in seconds of history."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.augment import truncate
from groupdet.checkpoint import save_checkpoint
from groupdet.cli import main
from groupdet.clustering import average_linkage
from groupdet.detector import Detector, checkpoint_for, load_detector
from groupdet.errors import SpecError
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.synthetic import random_walk_windows
from groupdet.tracks import frame_seconds

TINY = DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8)


def _windows(units):
    rng = np.random.default_rng(4)
    return random_walk_windows(rng, 12, (4, 9), units=units)


def _grouped_at(det, windows, cut):
    aff = [a for a, _ in det.forward_windows(windows)]
    return [average_linkage(a, cut).tolist() for a in aff]


def test_pixel_windows_are_grouped_at_their_own_cut():
    torch.manual_seed(0)
    config = replace(TINY, linkage_cut=0.5, pixel_linkage_cut=0.2)
    det = Detector(GroupDetectorNet(config), k_mode="linkage")
    pix, met = _windows("pixels"), _windows("meters")
    got_pix = [p.labels.tolist() for p in det.predict_many(pix)]
    got_met = [p.labels.tolist() for p in det.predict_many(met)]
    assert got_pix == _grouped_at(det, pix, 0.2) and got_met == _grouped_at(det, met, 0.5)
    # The two cuts group these windows differently, so the test tells them apart.
    assert got_pix != _grouped_at(det, pix, 0.5)
    assert [det.predict(w).labels.tolist() for w in pix] == got_pix


def test_the_spec_sets_the_pixel_cut_and_linkage_alone_sets_every_cut(tmp_path):
    torch.manual_seed(0)
    net = GroupDetectorNet(replace(TINY, pixel_linkage_cut=0.3))
    path = save_checkpoint(tmp_path / "c.pt", net, k_mode="linkage")
    assert load_detector(str(path)).config.pixel_linkage_cut == 0.3
    assert load_detector(f"{path}#pixel_linkage@0.45").config.pixel_linkage_cut == 0.45
    both = load_detector(f"{path}#linkage@0.6").config
    assert (both.linkage_cut, both.pixel_linkage_cut) == (0.6, None)
    both = load_detector(f"{path}#linkage@0.6#pixel_linkage@0.4").config
    assert (both.linkage_cut, both.pixel_linkage_cut) == (0.6, 0.4)
    assert checkpoint_for(f"{path}#pixel_linkage@0.4").options.pixel_linkage_cut == 0.4
    for bad, message in [
        ("#pixel_linkage@1.5", "CUT a number in"),
        ("#pixel_linkage@x", "CUT a number in"),
        ("#pixel_linkage@0.4#pixel_linkage@0.3", "given twice"),
        ("#pixel_linkage@0.4#pixel_linkage@0.4", "given twice"),
    ]:
        with pytest.raises(SpecError, match=message):
            checkpoint_for(f"{path}{bad}")


def test_short_pixel_windows_are_grouped_at_a_higher_cut():
    torch.manual_seed(0)
    config = replace(TINY, pixel_linkage_cut=0.3, pixel_cut_per_halving=0.1, pixel_window_frames=8)
    det = Detector(GroupDetectorNet(config), k_mode="linkage")
    # 8 frames and more: the pixel cut; 4: one halving, 2: two; metric windows: linkage_cut.
    assert det.cut_for("pixels", 8) == det.cut_for("pixels", 20) == 0.3
    assert det.cut_for("pixels", 4) == pytest.approx(0.4)
    assert det.cut_for("pixels", 2) == pytest.approx(0.5)
    assert det.cut_for("meters", 2) == det.cut_for(None, None) == 0.5
    assert det.cut_for("pixels", None) == 0.3
    flat = Detector(GroupDetectorNet(replace(config, pixel_cut_per_halving=0.9)), k_mode="linkage")
    assert flat.cut_for("pixels", 1) == 0.95  # at most 0.95
    short = [truncate(w, 2) for w in _windows("pixels")]
    assert all(w.T == 2 for w in short)
    got = [p.labels.tolist() for p in det.predict_many(short)]
    assert got == _grouped_at(det, short, 0.5)
    assert got != _grouped_at(det, short, 0.3)  # the cuts tell these windows apart
    long = _windows("pixels")
    assert [p.labels.tolist() for p in det.predict_many(long)] == _grouped_at(det, long, 0.3)


def test_the_spec_sets_the_rise_and_linkage_alone_resets_it(tmp_path):
    torch.manual_seed(0)
    net = GroupDetectorNet(replace(TINY, pixel_linkage_cut=0.4, pixel_cut_per_halving=0.1))
    path = save_checkpoint(tmp_path / "c.pt", net, k_mode="linkage")
    assert load_detector(str(path)).config.pixel_cut_per_halving == 0.1
    assert load_detector(f"{path}#pixel_halving@0").config.pixel_cut_per_halving == 0.0
    assert load_detector(f"{path}#pixel_halving@0.2").config.pixel_linkage_cut == 0.4
    every = load_detector(f"{path}#linkage@0.5").config
    assert (every.pixel_linkage_cut, every.pixel_cut_per_halving) == (None, 0.0)
    both = load_detector(f"{path}#linkage@0.5#pixel_halving@0.05").config
    assert (both.pixel_linkage_cut, both.pixel_cut_per_halving) == (None, 0.05)
    for bad, message in [
        ("#pixel_halving@1.5", "S a number in"),
        ("#pixel_halving@-1", "S a number in"),
        ("#pixel_halving@0.1#pixel_halving@0.2", "given twice"),
        ("#pixel_halving@0.1#pixel_halving@0.1", "given twice"),
    ]:
        with pytest.raises(SpecError, match=message):
            checkpoint_for(f"{path}{bad}")


def test_with_seconds_a_window_of_another_frame_rate_is_as_long_as_its_history():
    torch.manual_seed(0)
    frames = replace(TINY, pixel_linkage_cut=0.3, pixel_cut_per_halving=0.1)
    seconds = replace(frames, pixel_window_seconds=2.0)  # 16 frames at 8 Hz
    by_frames = Detector(GroupDetectorNet(frames), k_mode="linkage")
    by_seconds = Detector(GroupDetectorNet(seconds), k_mode="linkage")
    # 8 frames 0.25 s apart span the network's 2 s: one halving short in frames, none in time.
    assert by_frames.cut_for("pixels", 8, 0.25) == pytest.approx(0.4)
    assert by_seconds.cut_for("pixels", 8, 0.25) == 0.3
    # At the network's own rate the two agree; without a step, T frames at 8 Hz.
    for T in (2, 4, 8, 12, 16):
        assert by_seconds.cut_for("pixels", T, 0.125) == pytest.approx(
            by_frames.cut_for("pixels", T)
        )
        assert by_seconds.cut_for("pixels", T, None) == pytest.approx(
            by_frames.cut_for("pixels", T)
        )
    assert by_seconds.cut_for("pixels", 2, 0.25) == pytest.approx(0.5)  # 0.5 s: two halvings
    # The step the detector reads off a window: frames over fps.
    w = _windows("pixels")[0]
    assert (
        frame_seconds(replace(w, fps=4.0)) == 0.25 and frame_seconds(replace(w, fps=None)) is None
    )
    slow = [replace(truncate(w, 8), fps=4.0) for w in _windows("pixels")]
    assert all(frame_seconds(w) == 0.25 for w in slow)
    got = [p.labels.tolist() for p in by_seconds.predict_many(slow)]
    assert got == _grouped_at(by_seconds, slow, 0.3)


def test_info_names_the_rise_in_seconds(tmp_path, capsys):
    torch.manual_seed(0)
    config = replace(TINY, pixel_cut_per_halving=0.1, pixel_window_seconds=2.0)
    path = save_checkpoint(tmp_path / "c.pt", GroupDetectorNet(config), k_mode="linkage")
    assert main(["info", "--model", str(path)]) == 0
    out = capsys.readouterr().out
    assert "+0.1 per halving of a pixel window below 2 s of history" in out
    shared = save_checkpoint(
        tmp_path / "s.pt",
        GroupDetectorNet(replace(TINY, pixel_distance_frames="shared")),
        k_mode="linkage",
    )
    assert main(["info", "--model", str(shared)]) == 0
    out = capsys.readouterr().out
    assert "D over the frames both are seen" in out and "per halving" not in out
