"""``groupdet.lift``: the simulator's 360-degree panorama, read back on the ground plane,
gives the people's places around the camera (an independent check of the lift's geometry:
the projection is ``simcrowd.sensors.cameras``', the inverse ``groupdet.lift``'s)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from groupdet.lift import FOOTPRINT_M, ground_positions, height_ratios, lift_panorama
from groupdet.tracks import TrackWindow
from simcrowd.sensors.cameras import project_rows
from simcrowd.sensors.config import PanoramaCamera, RobotPose

CAM = PanoramaCamera(mount="world", pose=RobotPose(2.0, -1.0, 0.7))


def _window(positions, heights=None, T=1, fps=15.0, step=2, cam=CAM):
    """A window of still people seen by ``cam`` (at CAM's pose); positions ``float[n, 2]``
    world meters."""
    n = len(positions)
    heights = np.full(n, 1.7) if heights is None else np.asarray(heights, float)
    proj = project_rows(cam, positions, np.full(n, 0.25), heights, 2.0, -1.0, 0.7)
    boxes = proj.boxes.copy()
    boxes[:, 1] = np.maximum(boxes[:, 1], 0.0)  # the image's edges cut a near person's box
    boxes[:, 3] = np.minimum(boxes[:, 3], cam.height - 1.0)
    return TrackWindow(
        boxes=np.repeat(boxes[:, None], T, axis=1).astype(np.float32),
        present=np.ones((n, T), bool),
        person_ids=np.arange(n),
        frames=np.arange(T) * step,
        fps=fps,
        image_size=cam.image_size,
        wrap=True,
    )


def _camera_frame(positions):
    """World positions in the camera's frame (x forward, y to the left), meters."""
    d = np.asarray(positions, float) - [2.0, -1.0]
    c, s = math.cos(0.7), math.sin(0.7)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def test_people_are_found_where_they_stand_around_the_camera():
    rng = np.random.default_rng(3)
    pos = [2.0, -1.0] + rng.uniform(-9, 9, (40, 2))
    pos = pos[np.hypot(*(pos - [2.0, -1.0]).T) > 3.0]  # feet in the image
    got = ground_positions(_window(pos))[:, 0]
    np.testing.assert_allclose(got, _camera_frame(pos), atol=1e-3)


def test_a_stranger_behind_a_person_is_as_far_as_on_the_ground():
    """The image puts a person 2 m deeper at the same bearing inside the nearer one's box;
    on the ground they are 2 m apart, and a neighbour 1 m to the side at the same depth
    1 m."""
    ahead = np.array([math.cos(0.7), math.sin(0.7)])
    side = np.array([-ahead[1], ahead[0]])
    cam = np.array([2.0, -1.0])
    pos = np.stack([cam + 6 * ahead, cam + 8 * ahead, cam + 6 * ahead + side])
    w = _window(pos)
    b = w.boxes[:, 0]
    assert b[0, 0] < b[1, 0] < b[1, 2] < b[0, 2]  # in the image: box 1 is inside box 0
    g = ground_positions(w)[:, 0]
    assert abs(np.linalg.norm(g[1] - g[0]) - 2.0) < 0.01
    assert abs(np.linalg.norm(g[2] - g[0]) - 1.0) < 0.01


def test_a_near_person_whose_feet_are_below_the_image_is_ranged_from_the_box_width():
    far = [2.0, -1.0] + np.array([[5.0, 1.0], [-4.0, 3.0], [1.0, -6.0]])
    near = [2.0, -1.0] + np.array([[1.2, 0.4]])  # 1.26 m: the feet row is below the image
    pos = np.concatenate([far, near])
    w = _window(pos)
    assert w.boxes[3, 0, 3] == CAM.height - 1.0
    got = ground_positions(w)[3, 0]
    want = _camera_frame(near)[0]
    assert np.linalg.norm(got - want) < 0.05 * np.linalg.norm(want)
    # Read from the cut box's height it would be far off.
    h = float(w.boxes[3, 0, 3] - w.boxes[3, 0, 1])
    assert CAM.focal * 1.7 / h > 1.3 * np.linalg.norm(want)


def test_turning_the_panorama_turns_the_lifted_scene_and_keeps_its_distances():
    rng = np.random.default_rng(5)
    pos = [2.0, -1.0] + rng.uniform(3, 7, (6, 2)) * rng.choice([-1, 1], (6, 2))
    w = _window(pos)
    shift = 700.0
    boxes = w.boxes.copy()
    boxes[..., [0, 2]] += shift
    over = boxes[..., 0] >= CAM.width
    boxes[..., 0] -= np.where(over, CAM.width, 0)
    boxes[..., 2] -= np.where(over, CAM.width, 0)
    turned = replace(w, boxes=boxes)
    a, b = ground_positions(w)[:, 0], ground_positions(turned)[:, 0]
    da = np.linalg.norm(a[:, None] - a[None], axis=-1)
    db = np.linalg.norm(b[:, None] - b[None], axis=-1)
    np.testing.assert_allclose(da, db, atol=1e-3)
    angle = -shift / CAM.focal
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    np.testing.assert_allclose(b, a @ rot.T, atol=1e-3)


def test_the_lifted_window_is_a_metric_window_of_footprints_every_0_4_s():
    rng = np.random.default_rng(7)
    pos = [2.0, -1.0] + rng.uniform(3, 7, (5, 2))
    w = _window(pos, T=16, fps=15.0, step=2)  # 2 s at 7.5 frames/s, as the camera windows
    lifted = lift_panorama(w)
    assert lifted.units == "meters" and not lifted.wrap and lifted.image_size is None
    assert lifted.T == 15 and lifted.key_frame == w.key_frame
    # The key frame and the frames 0.4, 0.8, ... 2.0 s before it; nobody in the padding.
    assert lifted.frames[-6:].tolist() == w.frames[[0, 3, 6, 9, 12, 15]].tolist()
    assert not lifted.present[:, :9].any() and lifted.present[:, 9:].all()
    assert np.all(np.diff(lifted.frames) == 6)
    size = lifted.boxes[:, -1, 2:] - lifted.boxes[:, -1, :2]
    np.testing.assert_allclose(size, FOOTPRINT_M, atol=1e-5)
    centre = (lifted.boxes[:, -1, :2] + lifted.boxes[:, -1, 2:]) / 2
    np.testing.assert_allclose(centre, _camera_frame(pos), atol=1e-3)
    np.testing.assert_array_equal(lifted.person_ids, w.person_ids)


def test_box_jitter_is_smoothed_by_a_line_through_the_track():
    rng = np.random.default_rng(11)
    pos = [2.0, -1.0] + np.array([[7.0, 0.0]])
    w = _window(pos, T=16)
    noisy = w.boxes.copy()
    scale = np.exp(0.06 * rng.standard_normal((1, 16)))
    cy = (noisy[..., 1] + noisy[..., 3]) / 2
    h = (noisy[..., 3] - noisy[..., 1]) * scale
    noisy[..., 1], noisy[..., 3] = cy - h / 2, cy + h / 2
    jittered = replace(w, boxes=noisy)
    true = np.linalg.norm(_camera_frame(pos)[0])

    def spread(lifted):
        c = (lifted.boxes[0, -6:, :2] + lifted.boxes[0, -6:, 2:]) / 2
        return np.abs(np.linalg.norm(c, axis=1) - true).mean()

    own = spread(lift_panorama(jittered, range_fit="mean", range_seconds=0))
    mean = spread(lift_panorama(jittered, range_fit="mean", range_seconds=0.2))
    line = spread(lifted := lift_panorama(jittered))
    assert line < mean < own and lifted.T == 15
    # A person walking towards the camera: the line follows the range (within 1 %: log
    # range is not quite linear in time).
    walk = [2.0, -1.0] + np.outer(np.linspace(8.0, 6.0, 16), [math.cos(0.7), math.sin(0.7)])
    boxes = np.stack([_window(walk[[t]]).boxes[0, 0] for t in range(16)])[None]
    towards = replace(w, boxes=boxes)
    got = (lift_panorama(towards).boxes[0, -6:, :2] + lift_panorama(towards).boxes[0, -6:, 2:]) / 2
    want = _camera_frame(walk[[0, 3, 6, 9, 12, 15]])
    err = np.linalg.norm(got - want, axis=1) / np.linalg.norm(want, axis=1)
    assert err.max() < 0.01


def test_other_windows_are_not_lifted():
    w = _window([[6.0, 2.0], [7.0, 3.0]])
    flat = replace(w, wrap=False)
    assert lift_panorama(flat) is flat


def _heights_scene(cam):
    """Seven still people of 1.5-1.9 m (median 1.7) at 3.5-9 m around ``cam``'s pose."""
    rng = np.random.default_rng(21)
    angles = rng.uniform(-math.pi, math.pi, 7)
    ranges = np.array([3.5, 4.5, 5.5, 6.0, 7.0, 8.0, 9.0])
    pos = [2.0, -1.0] + ranges[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1)
    heights = np.array([1.5, 1.6, 1.7, 1.7, 1.7, 1.8, 1.9])
    return _window(pos, heights, T=3, cam=cam), pos, heights


def _key_centres(w):
    return (w.boxes[:, -1, :2] + w.boxes[:, -1, 2:]) / 2


def test_each_persons_height_is_read_from_the_feet_row():
    w, pos, heights = _heights_scene(CAM)
    np.testing.assert_allclose(
        1.7 * np.exp(height_ratios(w, fit_horizon=False)), heights, atol=2e-3
    )
    truth = _camera_frame(pos)
    err_cal = np.linalg.norm(_key_centres(lift_panorama(w)) - truth, axis=1)
    err_prior = np.linalg.norm(_key_centres(lift_panorama(w, height="prior")) - truth, axis=1)
    assert err_cal.max() < 0.03
    # Read as 1.7 m tall, the 1.5 m person is placed 13 % too far.
    assert err_prior[0] > 0.1 * np.linalg.norm(truth[0])


def test_the_fitted_horizon_does_not_depend_on_where_the_horizon_is():
    """``calibrated`` fits the horizon row to the window's boxes, so moving the horizon moves
    nothing; ``calibrated-mid`` (the default) assumes the middle row and is exact there, and
    off by the horizon's offset elsewhere."""

    def errors(cy):
        cam = PanoramaCamera(mount="world", pose=RobotPose(2.0, -1.0, 0.7), cy=cy)
        w, pos, _ = _heights_scene(cam)
        truth = _camera_frame(pos)
        return {
            mode: np.linalg.norm(_key_centres(lift_panorama(w, height=mode)) - truth, axis=1)
            for mode in ("calibrated", "calibrated-mid")
        }

    middle, off = errors(240.0), errors(200.0)
    np.testing.assert_allclose(middle["calibrated"], off["calibrated"], atol=1e-3)
    assert middle["calibrated-mid"].max() < 0.03 < off["calibrated-mid"].mean()


def test_a_jrdb_spec_read_on_the_ground_plane_is_the_lifting_detectors_input(tmp_path):
    """``jrdb:ROOT:ground`` (for training and selection on lifted panoramas) gives the
    windows a lifting detector reads, with the ground truth's key-frame boxes moved with
    them; detections are refused (their boxes are not the ground truth's)."""
    from groupdet.datasets.spec import load_samples
    from groupdet.errors import SpecError
    from groupdet.tracks import fill_gaps
    from simcrowd.cli import main

    out = tmp_path / "campus"
    argv = ["generate", "campus", "--seeds", "3", "--duration", "6", "--formats", "jrdb"]
    assert main(argv + ["--noise", "jrdb-like", "--out", str(out), "--no-progress"]) == 0
    pixels = load_samples(f"jrdb:{out}")
    lifted = load_samples(f"jrdb:{out}:ground")
    assert pixels and len(lifted) == len(pixels)
    for p, g in zip(pixels, lifted):
        want = lift_panorama(fill_gaps(p.window))
        assert g.window.units == "meters" and np.array_equal(
            g.window.boxes, want.boxes, equal_nan=True
        )
        np.testing.assert_array_equal(g.gt.person_ids, p.gt.person_ids)
        rows = [list(g.window.person_ids).index(i) for i in g.gt.person_ids]
        np.testing.assert_array_equal(g.gt.boxes, g.window.boxes[rows, -1])
        np.testing.assert_array_equal(g.gt.groups, p.gt.groups)
    with pytest.raises(SpecError, match="needs --boxes gt"):
        load_samples(f"jrdb:{out}:ground", box_source="detections")
