"""simcrowd: a pymunk crowd simulator with labelled social groups, sensors that turn the
world into bounding-box tracks, and datasets and environments built on them.

Data flows one way: scenario -> world -> sensors -> tracks -> detector (:mod:`groupdet`).
"""

__version__ = "0.1.0"
