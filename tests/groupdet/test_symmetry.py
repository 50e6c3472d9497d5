"""The ground-plane symmetry: exact maps of metric windows, an order-free mean, and a
detector (the shipped one included) whose groups do not change when a scene is turned by
90 degrees or mirrored."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.detector import Detector, checkpoint_for, load_detector, pretrained_path
from groupdet.errors import ConfigError, GroupdetError
from groupdet.metrics import GroupingScores
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.features import window_features
from groupdet.nn.synthetic import random_walk_windows
from groupdet.symmetry import (
    GROUND_MAPS,
    GROUND_ORDER,
    MOTION_MIRROR,
    canonical_image,
    canonical_maps,
    canonical_pair_maps,
    combine,
    compose_maps,
    ground_views,
    net_motion,
    transform_boxes,
    transform_points,
    view_features,
)

MAPS = [(t, m) for m in (False, True) for t in range(4) if (t, m) != (0, False)]


def _scene(seed=0, count=12, n=(3, 14), units="meters"):
    """A small synthetic metric scene: windows of people walking in groups of 1-4."""
    return random_walk_windows(np.random.default_rng(seed), count, n, units=units)


def _turned(windows, turns, mirror):
    return [replace(w, boxes=transform_boxes(w.boxes, turns, mirror)) for w in windows]


def _f1(detector, windows):
    scores = GroupingScores()
    for w, p in zip(windows, detector.predict_many(windows)):
        scores.add(p.labels, w.groups)
    return scores.summary(labelled_groups_only=True)["group_match"]["2/3"]["f1"]


def _predict_exactly_invariant(det, windows, labels=True):
    """``det``'s predictions of ``windows``, after asserting that every turned or mirrored
    copy of them gives the same affinities bit for bit (and the same labels)."""
    base = det.predict_many(windows)
    for turns, mirror in MAPS:
        for p, q in zip(base, det.predict_many(_turned(windows, turns, mirror))):
            assert q.affinity.tobytes() == p.affinity.tobytes()
            if labels:
                np.testing.assert_array_equal(q.labels, p.labels)
    return base


def test_transform_boxes_is_exact_and_a_group_action():
    rng = np.random.default_rng(0)
    c = rng.normal(0, 7, (50, 2)).astype(np.float32)
    half = rng.uniform(0.1, 0.5, (50, 2)).astype(np.float32)
    b = np.concatenate([c - half, c + half], axis=1)
    b[3] = np.nan
    for turns, mirror in MAPS:
        t = transform_boxes(b, turns, mirror)
        ok = ~np.isnan(t).any(axis=1)
        assert np.isnan(t[3]).all() and ok.sum() == 49
        assert (t[ok, 0] <= t[ok, 2]).all() and (t[ok, 1] <= t[ok, 3]).all()
        # sizes kept (swapped by an odd turn), no rounding anywhere
        w, h = b[ok, 2] - b[ok, 0], b[ok, 3] - b[ok, 1]
        tw, th = t[ok, 2] - t[ok, 0], t[ok, 3] - t[ok, 1]
        np.testing.assert_array_equal((tw, th), (h, w) if turns % 2 else (w, h))
    np.testing.assert_array_equal(transform_boxes(transform_boxes(b, 1, False), 3, False), b)
    np.testing.assert_array_equal(transform_boxes(transform_boxes(b, 0, True), 0, True), b)
    # a quarter turn is (x, y) -> (-y, x): the centre of a box moves as a point does
    t = transform_boxes(b[:1], 1, False)[0]
    np.testing.assert_array_equal(
        ((t[0] + t[2]) / 2, (t[1] + t[3]) / 2), (-(b[0, 1] + b[0, 3]) / 2, (b[0, 0] + b[0, 2]) / 2)
    )


def test_views_of_a_turned_window_are_the_views_of_the_window():
    w = _scene(count=1, n=9)[0]
    views = ground_views(w)
    assert len(views) == GROUND_ORDER and views[0] is w
    key = lambda v: v.boxes.tobytes()
    assert len({key(v) for v in views}) == GROUND_ORDER  # eight different images
    for turns, mirror in MAPS:
        turned = replace(w, boxes=transform_boxes(w.boxes, turns, mirror))
        assert sorted(map(key, ground_views(turned))) == sorted(map(key, views))
    pix = _scene(count=1, n=5, units="pixels")[0]
    assert ground_views(pix) == [pix]  # an image has an up and a down


def test_combine_does_not_depend_on_the_order_of_the_views():
    rng = np.random.default_rng(1)
    affs = [rng.random((6, 6)).astype(np.float32) for _ in range(8)]
    counts = list(rng.uniform(1, 5, 8))
    mean, count = combine(affs, counts)
    np.testing.assert_allclose(
        mean[~np.eye(6, dtype=bool)], np.mean(affs, axis=0)[~np.eye(6, dtype=bool)], atol=1e-6
    )
    assert np.diag(mean).tolist() == [1.0] * 6 and count == pytest.approx(np.mean(counts))
    for perm in (rng.permutation(8) for _ in range(5)):
        m2, c2 = combine([affs[i] for i in perm], [counts[i] for i in perm])
        assert m2.tobytes() == mean.tobytes() and c2 == count


@pytest.fixture(scope="module")
def net():
    torch.manual_seed(0)
    return GroupDetectorNet(DetectorConfig(dim=16, heads=2, layers=1, lstm_hidden=8))


@pytest.mark.parametrize("k_mode", ["components", "linkage", "count"])
def test_symmetric_detector_is_exactly_invariant(net, k_mode):
    windows = _scene()
    det = Detector(net, k_mode=k_mode, symmetry="ground")
    base = _predict_exactly_invariant(det, windows)
    # one window at a time (the unbatched path) gives the same as the batch
    for w, p in zip(windows[:3], base[:3]):
        assert det.predict(w).affinity.tobytes() == p.affinity.tobytes()


def test_a_network_reading_both_frames_is_exactly_invariant_too():
    """With ``pixel_frame="both"`` a metric window's nine input channels hold its coordinates
    twice; the ground symmetry maps both copies, so the reading stays exact."""
    torch.manual_seed(1)
    both = GroupDetectorNet(
        DetectorConfig(dim=16, heads=2, layers=1, lstm_hidden=8, pixel_frame="both")
    )
    windows = _scene(count=4)
    det = Detector(both, symmetry="ground")
    _predict_exactly_invariant(det, windows, labels=False)


def test_symmetric_affinity_is_the_mean_over_the_eight_images(net):
    w = _scene(count=1, n=7)[0]
    plain = Detector(net, symmetry="none")
    want = np.mean([plain.predict(v).affinity for v in ground_views(w)], axis=0)
    got = Detector(net, symmetry="ground").predict(w).affinity
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_pixel_windows_keep_their_single_view(net):
    windows = _scene(units="pixels")
    a = Detector(net, symmetry="none").predict_many(windows)
    for symmetry in ("ground", "canonical"):
        b = Detector(net, symmetry=symmetry).predict_many(windows)
        assert [p.affinity.tobytes() for p in a] == [q.affinity.tobytes() for q in b]


def test_view_features_are_the_features_of_the_views():
    """The images' node inputs come from the window's own, bit for bit (gaps included)."""
    for frame in ("image", "both"):
        _view_features_match(DetectorConfig(lstm_hidden=8, meter_scale=3.0, pixel_frame=frame))


def _view_features_match(config):
    for w in _scene(seed=2, count=6, n=(1, 12)):
        present = w.present.copy()
        present[::2, :3] = False  # gaps before the key frame
        boxes = w.boxes.copy()
        boxes[~present] = np.nan
        w = replace(w, boxes=boxes, present=present)
        x, _ = window_features(w, config)
        for v, got in zip(ground_views(w), view_features(x, GROUND_MAPS)):
            want, _ = window_features(v, config)
            assert got.dtype == np.float32 and got.tobytes() == want.tobytes()


def test_net_motion_moves_with_the_boxes_exactly():
    for w in _scene(seed=3, count=5):
        m = net_motion(w)
        for (turns, mirror), v in zip(GROUND_MAPS, ground_views(w)):
            assert net_motion(v).tobytes() == transform_points(m, turns, mirror).tobytes()


def test_canonical_picks_one_image_and_the_same_one_for_every_image():
    for w in _scene(seed=4, count=8):
        maps = canonical_maps(w)
        assert len(maps) == 1  # walking people: no tie
        # bit for bit where a box is present (an absent box is NaN of either sign)
        image = lambda b, t, m: np.nan_to_num(transform_boxes(b, t, m), nan=0.0).tobytes()
        ((t, m),) = maps
        chosen = image(w.boxes, t, m)
        for turns, mirror in MAPS:
            turned = replace(w, boxes=transform_boxes(w.boxes, turns, mirror))
            ((t2, m2),) = canonical_maps(turned)
            assert image(turned.boxes, t2, m2) == chosen
    pix = _scene(count=1, units="pixels")[0]
    assert canonical_maps(pix) == [(0, False)]


def test_canonical_image_is_the_same_for_every_image_and_points_between_x_and_the_diagonal():
    """What a network trained on canonical images sees: one image per scene, whichever of its
    eight images it came as, with its net motion at x >= y >= 0; pixel windows untouched."""
    for w in _scene(seed=5, count=8):
        c = canonical_image(w)
        x, y = net_motion(c)
        assert x >= y >= 0
        assert c.person_ids is w.person_ids and c.present is w.present
        for turns, mirror in MAPS:
            other = canonical_image(replace(w, boxes=transform_boxes(w.boxes, turns, mirror)))
            np.testing.assert_array_equal(other.boxes, c.boxes)
        assert canonical_image(c) is c  # already canonical: the window itself
    pix = _scene(count=1, units="pixels")[0]
    assert canonical_image(pix) is pix


def test_canonical_with_no_net_motion_averages_all_eight_like_ground(net):
    """A window whose net motion is zero ties all eight images: canonical is ground there."""
    w = _scene(seed=6, count=1, n=6)[0]
    boxes = w.boxes.copy()
    boxes[:] = boxes[:, -1:]  # everyone standing still at their key-frame box
    still = replace(w, boxes=boxes)
    assert canonical_maps(still) == list(GROUND_MAPS)
    a = Detector(net, symmetry="canonical").predict(still).affinity
    assert a.tobytes() == Detector(net, symmetry="ground").predict(still).affinity.tobytes()


@pytest.mark.parametrize("k_mode", ["linkage", "count"])
def test_canonical_detector_is_exactly_invariant_at_one_view(net, k_mode):
    windows = _scene(seed=7)
    det = Detector(net, k_mode=k_mode, symmetry="canonical")
    base = _predict_exactly_invariant(det, windows)
    plain = Detector(net, symmetry="none")
    for w, p in zip(windows[:4], base[:4]):
        # alone, a small window may take the network's reference path: float rounding
        np.testing.assert_allclose(det.predict(w).affinity, p.affinity, atol=1e-6)
        ((t, m),) = canonical_maps(w)  # the plain network on the canonical image
        view = replace(w, boxes=transform_boxes(w.boxes, t, m))
        np.testing.assert_allclose(plain.predict(view).affinity, p.affinity, atol=1e-6)


def test_compose_maps_is_doing_one_map_then_the_other():
    p = np.random.default_rng(0).normal(size=(6, 2))
    for a in GROUND_MAPS:
        for b in GROUND_MAPS:
            once = transform_points(p, *compose_maps(a, b))
            assert once.tobytes() == transform_points(transform_points(p, *a), *b).tobytes()
    # the motion mirror keeps x and negates y
    np.testing.assert_array_equal(transform_points(p, *MOTION_MIRROR), p * [1, -1])


def test_canonical_pair_is_the_canonical_image_and_its_mirror_across_the_motion():
    for w in _scene(seed=8, count=6):
        ((t, m),) = canonical_maps(w)
        pair = canonical_pair_maps(w)
        assert pair == [(t, m), compose_maps((t, m), MOTION_MIRROR)]
        x, y = net_motion(replace(w, boxes=transform_boxes(w.boxes, *pair[1])))
        assert x >= -y >= 0  # the same motion along x, mirrored in y
    still = _scene(seed=6, count=1, n=6)[0]
    still = replace(still, boxes=np.repeat(still.boxes[:, -1:], still.T, axis=1))
    assert sorted(canonical_pair_maps(still)) == sorted(GROUND_MAPS)  # ties: all eight, once
    assert canonical_pair_maps(_scene(count=1, units="pixels")[0]) == [(0, False)]


@pytest.mark.parametrize("k_mode", ["linkage", "count"])
def test_canonical_pair_detector_is_exactly_invariant_at_two_views(net, k_mode):
    windows = _scene(seed=9)
    det = Detector(net, k_mode=k_mode, symmetry="canonical2")
    base = _predict_exactly_invariant(det, windows)
    plain = Detector(net, symmetry="none")
    for w, p in zip(windows[:4], base[:4]):
        # the mean of the plain network on the two images
        views = [replace(w, boxes=transform_boxes(w.boxes, *g)) for g in canonical_pair_maps(w)]
        mean = np.mean([plain.predict(v).affinity for v in views], axis=0)
        np.fill_diagonal(mean, 1.0)
        np.testing.assert_allclose(mean, p.affinity, atol=1e-6)


@pytest.mark.skipif(not pretrained_path().is_file(), reason="shipped checkpoint not built yet")
def test_shipped_model_reads_metric_scenes_symmetrically():
    """The symmetry's promise: turning a scene by 90 degrees or mirroring it changes the shipped
    model's F1 by less than .002 (here: not at all). Without the symmetry it does change."""
    windows = _scene(seed=5, count=30, n=(4, 16))
    shipped = load_detector("pretrained")
    assert shipped.symmetry == "canonical2" and len(shipped.nets) == 3
    for spec in ("pretrained", "pretrained#symmetry=ground"):
        det = load_detector(spec)
        f1 = _f1(det, windows)
        for turns, mirror in MAPS:
            assert abs(_f1(det, _turned(windows, turns, mirror)) - f1) < 0.002
    plain = load_detector("pretrained#symmetry=none")
    moved = max(
        max(
            np.abs(p.affinity - q.affinity).max()
            for p, q in zip(plain.predict_many(windows), plain.predict_many(_turned(windows, t, m)))
        )
        for t, m in MAPS
    )
    assert moved > 0.01  # the weights alone are not invariant: the symmetry is what makes it so
    canonical = load_detector("pretrained#symmetry=canonical")
    f1 = _f1(canonical, windows)
    for turns, mirror in MAPS:
        assert abs(_f1(canonical, _turned(windows, turns, mirror)) - f1) < 0.002


