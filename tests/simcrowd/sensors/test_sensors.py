"""Cameras, visibility, detector/tracker noise and the sensor pipeline."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from sensor_crowd import walking_crowd

from simcrowd.sensors import (
    ConfigError,
    OverheadCamera,
    PanoramaCamera,
    PinholeCamera,
    Projection,
    VisibilityConfig,
    noise_from_dict,
    preset,
    sense,
    sensor_config_from_dict,
    sensor_rng,
    visibility,
)
from simcrowd.sensors.noise import DetectorNoise, TrackerNoise, jitter_boxes, miss_probability, track_rows
from simcrowd.sensors.visibility import occlusion_tags
from simcrowd.state import FrameState, RobotPose

F = 3760 / (2 * math.pi)


def one(pos, r=0.25, h=1.7):
    return np.array([pos], float), np.array([r]), np.array([h])


# ----------------------------------------------------------------------------- cameras
def test_panorama_straight_ahead_hand_computed():
    cam = PanoramaCamera(mount_height=1.1)
    p = cam.project(*one((5.0, 0.0)), RobotPose(0, 0, 0))
    half = F * math.asin(0.25 / 5)
    np.testing.assert_allclose(p.boxes[0], [1880 - half, 240 - F * 0.6 / 5, 1880 + half, 240 + F * 1.1 / 5], rtol=1e-12)
    assert p.depth[0] == pytest.approx(5.0) and p.valid[0]


@pytest.mark.parametrize("pos,xc", [((0.0, 4.0), 940.0), ((0.0, -4.0), 2820.0), ((-4.0, 0.1), F * math.atan2(0.1, 4.0))])
def test_panorama_azimuth_left_is_smaller_x(pos, xc):
    p = PanoramaCamera().project(*one(pos), RobotPose(0, 0, 0))
    b = p.boxes[0]
    centre = (b[0] + b[2]) / 2
    assert centre == pytest.approx(xc, abs=1e-6) or centre - 3760 == pytest.approx(xc, abs=1e-6)
    assert 0 <= b[0] < 3760


def test_panorama_seam_box_keeps_x2_beyond_width():
    p = PanoramaCamera().project(*one((-4.0, 0.0)), RobotPose(0, 0, 0))
    x1, _, x2, _ = p.boxes[0]
    assert 3700 < x1 < 3760 and x2 > 3760  # continues at the left edge, as JRDB labels do
    assert (x1 + x2) / 2 == pytest.approx(3760.0)


def test_panorama_moves_and_turns_with_the_robot():
    cam = PanoramaCamera()
    a = cam.project(*one((5.0, 0.0)), RobotPose(0, 0, 0)).boxes
    b = cam.project(*one((3.0, 7.0)), RobotPose(3.0, 2.0, math.pi / 2)).boxes
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_panorama_without_robot_needs_a_pose():
    with pytest.raises(ValueError, match="no robot"):
        PanoramaCamera().project(*one((5.0, 0.0)), None)
    fixed = PanoramaCamera(mount="world", pose=RobotPose(5.0, 0.0, math.pi))
    b = fixed.project(*one((0.0, 0.0)), RobotPose(100, 100, 0)).boxes[0]
    assert (b[0] + b[2]) / 2 == pytest.approx(1880.0)


def test_pinhole_on_axis_hand_computed_and_behind_is_invalid():
    cam = PinholeCamera(width=1000, height=800, fx=500, fy=500, mount_height=1.0)
    p = cam.project(np.array([[4.0, 0.0], [-4.0, 0.0]]), np.array([0.25, 0.25]), np.array([1.8, 1.8]), RobotPose(0, 0, 0))
    np.testing.assert_allclose(p.boxes[0], [500 - 500 * 0.25 / 4, 400 - 500 * 0.8 / 4, 500 + 500 * 0.25 / 4, 400 + 500 * 1.0 / 4])
    assert p.valid.tolist() == [True, False]
    # A person to the left of the optical axis appears left of the centre.
    q = cam.project(*one((4.0, 1.0)), RobotPose(0, 0, 0)).boxes[0]
    assert (q[0] + q[2]) / 2 == pytest.approx(500 - 500 * 1.0 / 4, abs=1.0)


def test_pinhole_pitch_down_moves_people_up():
    flat = PinholeCamera(mount_height=1.5).project(*one((6.0, 0.0)), RobotPose(0, 0, 0)).boxes[0]
    tilted = PinholeCamera(mount_height=1.5, pitch=0.2).project(*one((6.0, 0.0)), RobotPose(0, 0, 0)).boxes[0]
    assert tilted[1] < flat[1] and tilted[3] < flat[3]


def test_overhead_homography_hand_computed_and_ucy_order():
    H = np.array([[10.0, 0, 100], [0, -10.0, 300], [0, 0, 1]])
    cam = OverheadCamera(H, width=720, height=576)
    p = cam.project(*one((2.0, 3.0), r=0.3))
    np.testing.assert_allclose(p.boxes[0], [117, 267, 123, 273], atol=1e-9)
    assert np.isnan(p.depth[0]) and not cam.occludes
    # UCY ships image -> world acting on [row, col, 1].
    Hiw = np.array([[0.0, 0.025, -1.0], [-0.025, 0.0, 12.0], [0.0, 0.0, 1.0]])
    ucy = OverheadCamera.from_image_to_world(Hiw, 720, 576, order="rowcol")
    row, col = 200.0, 300.0
    world = Hiw @ [row, col, 1.0]
    np.testing.assert_allclose(ucy.to_image(world[:2] / world[2]), [col, row], atol=1e-9)


# ----------------------------------------------------------------------------- visibility
def _proj(boxes, depth, rng_=None):
    b = np.asarray(boxes, float)
    d = np.asarray(depth, float)
    return Projection(boxes=b, depth=d, range=np.where(np.isnan(d), 0.0, d), valid=np.ones(len(b), bool))


def test_half_overlap_gives_half_visible_and_the_tag():
    cfg = VisibilityConfig(min_box_height=0)
    v = visibility(_proj([[0, 0, 10, 10], [5, 0, 15, 10]], [1.0, 2.0]), (100, 100), False, True, cfg)
    assert v.visible.tolist() == [1.0, 0.5]
    assert v.occlusion.tolist() == [0, 1]  # Fully_visible, Mostly_visible
    # Depth order matters, not list order.
    w = visibility(_proj([[0, 0, 10, 10], [5, 0, 15, 10]], [2.0, 1.0]), (100, 100), False, True, cfg)
    assert w.visible.tolist() == [0.5, 1.0]


def test_occlusion_wraps_around_the_seam():
    cfg = VisibilityConfig(min_box_height=0)
    v = visibility(_proj([[3750, 0, 3770, 10], [0, 0, 20, 10]], [1.0, 2.0]), (3760, 480), True, True, cfg)
    assert v.visible[1] == 0.5
    flat = visibility(_proj([[3750, 0, 3770, 10], [0, 0, 20, 10]], [1.0, 2.0]), (3760, 480), False, True, cfg)
    assert flat.visible[1] == 1.0


def test_behind_a_wider_nearer_person_is_fully_occluded():
    cam = PanoramaCamera()
    p = cam.project(np.array([[2.0, 0.0], [6.0, 0.0]]), np.array([0.3, 0.25]), np.array([1.8, 1.7]), RobotPose(0, 0, 0))
    v = visibility(p, cam.image_size, True, True, VisibilityConfig(min_in_image=0.1))
    assert v.keep.all()
    assert v.visible[1] == 0.0 and v.occlusion[1] == 3 and v.occlusion[0] == 0


def test_truncation_range_and_size_drop():
    cfg = VisibilityConfig(max_range=10, min_box_height=5, min_in_image=0.5)
    boxes = [[0, 60, 10, 120], [20, 80, 30, 150], [40, 0, 50, 100], [60, 0, 70, 3]]
    p = Projection(np.array(boxes, float), np.array([1, 1, 20, 1.0]), np.array([1, 1, 20, 1.0]), np.ones(4, bool))
    v = visibility(p, (100, 100), False, True, cfg)
    assert v.keep.tolist() == [True, False, False, False]  # 2/3 in, 2/7 in, too far, too small
    assert v.truncated[0] and v.in_image[0] == pytest.approx(40 / 60)
    assert v.boxes[0].tolist() == [0, 60, 10, 100]


def test_occlusion_tag_thresholds():
    cfg = VisibilityConfig()
    assert occlusion_tags(np.array([1.0, 0.9, 0.89, 0.5, 0.49, 0.1, 0.09, 0.0]), cfg).tolist() == [0, 0, 1, 1, 2, 2, 3, 3]


# ----------------------------------------------------------------------------- configuration
def test_presets_are_frozen_and_get_harsher():
    clean, mid, harsh = preset("clean"), preset("jrdb-like"), preset("harsh")
    with pytest.raises(dataclasses.FrozenInstanceError):
        mid.detector.miss_base = 0.5
    for f in ("center_sigma", "miss_base", "miss_occlusion", "fp_rate"):
        assert getattr(clean.detector, f) <= getattr(mid.detector, f) < getattr(harsh.detector, f)
    assert clean.tracker.switch_prob <= mid.tracker.switch_prob < harsh.tracker.switch_prob


def test_noise_overrides_and_errors_name_the_key():
    cfg = noise_from_dict({"preset": "harsh", "detector": {"miss_base": 0.0}, "tracker": {"max_gap": None}})
    assert cfg.detector.miss_base == 0.0 and cfg.detector.fp_rate == preset("harsh").detector.fp_rate
    assert cfg.tracker.max_gap is None and cfg.name == "harsh+custom"
    with pytest.raises(ConfigError, match=r"noise\.detector\.miss_bse: unknown key"):
        noise_from_dict({"detector": {"miss_bse": 0.1}})
    with pytest.raises(ConfigError, match=r"noise\.detector\.miss_base: expected a number in \[0, 1\], got 2"):
        noise_from_dict({"detector": {"miss_base": 2}})
    with pytest.raises(ConfigError, match=r"noise\.tracker\.birth_delay: expected an integer"):
        noise_from_dict({"tracker": {"birth_delay": 1.5}})
    with pytest.raises(ConfigError, match=r"noise\.preset: .*expected one of"):
        noise_from_dict({"preset": "nope"})


def test_sensor_config_from_dict_validates_camera_and_visibility():
    cfg = sensor_config_from_dict({"camera": {"type": "pinhole", "fx": 600, "pose": [1, 2, 0.5], "mount": "world"}, "noise": "harsh"})
    assert isinstance(cfg.camera, PinholeCamera) and cfg.camera.pose == RobotPose(1, 2, 0.5)
    assert cfg.noise.name == "harsh"
    assert sensor_config_from_dict({"noise": "harsh"}, noise="clean").noise.name == "clean"
    json.dumps(cfg.to_dict())  # the manifest records it
    with pytest.raises(ConfigError, match=r"sensor\.camera\.type: expected one of"):
        sensor_config_from_dict({"camera": {"type": "fisheye"}})
    with pytest.raises(ConfigError, match=r"sensor\.camera\.focal: unknown key"):
        sensor_config_from_dict({"camera": {"focal": 3}})
    with pytest.raises(ConfigError, match=r"sensor\.visibility\.max_range: expected > 0"):
        sensor_config_from_dict({"visibility": {"max_range": -1}})
    with pytest.raises(ConfigError, match=r"sensor\.lidar: unknown key"):
        sensor_config_from_dict({"lidar": {}})


# ----------------------------------------------------------------------------- detector and tracker
def test_jitter_is_proportional_to_box_size():
    det = DetectorNoise(center_sigma=0.05)
    rng = np.random.default_rng(1)
    for w in (10.0, 100.0):
        boxes = np.tile([0.0, 0.0, w, 2 * w], (4000, 1))
        noisy = jitter_boxes(boxes, det, rng)
        dx = (noisy[:, 0] + noisy[:, 2]) / 2 - w / 2
        assert np.std(dx) / w == pytest.approx(0.05, rel=0.08)
        np.testing.assert_allclose(noisy[:, 2] - noisy[:, 0], w)  # no scale noise asked


def test_miss_probability_rises_with_occlusion_and_distance():
    det = preset("jrdb-like").detector
    p_occ = miss_probability(np.array([1.0, 0.7, 0.3, 0.05]), np.ones(4), np.full(4, 5.0), det)
    assert np.all(np.diff(p_occ) > 0) and p_occ[-1] == 1.0  # below min_visible: always missed
    p_far = miss_probability(np.ones(3), np.ones(3), np.array([5.0, 15.0, 25.0]), det)
    assert np.all(np.diff(p_far) > 0)


def test_tracker_birth_delay_fragmentation_and_switches():
    rng = np.random.default_rng(0)
    box = np.array([0, 0, 10, 10.0])
    frames = np.array([0, 1, 2, 3, 7, 12])  # gap of 3 frames (kept), then of 4 (> max_gap)
    rep, ids = track_rows(frames, np.zeros(6, np.int64), np.tile(box, (6, 1)), TrackerNoise(birth_delay=2, max_gap=3), rng)
    assert rep.tolist() == [False, False, True, True, True, False]
    assert ids.tolist() == [1, 1, 1, 1, 1, 2]
    # Two people side by side (keys 0, 2) and one far away (4); switches certain for the pair.
    f = np.repeat(np.arange(3), 3)
    keys = np.tile([0, 2, 4], 3)
    boxes = np.tile([[0, 0, 10, 10.0], [1, 0, 11, 10.0], [50, 0, 60, 10.0]], (3, 1))
    rep, ids = track_rows(f, keys, boxes, TrackerNoise(switch_prob=1.0, switch_iou=0.3), rng)
    assert rep.all()
    assert ids.reshape(3, 3).tolist() == [[2, 1, 3], [1, 2, 3], [2, 1, 3]]  # swapped at every frame
    _, plain = track_rows(f, keys, boxes, TrackerNoise(), rng)
    assert plain.reshape(3, 3).tolist() == [[1, 2, 3]] * 3


# ----------------------------------------------------------------------------- pipeline
def test_clean_sensor_reports_true_boxes_of_visible_people():
    rec = sense(walking_crowd(31), sensor_config_from_dict({}), sensor_rng(0), "s")
    gt, d = rec.gt, rec.detections
    seen = gt.occlusion < 3
    assert len(d) == int(seen.sum()) and np.all(d.score == 1.0) and np.all(d.person_id >= 0)
    order = np.lexsort((d.person_id, d.frame))
    np.testing.assert_array_equal(d.boxes[order], gt.boxes[seen])
    np.testing.assert_array_equal(d.person_id[order], gt.person_id[seen])
    # One track per person, no switches.
    pairs = set(zip(d.track_id.tolist(), d.person_id.tolist()))
    assert len(pairs) == len(set(d.person_id.tolist())) == len(set(d.track_id.tolist()))
    assert rec.fps == 15.0 and rec.image_size == (3760, 480) and rec.wrap


def test_noise_is_reproducible_from_the_seed_and_harsher_loses_more():
    states = walking_crowd(61, seed=3)
    cfg = sensor_config_from_dict({"noise": "jrdb-like"})
    a, b, c = (sense(states, cfg, sensor_rng(s)) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.detections.boxes, b.detections.boxes)
    np.testing.assert_array_equal(a.detections.track_id, b.detections.track_id)
    assert not np.array_equal(a.detections.score, c.detections.score)
    harsh = sense(states, sensor_config_from_dict({"noise": "harsh"}), sensor_rng(5))
    real = lambda r: int((r.detections.person_id >= 0).sum())  # noqa: E731
    assert real(harsh) < real(a) < len(a.gt)
    fp = lambda r: float(np.mean(r.detections.person_id < 0))  # noqa: E731
    assert fp(harsh) > fp(a)
    # Scores track quality: false positives score lower than true detections on average.
    d = harsh.detections
    assert d.score[d.person_id < 0].mean() < d.score[d.person_id >= 0].mean()


def test_false_positives_without_people():
    ids = np.zeros(0, np.int64)
    z2, z1 = np.zeros((0, 2)), np.zeros(0)
    states = [FrameState(f, f / 15, ids, z2, z2, z1, z1, z1, ids, RobotPose(0, 0, 0)) for f in range(200)]
    cfg = sensor_config_from_dict({"noise": {"preset": "clean", "detector": {"fp_rate": 0.2, "fp_length": 5.0, "fp_score_max": 0.4}}})
    rec = sense(states, cfg, sensor_rng(0))
    d = rec.detections
    assert len(rec.gt) == 0 and len(d) > 50
    assert np.all(d.person_id == -1) and np.all(d.score <= 0.4)
    assert np.all(d.boxes[:, 3] <= 480) and np.all(d.boxes[:, 0] < 3760)


def test_camera_render_draws_group_colours_and_the_seam():
    from simcrowd.render import group_colour
    from simcrowd.sensors.render import render_camera_frames

    rec = sense(walking_crowd(16), sensor_config_from_dict({}), sensor_rng(0), "s")
    f = 15
    rows = np.flatnonzero(rec.gt.frame == f)
    tid = {int(t): 1 for t in rec.detections.track_id[rec.detections.frame == f]}
    [img] = render_camera_frames(rec, [f], predicted={f: tid}, scale=0.5)
    assert img.size == (1880, 240)
    px = np.asarray(img)
    colours = {tuple(c) for c in px.reshape(-1, 3).tolist()}
    grouped = [int(g) for g in rec.gt.group[rows] if g >= 0 and rec.gt.occlusion[rows][list(rec.gt.group[rows]).index(g)] < 2]
    assert grouped and all(group_colour(g) in colours for g in grouped)
    # A box across the seam is drawn on both edges of the panorama.
    one_id = np.array([7], np.int64)
    z = np.zeros((1, 2))
    st = FrameState(0, 0.0, one_id, np.array([[-4.0, 0.0]]), z, np.zeros(1), np.array([0.25]), np.array([1.7]), np.array([3]), RobotPose(0, 0, 0))
    seam_rec = sense([st], sensor_config_from_dict({}), sensor_rng(0))
    assert seam_rec.gt.boxes[0, 2] > 3760
    [img] = render_camera_frames(seam_rec, [0], scale=0.5, show_detections=False)
    px = np.asarray(img)
    c = np.array(group_colour(3))
    hit = np.all(px == c, axis=2).any(axis=0)  # columns with the group colour
    assert hit[:20].any() and hit[-20:].any() and not hit[100:-100].any()
