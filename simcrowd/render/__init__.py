"""Drawings, with Pillow (imported lazily): the top-down view of a run (:mod:`.topdown`)
and the camera view of a recording, what a group detector gets to see (:mod:`.camera`)."""

from .camera import render_camera_frames, save_frames
from .topdown import draw_frame, group_colour, render

__all__ = ["group_colour", "draw_frame", "render", "render_camera_frames", "save_frames"]
