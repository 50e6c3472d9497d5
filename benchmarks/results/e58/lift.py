"""E58: panorama windows lifted to the ground plane before the network reads them (log E58).

    python -m benchmarks.results.e58.lift OUT.json

The prototype this entry was read with is now ``groupdet.lift.lift_panorama``: every person
read as 1.7 m tall (``height="prior"``), the range of a kept frame from its own box (``raw``)
or the mean log box height within 0.2 s (``bin``), the window kept at its kept frames
(``sub``) or padded to 15 (``sub15``).
"""

from __future__ import annotations

import sys

from benchmarks.results.lifted import PIXELS, LiftedReading, read_variants
from groupdet.registry import load_grouper

VARIANTS = {
    "sub-raw": dict(frames=1, range_seconds=0.0),
    "sub-bin": dict(frames=1, range_seconds=0.2),
    "sub15-raw": dict(frames=15, range_seconds=0.0),
    "sub15-bin": dict(frames=15, range_seconds=0.2),
}
DATA = (
    "sim:shipped,families?view=camera&windows=300&workers=2",
    "jrdb:runs/simdata/campus_val",
)


def main():
    groupers = {"shipped": lambda: load_grouper(PIXELS)}
    for k, v in VARIANTS.items():
        groupers[k] = lambda v=v: LiftedReading(height="prior", range_fit="mean", **v)
    read_variants(DATA, groupers, sys.argv[1])


if __name__ == "__main__":
    main()
