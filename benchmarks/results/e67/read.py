"""E67's readings (log E67): E66's, for HM's models, on a camera stream never read before.

python -m benchmarks.results.e67.read HM_RUNS R_RUNS OUT.json
"""

from __future__ import annotations

import sys
from pathlib import Path

from benchmarks.results.e66.read import SETS, read

E67_SETS = {**SETS, "camera": "sim:shipped,families?view=camera&windows=2400&workers=2"}

if __name__ == "__main__":
    read("HM", Path(sys.argv[1]), Path(sys.argv[2]), E67_SETS, sys.argv[3])
