"""groupdet: trajectory-based social group detection (Jahangard, Hayat & Rezatofighi, IROS 2023).

Bounding-box tracks in (:class:`groupdet.tracks.TrackWindow`), social groups out, scored the
way the field scores them (:mod:`groupdet.metrics`).
"""

from .tracks import TrackWindow, WindowError

__version__ = "0.1.0"
__all__ = ["TrackWindow", "WindowError", "__version__"]
