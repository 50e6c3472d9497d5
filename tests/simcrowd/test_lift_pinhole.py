"""Pinhole windows read on the ground plane: the simulator's level pinhole camera, read back
by ``groupdet.lift`` with the window's intrinsics, gives the people's places in front of the
camera (the projection is ``simcrowd.sensors.cameras``', the inverse ``groupdet.lift``'s),
and only windows that carry intrinsics are lifted."""

import math
from dataclasses import replace

import numpy as np
import pytest

from groupdet.detector import load_detector
from groupdet.errors import SpecError
from groupdet.lift import ground_positions, lift_panorama
from groupdet.tracks import TrackWindow, WindowError
from simcrowd.datasets.stream_spec import parse_sim_options
from simcrowd.sensors.cameras import project_rows
from simcrowd.sensors.config import PanoramaCamera, PinholeCamera, RobotPose
from simcrowd.sensors.windows import camera_intrinsics

CAM = PinholeCamera(
    mount="world", pose=RobotPose(2.0, -1.0, 0.7), fx=900.0, fy=880.0, cx=600.0, cy=330.0
)


def _window(positions, heights=None, cam=CAM, T=1):
    n = len(positions)
    heights = np.full(n, 1.7) if heights is None else np.asarray(heights, float)
    proj = project_rows(cam, positions, np.full(n, 0.25), heights, 2.0, -1.0, 0.7)
    return TrackWindow(
        boxes=np.repeat(proj.boxes[:, None], T, axis=1).astype(np.float32),
        present=np.ones((n, T), bool),
        person_ids=np.arange(n),
        frames=np.arange(T) * 2,
        fps=15.0,
        image_size=cam.image_size,
        intrinsics=camera_intrinsics(cam),
    )


def _in_view(rng, n):
    """World positions 3-12 m in front of CAM, within its 70-degree view."""
    out = []
    while len(out) < n:
        depth, lateral = rng.uniform(3.0, 12.0), rng.uniform(-1, 1)
        lateral *= depth * 0.6  # |bearing| below about 31 degrees
        c, s = math.cos(0.7), math.sin(0.7)
        out.append([2.0 + c * depth - s * lateral, -1.0 + s * depth + c * lateral])
    return np.array(out)


def _camera_frame(positions):
    d = np.asarray(positions, float) - [2.0, -1.0]
    c, s = math.cos(0.7), math.sin(0.7)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def test_people_are_found_where_they_stand_in_front_of_the_camera():
    pos = _in_view(np.random.default_rng(3), 30)
    w = _window(pos, T=16)  # seen in 16 frames: each person's height read from the feet row
    assert w.intrinsics == (900.0, 880.0, 600.0, 330.0)
    # The simulated box bounds a 0.25 m-radius body, whose nearest edge sets its height: off
    # the optical axis it reads up to r sin(bearing) (0.13 m here) nearer than its centre.
    np.testing.assert_allclose(ground_positions(w)[:, 0], _camera_frame(pos), atol=0.15)
    lifted = lift_panorama(w, pinhole=True)
    assert lifted.units == "meters" and lifted.intrinsics is None and lifted.image_size is None
    centres = (lifted.boxes[:, -1, :2] + lifted.boxes[:, -1, 2:]) / 2
    np.testing.assert_allclose(centres, _camera_frame(pos), atol=0.15)


def test_a_tall_person_is_read_at_their_depth_from_the_feet_row():
    pos = _in_view(np.random.default_rng(4), 12)
    heights = np.full(12, 1.7)
    heights[0] = 1.95
    window = _window(pos, heights, T=16)  # seen in 16 frames: the calibration trusts them
    depth = _camera_frame(pos)[0, 0]
    # read as 1.7 m tall the tall person would be 13 % too near; the feet row corrects it
    prior = ground_positions(window, height="prior")[0, 0, 0]
    assert abs(prior - depth) > 0.1 * depth
    assert abs(ground_positions(window)[0, 0, 0] - depth) < 0.03 * depth


def test_only_windows_with_intrinsics_and_the_flag_are_lifted():
    pos = _in_view(np.random.default_rng(5), 6)
    w = _window(pos)
    assert lift_panorama(w) is w  # the panorama lift alone leaves pinhole windows alone
    bare = replace(w, intrinsics=None)
    assert lift_panorama(bare, pinhole=True) is bare
    det = load_detector("pretrained")  # shipped with pinhole_lift: ground (log E79)
    assert [v.units for v in det.read_as([w, bare])] == ["meters", "pixels"]
    assert [v.units for v in load_detector("pretrained#pinhole_lift=none").read_as([w])] == [
        "pixels"
    ]


def test_the_cameras_that_give_intrinsics():
    assert camera_intrinsics(PinholeCamera()) == (900.0, 900.0, 640.0, 360.0)
    assert camera_intrinsics(PinholeCamera(pitch=0.1)) is None  # a tilted camera's boxes differ
    assert camera_intrinsics(PanoramaCamera()) is None


@pytest.mark.parametrize(
    "bad, message",
    [
        ((900.0, 900.0, 640.0), "intrinsics: expected"),
        ((0.0, 900.0, 640.0, 360.0), "intrinsics: expected"),
        ((900.0, float("nan"), 640.0, 360.0), "intrinsics: expected"),
    ],
)
def test_bad_intrinsics_are_refused(bad, message):
    w = _window(_in_view(np.random.default_rng(6), 2))
    with pytest.raises(WindowError, match=message):
        replace(w, intrinsics=bad)
    with pytest.raises(WindowError, match="does not wrap"):
        replace(w, wrap=True)


def test_the_stream_option_puts_a_pinhole_camera_in_the_panoramas_place():
    from groupdet.datasets.spec import load_samples

    assert parse_sim_options("s", "families?camera=pinhole").camera == "pinhole"
    assert (
        parse_sim_options("s", "families").data_key()
        == parse_sim_options("s", "families?camera=scenario").data_key()
    )
    with pytest.raises(SpecError, match="camera: expected one of scenario, pinhole"):
        parse_sim_options("s", "families?camera=fisheye")
    spec = "sim:families?view=camera&camera=pinhole&windows=6&noise=clean"
    windows = [s.window for s in load_samples(spec)]
    assert windows and all(
        w.intrinsics == (900.0, 900.0, 640.0, 360.0) and w.image_size == (1280.0, 720.0)
        for w in windows
    )
    panoramas = [s.window for s in load_samples(spec.replace("&camera=pinhole", ""))]
    assert all(w.wrap and w.intrinsics is None for w in panoramas)
