"""E60: each person's height calibrated from the feet row (log E60).

python -m benchmarks.results.e60.heights OUT.json
"""

from __future__ import annotations

import sys

from benchmarks.results.lifted import LiftedReading, read_variants

VARIANTS = {
    "line": dict(height="prior"),
    "calibrated": dict(height="calibrated"),
    "calibrated-mid": dict(height="calibrated-mid"),
}
DATA = (
    "sim:shipped,families?view=camera&windows=800&workers=2",
    "jrdb:runs/simdata/campus_val",
)


def main():
    groupers = {k: (lambda v=v: LiftedReading(**v)) for k, v in VARIANTS.items()}
    read_variants(DATA, groupers, sys.argv[1])


if __name__ == "__main__":
    main()
