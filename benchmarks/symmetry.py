"""Does turning a scene by 90 degrees or mirroring it change a detector's groups?

    python -m benchmarks.symmetry [--model SPEC] [--data SPEC ...] [--json OUT]

For each metric data set (default: the three bundled UCY scenes) and each of the eight
exact symmetries of the ground plane (groupdet.symmetry: turns by 0/90/180/270 degrees,
each with and without a mirror), the windows are mapped and scored (group match F1 at
T = 2/3 on the windows with a labelled group, docs/metrics.md), with the model read as it
is (``#symmetry=none``) and with the ground-plane symmetry (``#symmetry=ground``). Printed
per scene: the F1 of the untouched scene, the range over the eight images and the largest
change, and the time per window of each reading (one thread; the same run, so the ratio
is what to compare). Baselines see distances and speeds only, so they are invariant by
construction and serve as the check of the harness: their change must be 0.

The shipped model (``pretrained``) was trained on all three UCY scenes: its F1 there is
in-sample; the changes under the symmetries are what this measures.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

from groupdet.datasets.spec import load_samples  # noqa: E402
from groupdet.errors import GroupdetError  # noqa: E402
from groupdet.fileio import atomic_write_text, require_folder  # noqa: E402
from groupdet.registry import load_grouper  # noqa: E402
from groupdet.symmetry import transform_boxes  # noqa: E402

from .grouping import f1_with_groups  # noqa: E402

MAPS = [(t, m) for m in (False, True) for t in range(4)]


def _name(turns: int, mirror: bool) -> str:
    return ("mirror+" if mirror else "") + f"turn{90 * turns}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--model", default="pretrained", help="a learned detector's spec (default pretrained)"
    )
    ap.add_argument(
        "--baseline",
        default="baseline:proximity",
        help="an invariant reference (default baseline:proximity)",
    )
    ap.add_argument(
        "--data",
        action="append",
        default=None,
        metavar="SPEC",
        help="metric data specs (default ucy:zara01, ucy:zara02, ucy:students03)",
    )
    ap.add_argument("--json", default=None, metavar="OUT", help="also write the figures here")
    args = ap.parse_args(argv)
    data = args.data or ["ucy:zara01", "ucy:zara02", "ucy:students03"]
    try:
        if args.json:
            require_folder(Path(args.json), "--json")
        base = args.model.split("#")[0]
        models = {
            "none": load_grouper(f"{base}#symmetry=none"),
            "ground": load_grouper(f"{base}#symmetry=ground"),
            "baseline": load_grouper(args.baseline),
        }
        sets = {}
        for spec in data:
            windows = [s.window for s in load_samples(spec) if len(s.gt)]
            if windows and windows[0].units != "meters":
                raise GroupdetError(
                    f"--data {spec}: pixel windows; the ground-plane symmetries need a metric scene"
                )
            sets[spec] = windows
    except GroupdetError as exc:
        print(f"symmetry.py: error: {exc}", file=sys.stderr)
        return 2
    out = {"model": args.model, "baseline": args.baseline, "data": {}}
    print(f"model {base}; F1@2/3 on windows with a labelled group; eight images per scene\n")
    print(
        "| data | reading | F1 untouched | F1 min-max over the 8 images | largest change | ms / window |"
    )
    print("|---|---|---|---|---|---|")
    for spec, windows in sets.items():
        rec = out["data"][spec] = {"windows": len(windows)}
        images = {
            _name(t, m): [replace(w, boxes=transform_boxes(w.boxes, t, m)) for w in windows]
            for t, m in MAPS
        }
        for reading, model in models.items():
            t0 = time.perf_counter()
            f1 = {k: f1_with_groups(model, ws) for k, ws in images.items()}
            ms = (time.perf_counter() - t0) / (len(windows) * len(images)) * 1e3
            vals = list(f1.values())
            change = max(abs(v - f1["turn0"]) for v in vals)
            rec[reading] = {"f1": f1, "largest_change": change, "ms_per_window": ms}
            label = {"none": "as trained", "ground": "#symmetry=ground", "baseline": args.baseline}[
                reading
            ]
            print(
                f"| {spec} | {label} | {f1['turn0']:.3f} | {min(vals):.3f}-{max(vals):.3f} | {change:.4f} | {ms:.2f} |"
            )
    if args.json:
        atomic_write_text(Path(args.json), json.dumps(out, indent=1))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
