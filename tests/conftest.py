"""Shared test set-up: ``tests/helpers`` holds modules that build small scenes for several
test folders (``from sensor_crowd import walking_crowd``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
