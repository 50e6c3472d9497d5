"""The camera view: group colours and boxes across the panorama seam."""

from __future__ import annotations

import numpy as np
from sensor_crowd import walking_crowd

from simcrowd.crowd.state import FrameState, RobotPose
from simcrowd.render.camera import render_camera_frames
from simcrowd.render.topdown import group_colour
from simcrowd.sensors import sense, sensor_config_from_dict, sensor_rng


def test_camera_render_draws_group_colours_and_the_seam():
    rec = sense(walking_crowd(16), sensor_config_from_dict({}), sensor_rng(0), "s")
    f = 15
    rows = np.flatnonzero(rec.gt.frame == f)
    tid = {int(t): 1 for t in rec.detections.track_id[rec.detections.frame == f]}
    [img] = render_camera_frames(rec, [f], predicted={f: tid}, scale=0.5)
    assert img.size == (1880, 240)
    px = np.asarray(img)
    colours = {tuple(c) for c in px.reshape(-1, 3).tolist()}
    grouped = [
        int(g)
        for g in rec.gt.group[rows]
        if g >= 0 and rec.gt.occlusion[rows][list(rec.gt.group[rows]).index(g)] < 2
    ]
    assert grouped and all(group_colour(g) in colours for g in grouped)
    # A box across the seam is drawn on both edges of the panorama.
    one_id = np.array([7], np.int64)
    z = np.zeros((1, 2))
    st = FrameState(
        0,
        0.0,
        one_id,
        np.array([[-4.0, 0.0]]),
        z,
        np.zeros(1),
        np.array([0.25]),
        np.array([1.7]),
        np.array([3]),
        RobotPose(0, 0, 0),
    )
    seam_rec = sense([st], sensor_config_from_dict({}), sensor_rng(0))
    assert seam_rec.gt.boxes[0, 2] > 3760
    [img] = render_camera_frames(seam_rec, [0], scale=0.5, show_detections=False)
    px = np.asarray(img)
    c = np.array(group_colour(3))
    hit = np.all(px == c, axis=2).any(axis=0)  # columns with the group colour
    assert hit[:20].any() and hit[-20:].any() and not hit[100:-100].any()
