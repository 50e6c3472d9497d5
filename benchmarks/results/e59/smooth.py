"""E59: the lifted range smoothed over the track (log E59).

python -m benchmarks.results.e59.smooth OUT.json

Every person read as 1.7 m tall (``height="prior"``), as the lift was then.
"""

from __future__ import annotations

import sys

from benchmarks.results.lifted import LiftedReading, read_variants

VARIANTS = {
    "bin0.2": dict(range_fit="mean", range_seconds=0.2),
    "bin0.6": dict(range_fit="mean", range_seconds=0.6),
    "line": dict(range_fit="line"),
}
DATA = (
    "sim:shipped,families?view=camera&windows=600&workers=2",
    "jrdb:runs/simdata/campus_val",
)


def main():
    groupers = {k: (lambda v=v: LiftedReading(height="prior", **v)) for k, v in VARIANTS.items()}
    read_variants(DATA, groupers, sys.argv[1])


if __name__ == "__main__":
    main()
