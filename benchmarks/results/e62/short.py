"""E62: short panorama windows lifted with every frame (log E62).

    python -m benchmarks.results.e62.short OUT.json

Not adopted; ``lift_panorama``'s ``min_kept`` option that this prototype read (where fewer
frames than it would be kept, every frame of the window is kept) was removed afterwards, so
the ``dense-short`` row needs that option back to run again.
"""

from __future__ import annotations

import sys

from benchmarks.results.lifted import LiftedReading, read_variants
from groupdet.augment import truncate

VARIANTS = {"shipped": dict(), "dense-short": dict(min_kept=3)}
DATA = (
    "sim:shipped,families?view=camera&windows=1200&workers=2",
    "jrdb:runs/simdata/campus_val",
)


def main():
    groupers = {k: (lambda v=v: LiftedReading(**v)) for k, v in VARIANTS.items()}
    read_variants(
        DATA,
        groupers,
        sys.argv[1],
        cells=("full", "short", "short2", "switched"),
        extra={"short2": lambda w: truncate(w, 2)},
    )


if __name__ == "__main__":
    main()
