"""ETH/UCY ("BIWI format") scene folders: trajectories with social-group labels.

A scene folder holds (see ``groupdet/data/ucy/README.md``):

- ``obsmat.txt``: 8 whitespace-separated columns per row,
  ``frame id pos_x pos_z pos_y v_x v_z v_y``; positions in meters on the ground plane,
  velocities in m/s (``pos_z``, ``v_z`` unused). ``frame`` is a video frame index; rows come
  every ``frame_step`` video frames (10 for UCY), i.e. at 2.5 Hz (0.4 s per annotation step).
  The step is the most common gap between annotated frames (real files have a few irregular
  gaps); a frame off the grid goes to the nearest step.
- ``groups.txt``: one group per line, whitespace-separated person ids; people on no line walk
  alone. Overlapping lines are merged (union-find), blank lines and repeated ids ignored, and a
  single-token *first* line is a count header (students03 starts with ``103``, the number of
  group lines that follow) and skipped.
- ``H.txt`` and/or ``H-old.txt``: a 3x3 homography image -> world,
  ``[x, y, 1]^T ~ H [row, col, 1]^T``. Default rule: ``H-old.txt`` when the folder has one,
  else ``H.txt`` (zara02's ``H.txt`` is a copy of zara01's and wrong; students03's ``H-old.txt``
  is the one matching its ``obsmat.txt``; zara01 only has ``H.txt``).

Windows follow the ETH/UCY evaluation protocol (``docs/metrics.md``): ``window_steps`` = 15 annotation
steps (6 s) ending at a key frame, a key frame every ``key_every`` = 5 steps (2 s). The step
grid is regular in time, ``first_frame + frame_step * i``; the first key frame is the step
``window_steps - 1`` (the first one with a full window behind it) and every grid step
``key_every`` later up to the last annotated frame. A key frame nobody is annotated at is not
a window (there is nothing to group) and is skipped. The nodes are the people present at the key frame, their tracks
their boxes in the window (gaps allowed); ground truth: the labelled groups restricted to the
people present, everyone else a singleton.

Boxes:

- ``mode="world"``: an axis-aligned square footprint of ``FOOTPRINT_M`` = 0.6 m centred on the
  person, xyxy in meters (``x`` = ``pos_x``, ``y`` = ``pos_y``), ``image_size=None``.
- ``mode="image"``: the footprint's four corners projected with the inverse homography to
  ``(row, col)``; the box is the enclosing axis-aligned pixel box (``x`` = col, ``y`` = row),
  optionally extended upwards (towards smaller rows) by ``body_height`` meters times the local
  scale, where the local scale (px/m) is ``sqrt(area of the projected footprint) / 0.6``. Boxes
  are not clipped to the image (a few people stand at its border).

The package: :mod:`~groupdet.datasets.biwi.files` reads a scene folder's files (and finds the
bundled UCY scenes), :mod:`~groupdet.datasets.biwi.windows` cuts them into detector windows;
every name below is importable from the package.
"""

from __future__ import annotations

from .files import (
    ANNOTATION_HZ,
    FOOTPRINT_M,
    IMAGE_SIZE,
    UCY_DIR,
    UCY_SCENES,
    ObsMat,
    annotation_step,
    default_homography,
    merge_groups,
    obsmat_from_rows,
    read_groups,
    read_homography,
    read_obsmat,
    ucy_scene_dir,
    world_to_image,
)
from .windows import LOAD_CONSTRAINTS, load_biwi, scene_samples, scene_statistics

__all__ = [
    "ANNOTATION_HZ",
    "FOOTPRINT_M",
    "IMAGE_SIZE",
    "ObsMat",
    "read_obsmat",
    "obsmat_from_rows",
    "read_groups",
    "merge_groups",
    "read_homography",
    "default_homography",
    "world_to_image",
    "load_biwi",
    "scene_samples",
    "scene_statistics",
    "UCY_DIR",
    "UCY_SCENES",
    "ucy_scene_dir",
    "annotation_step",
    "LOAD_CONSTRAINTS",
]
