"""Shared test set-up: ``tests/helpers`` holds modules that build small scenes for several
test folders (``from sensor_crowd import walking_crowd``); the repository root is importable,
so the benchmarks are the package ``benchmarks`` (``import benchmarks.sim_to_real``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
if str(Path(__file__).parents[1]) not in sys.path:
    sys.path.insert(0, str(Path(__file__).parents[1]))
