"""What the lift experiments of the log (E58-E64, ``sim_to_real_log.md``) share: the shipped
network reading panoramas lifted with given :func:`groupdet.lift.lift_panorama` options, and
the readings of several such variants on the log's validation sets.

Each experiment's module names its variants and sets; ``read_variants`` loads each set once,
scores every variant on the readings of :func:`benchmarks.faulted_validation.readings` (plus
any extra ones) and writes the figures as JSON.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence

from groupdet.lift import lift_panorama
from groupdet.registry import load_grouper
from groupdet.tracks import fill_gaps

#: The shipped network reading panoramas in pixels: the lift is the reader's own.
PIXELS = "pretrained#lift=none"


class LiftedReading:
    """``spec`` reading each panorama window lifted with ``opts`` (after its missed boxes are
    filled in, as the detector does), then ``repair`` of the lifted window if given."""

    def __init__(self, spec: str = PIXELS, repair: Callable | None = None, **opts):
        self.det, self.repair, self.opts = load_grouper(spec), repair, opts
        self.name = f"lift{opts}"

    def predict(self, window):
        return self.predict_many([window])[0]

    def predict_many(self, windows):
        out = []
        for w in windows:
            if w.units == "pixels" and w.wrap:
                w = lift_panorama(fill_gaps(w, self.det.config.fill_gaps), **self.opts)
                if self.repair is not None:
                    w = self.repair(w)
            out.append(w)
        return self.det.predict_many(out)


def read_variants(
    data: Sequence[str],
    groupers: Mapping[str, Callable[[], object]],
    out_path: str,
    cells: Sequence[str] = ("full", "short", "switched"),
    extra: Mapping[str, Callable] | None = None,
) -> dict:
    """``{spec: {variant: {reading: F1@2/3}}}`` of every grouper (made by its factory) on
    every data spec's readings ``cells`` (``extra``: more readings, ``name -> window map``),
    printed as they come and written to ``out_path``."""
    from benchmarks.faulted_validation import readings
    from benchmarks.grouping import f1_with_groups
    from groupdet.datasets.spec import load_samples

    out: dict = {}
    for spec in data:
        ws = [s.window for s in load_samples(spec)]
        read = readings(ws, 4, 3, 0)
        for name, fn in (extra or {}).items():
            read[name] = [fn(w) for w in ws]
        for name, make in groupers.items():
            g = make()
            row = {r: f1_with_groups(g, read[r]) for r in cells}
            out.setdefault(spec, {})[name] = row
            print(spec[:20], name, "  ".join(f"{r} {v:.4f}" for r, v in row.items()), flush=True)
    with open(out_path, "w") as fh:
        json.dump(out, fh, indent=2)
    return out
