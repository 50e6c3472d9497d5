"""Drawings, with Pillow (imported lazily): the top-down view of a run (:mod:`.topdown`)
and the camera view of a recording, what a group detector gets to see (:mod:`.camera`);
animated GIFs are written one frame at a time (:mod:`.gif`)."""

from .camera import iter_camera_frames, render_camera_frames, save_frames
from .topdown import Painter, draw_frame, group_colour, render

__all__ = [
    "group_colour",
    "draw_frame",
    "Painter",
    "render",
    "iter_camera_frames",
    "render_camera_frames",
    "save_frames",
]
