"""Visibility: range, truncation, occlusion (the seam included) and the JRDB tags."""

from __future__ import annotations

import numpy as np
import pytest

from simcrowd.crowd.state import RobotPose
from simcrowd.sensors.cameras import Projection, project
from simcrowd.sensors.config import PanoramaCamera, VisibilityConfig
from simcrowd.sensors.visibility import occlusion_tags, visibility


def _proj(boxes, depth, rng_=None):
    b = np.asarray(boxes, float)
    d = np.asarray(depth, float)
    return Projection(
        boxes=b, depth=d, range=np.where(np.isnan(d), 0.0, d), valid=np.ones(len(b), bool)
    )


def test_half_overlap_gives_half_visible_and_the_tag():
    cfg = VisibilityConfig(min_box_height=0)
    v = visibility(
        _proj([[0, 0, 10, 10], [5, 0, 15, 10]], [1.0, 2.0]), (100, 100), False, True, cfg
    )
    assert v.visible.tolist() == [1.0, 0.5]
    assert v.occlusion.tolist() == [0, 1]  # Fully_visible, Mostly_visible
    # Depth order matters, not list order.
    w = visibility(
        _proj([[0, 0, 10, 10], [5, 0, 15, 10]], [2.0, 1.0]), (100, 100), False, True, cfg
    )
    assert w.visible.tolist() == [0.5, 1.0]


def test_occlusion_wraps_around_the_seam():
    cfg = VisibilityConfig(min_box_height=0)
    v = visibility(
        _proj([[3750, 0, 3770, 10], [0, 0, 20, 10]], [1.0, 2.0]), (3760, 480), True, True, cfg
    )
    assert v.visible[1] == 0.5
    flat = visibility(
        _proj([[3750, 0, 3770, 10], [0, 0, 20, 10]], [1.0, 2.0]), (3760, 480), False, True, cfg
    )
    assert flat.visible[1] == 1.0


def test_behind_a_wider_nearer_person_is_fully_occluded():
    cam = PanoramaCamera()
    p = project(
        cam,
        np.array([[2.0, 0.0], [6.0, 0.0]]),
        np.array([0.3, 0.25]),
        np.array([1.8, 1.7]),
        RobotPose(0, 0, 0),
    )
    v = visibility(p, cam.image_size, True, True, VisibilityConfig(min_in_image=0.1))
    assert v.keep.all()
    assert v.visible[1] == 0.0 and v.occlusion[1] == 3 and v.occlusion[0] == 0


def test_truncation_range_and_size_drop():
    cfg = VisibilityConfig(max_range=10, min_box_height=5, min_in_image=0.5)
    boxes = [[0, 60, 10, 120], [20, 80, 30, 150], [40, 0, 50, 100], [60, 0, 70, 3]]
    p = Projection(
        np.array(boxes, float),
        np.array([1, 1, 20, 1.0]),
        np.array([1, 1, 20, 1.0]),
        np.ones(4, bool),
    )
    v = visibility(p, (100, 100), False, True, cfg)
    assert v.keep.tolist() == [True, False, False, False]  # 2/3 in, 2/7 in, too far, too small
    assert v.truncated[0] and v.in_image[0] == pytest.approx(40 / 60)
    assert v.boxes[0].tolist() == [0, 60, 10, 100]


def test_occlusion_tag_thresholds():
    cfg = VisibilityConfig()
    assert occlusion_tags(np.array([1.0, 0.9, 0.89, 0.5, 0.49, 0.1, 0.09, 0.0]), cfg).tolist() == [
        0,
        0,
        1,
        1,
        2,
        2,
        3,
        3,
    ]
