"""``DetectorConfig.panorama_lift`` (recipe ``inference.panorama_lift``, model spec
``#lift=none|ground``): with ``ground`` the detector reads a 360-degree panorama window as
its lift to the ground plane (``groupdet.lift``), a metric window, grouped at the metric
cut; other windows as before; training's selection reads panoramas as pixels."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.checkpoint import save_checkpoint
from groupdet.detector import Detector, load_detector
from groupdet.errors import SpecError
from groupdet.lift import lift_panorama
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.synthetic import random_walk_windows
from groupdet.tracks import fill_gaps
from groupdet.train import validate

TINY = DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8)


def _panoramas(seed=4):
    rng = np.random.default_rng(seed)
    return [
        replace(w, wrap=True, fps=15.0)
        for w in random_walk_windows(rng, 10, (3, 8), units="pixels")
    ]


def _same(a, b):
    return all(
        np.array_equal(x.labels, y.labels) and np.array_equal(x.affinity, y.affinity)
        for x, y in zip(a, b)
    )


def test_a_lifting_detector_reads_panoramas_as_their_ground_plane_lift():
    torch.manual_seed(0)
    config = replace(TINY, fill_gaps=float("inf"), pixel_linkage_cut=0.2)
    net = GroupDetectorNet(replace(config, panorama_lift="ground"))
    plain = GroupDetectorNet(config)
    plain.load_state_dict(net.state_dict())
    lifting, reading = Detector(net, k_mode="linkage"), Detector(plain, k_mode="linkage")
    pano = _panoramas()
    lifted = [lift_panorama(fill_gaps(w)) for w in pano]
    assert all(w.units == "meters" for w in lifted)
    assert _same(lifting.predict_many(pano), reading.predict_many(lifted))
    # The lifted windows are grouped at the metric cut, not at the pixel windows' 0.2.
    assert not _same(lifting.predict_many(pano), reading.predict_many(pano))
    # Windows that are not panoramas are read as before.
    flat = [replace(w, wrap=False) for w in pano]
    assert _same(lifting.predict_many(flat), reading.predict_many(flat))
    one_by_one = [lifting.predict(w).labels.tolist() for w in pano]
    assert one_by_one == [p.labels.tolist() for p in lifting.predict_many(pano)]


def test_the_spec_sets_the_lift(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "c.pt", GroupDetectorNet(TINY), k_mode="linkage")
    assert load_detector(str(path)).config.panorama_lift == "none"
    assert load_detector(f"{path}#lift=ground").config.panorama_lift == "ground"
    for bad, message in [
        ("#lift=up", "lift"),
        ("#lift=ground#lift=none", "given twice"),
    ]:
        with pytest.raises(SpecError, match=message):
            load_detector(f"{path}{bad}")


def test_selection_in_training_reads_panoramas_as_pixels():
    torch.manual_seed(0)
    net = GroupDetectorNet(replace(TINY, panorama_lift="ground"))
    plain = GroupDetectorNet(TINY)
    plain.load_state_dict(net.state_dict())
    pano = _panoramas(6)
    assert validate(net, pano) == validate(plain, pano)
