"""E79's readings (log E79): the shipped checkpoint on a pinhole camera stream never read,
its windows in pixels against lifted to the ground plane (``#pinhole_lift=ground``).

    python -m benchmarks.results.e79.read OUT.json
"""

from __future__ import annotations

import json
import sys

import numpy as np

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.registry import load_grouper

STREAM = "sim:shipped,families?view=camera&camera=pinhole&windows=2000&workers=2"


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python -m benchmarks.results.e79.read OUT.json", file=sys.stderr)
        return 2
    windows = [s.window for s in load_samples(STREAM)]
    carry = sum(w.intrinsics is not None for w in windows)
    row = {
        "stream": STREAM,
        "windows": len(windows),
        "with_intrinsics": carry,
        "people_median": float(np.median([w.n for w in windows])),
        "pixels": f1_with_groups(load_grouper("pretrained"), windows),
        "lifted": f1_with_groups(load_grouper("pretrained#pinhole_lift=ground"), windows),
    }
    print(row, flush=True)
    atomic_write_text(argv[0], json.dumps(row, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
