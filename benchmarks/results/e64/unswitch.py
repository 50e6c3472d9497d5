"""E64: E56's identity-switch repair applied to panoramas lifted to the ground plane (log E64).

python -m benchmarks.results.e64.unswitch OUT.json
"""

from __future__ import annotations

import sys

from benchmarks.results.e56.unswitch import unswitch
from benchmarks.results.lifted import LiftedReading, read_variants

MARGINS = (0.5, 1.0)
DATA = (
    "sim:shipped,families?view=camera&windows=1600&workers=2",
    "jrdb:runs/simdata/campus_val",
)


def main():
    groupers = {"shipped": LiftedReading}
    for m in MARGINS:
        groupers[f"m={m}"] = lambda m=m: LiftedReading(repair=lambda w: unswitch(w, m))
    read_variants(DATA, groupers, sys.argv[1], cells=("full", "switched"))


if __name__ == "__main__":
    main()
