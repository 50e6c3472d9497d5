"""Cameras: the panorama, pinhole and overhead projections (hand-computed boxes)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simcrowd.crowd.state import RobotPose
from simcrowd.sensors.cameras import project, to_image
from simcrowd.sensors.config import OverheadCamera, PanoramaCamera, PinholeCamera

F = 3760 / (2 * math.pi)


def one(pos, r=0.25, h=1.7):
    return np.array([pos], float), np.array([r]), np.array([h])


def test_panorama_straight_ahead_hand_computed():
    cam = PanoramaCamera(mount_height=1.1)
    p = project(cam, *one((5.0, 0.0)), RobotPose(0, 0, 0))
    half = F * math.asin(0.25 / 5)
    np.testing.assert_allclose(
        p.boxes[0], [1880 - half, 240 - F * 0.6 / 5, 1880 + half, 240 + F * 1.1 / 5], rtol=1e-12
    )
    assert p.depth[0] == pytest.approx(5.0) and p.valid[0]


@pytest.mark.parametrize(
    "pos,xc", [((0.0, 4.0), 940.0), ((0.0, -4.0), 2820.0), ((-4.0, 0.1), F * math.atan2(0.1, 4.0))]
)
def test_panorama_azimuth_left_is_smaller_x(pos, xc):
    p = project(PanoramaCamera(), *one(pos), RobotPose(0, 0, 0))
    b = p.boxes[0]
    centre = (b[0] + b[2]) / 2
    assert centre == pytest.approx(xc, abs=1e-6) or centre - 3760 == pytest.approx(xc, abs=1e-6)
    assert 0 <= b[0] < 3760


def test_panorama_seam_box_keeps_x2_beyond_width():
    p = project(PanoramaCamera(), *one((-4.0, 0.0)), RobotPose(0, 0, 0))
    x1, _, x2, _ = p.boxes[0]
    assert 3700 < x1 < 3760 and x2 > 3760  # continues at the left edge, as JRDB labels do
    assert (x1 + x2) / 2 == pytest.approx(3760.0)


def test_panorama_moves_and_turns_with_the_robot():
    cam = PanoramaCamera()
    a = project(cam, *one((5.0, 0.0)), RobotPose(0, 0, 0)).boxes
    b = project(cam, *one((3.0, 7.0)), RobotPose(3.0, 2.0, math.pi / 2)).boxes
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_panorama_without_robot_needs_a_pose():
    with pytest.raises(ValueError, match="no robot"):
        project(PanoramaCamera(), *one((5.0, 0.0)), None)
    fixed = PanoramaCamera(mount="world", pose=RobotPose(5.0, 0.0, math.pi))
    b = project(fixed, *one((0.0, 0.0)), RobotPose(100, 100, 0)).boxes[0]
    assert (b[0] + b[2]) / 2 == pytest.approx(1880.0)


def test_pinhole_on_axis_hand_computed_and_behind_is_invalid():
    cam = PinholeCamera(width=1000, height=800, fx=500, fy=500, mount_height=1.0)
    p = project(
        cam,
        np.array([[4.0, 0.0], [-4.0, 0.0]]),
        np.array([0.25, 0.25]),
        np.array([1.8, 1.8]),
        RobotPose(0, 0, 0),
    )
    np.testing.assert_allclose(
        p.boxes[0],
        [500 - 500 * 0.25 / 4, 400 - 500 * 0.8 / 4, 500 + 500 * 0.25 / 4, 400 + 500 * 1.0 / 4],
    )
    assert p.valid.tolist() == [True, False]
    # A person to the left of the optical axis appears left of the centre.
    q = project(cam, *one((4.0, 1.0)), RobotPose(0, 0, 0)).boxes[0]
    assert (q[0] + q[2]) / 2 == pytest.approx(500 - 500 * 1.0 / 4, abs=1.0)


def test_pinhole_pitch_down_moves_people_up():
    flat = project(PinholeCamera(mount_height=1.5), *one((6.0, 0.0)), RobotPose(0, 0, 0)).boxes[0]
    tilted = project(
        PinholeCamera(mount_height=1.5, pitch=0.2), *one((6.0, 0.0)), RobotPose(0, 0, 0)
    ).boxes[0]
    assert tilted[1] < flat[1] and tilted[3] < flat[3]


def test_overhead_homography_hand_computed_and_ucy_order():
    H = np.array([[10.0, 0, 100], [0, -10.0, 300], [0, 0, 1]])
    cam = OverheadCamera(H, width=720, height=576)
    p = project(cam, *one((2.0, 3.0), r=0.3))
    np.testing.assert_allclose(p.boxes[0], [117, 267, 123, 273], atol=1e-9)
    assert np.isnan(p.depth[0]) and not cam.occludes
    # UCY ships image -> world acting on [row, col, 1].
    Hiw = np.array([[0.0, 0.025, -1.0], [-0.025, 0.0, 12.0], [0.0, 0.0, 1.0]])
    ucy = OverheadCamera.from_image_to_world(Hiw, 720, 576, order="rowcol")
    row, col = 200.0, 300.0
    world = Hiw @ [row, col, 1.0]
    np.testing.assert_allclose(to_image(ucy, world[:2] / world[2]), [col, row], atol=1e-9)