def test_checkpoint_keeps_the_symmetry_and_old_files_read_as_none(net, tmp_path):
    path = save_checkpoint(tmp_path / "a.pt", net, k_mode="linkage", symmetry="ground")
    ckpt = load_checkpoint(path)
    assert ckpt.symmetry == "ground" and ckpt.k_mode == "linkage"
    assert Detector.from_checkpoint(ckpt).symmetry == "ground"
    assert Detector.from_checkpoint(ckpt, symmetry="none").symmetry == "none"
    assert load_detector(f"{path}#symmetry=none").symmetry == "none"
    payload = torch.load(path, weights_only=True)
    del payload["inference"]["symmetry"]  # a checkpoint written before the option existed
    torch.save(payload, tmp_path / "old.pt")
    assert load_checkpoint(tmp_path / "old.pt").symmetry == "none"
    payload["inference"]["symmetry"] = "d8"
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(GroupdetError, match=r"bad\.pt: inference\.symmetry.*'none', 'ground'"):
        load_checkpoint(tmp_path / "bad.pt")
    with pytest.raises(ConfigError, match="symmetry"):
        save_checkpoint(tmp_path / "c.pt", net, symmetry="yes")
    with pytest.raises(ConfigError, match="symmetry"):
        Detector(net, symmetry="d4")


def test_model_spec_options():
    spec = checkpoint_for("x.pt#linkage#symmetry=ground")
    assert (spec.name, spec.options.k_mode, spec.options.symmetry) == (
        "detector:x.pt",
        "linkage",
        "ground",
    )
    assert checkpoint_for("x.pt#symmetry=canonical").options.symmetry == "canonical"
    assert (
        checkpoint_for("x.pt").options.symmetry is None
        and checkpoint_for("x.pt#symmetry=none").options.k_mode is None
    )
    for bad, match in (
        ("x.pt#symmetry=d4", "'none', 'ground', 'canonical'"),
        ("x.pt#k=count", "expected a k mode"),
        ("x.pt#count#linkage", "given twice"),
        ("x.pt#symmetry=none#symmetry=ground", "given twice"),
    ):
        with pytest.raises(GroupdetError, match=match):
            checkpoint_for(bad)
