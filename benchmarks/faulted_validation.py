"""Group detectors on a validation stream as it is, cut short and with identity switches.

    python -m benchmarks.faulted_validation --model SPEC [--model SPEC ...]
        [--data SPEC ...] [--frames 4] [--switches 3] [--seed 0] [--json OUT]

For each data spec (default: the fixed validation streams
``sim:shipped,families?view=world|camera&windows=300``, never a check suite or a stress plan)
the windows are loaded once and every model is scored on three readings of them:

- ``full``: the windows as they are;
- ``short``: each window cut to its last ``--frames`` frames (``groupdet.augment.truncate``),
  what a shorter window or a late-born track gives;
- ``switched``: ``--switches`` times in each window, a random person and their nearest
  neighbour at the key frame swap the frames before a random one
  (``groupdet.augment.switch_identities``, drawn from ``--seed`` and the window's index), what
  a tracker's identity switches give.

The figure is the group match F1 at T = 2/3 on the windows with a labelled group, as
``groupdet eval`` prints it. Nothing is trained; the readings are the same windows for
every model, so models compare cell by cell.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from groupdet.augment import AugmentConfig, augment_window, truncate
from groupdet.datasets.spec import load_samples
from groupdet.errors import GroupdetError
from groupdet.fileio import atomic_write_text, check_output_file
from groupdet.registry import load_grouper

from .grouping import f1_with_groups

DEFAULT_DATA = tuple(
    f"sim:shipped,families?view={view}&windows=300&workers=2" for view in ("world", "camera")
)
READINGS = ("full", "short", "switched")


#: Every augmentation off but one identity switch.
SWITCH_ONLY = AugmentConfig(**{**AugmentConfig.disabled().to_dict(), "switch": 1.0})


def switched(window, rng: np.random.Generator, switches: int):
    """``window`` after ``switches`` identity switches drawn from ``rng``."""
    for _ in range(switches):
        window = augment_window(window, rng, SWITCH_ONLY)
    return window


def readings(windows: list, frames: int, switches: int, seed: int) -> dict[str, list]:
    """The three readings of ``windows`` (:data:`READINGS`)."""
    return {
        "full": list(windows),
        "short": [truncate(w, frames) for w in windows],
        "switched": [
            switched(w, np.random.default_rng([seed, i]), switches) for i, w in enumerate(windows)
        ],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", action="append", required=True, help="a model spec (repeat)")
    ap.add_argument(
        "--data", action="append", help="a data spec (repeat); default: " + ", ".join(DEFAULT_DATA)
    )
    ap.add_argument("--frames", type=int, default=4, help="frames kept by the short reading (>= 1)")
    ap.add_argument("--switches", type=int, default=3, help="identity switches per window (>= 1)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the identity switches (>= 0)")
    ap.add_argument("--json", help="write every figure here")
    args = ap.parse_args(argv)
    try:
        if args.frames < 1 or args.switches < 1 or args.seed < 0:
            raise GroupdetError("--frames and --switches must be >= 1, --seed >= 0")
        if args.json:
            check_output_file(args.json, "--json")
        groupers = {m: load_grouper(m) for m in args.model}
    except GroupdetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out: dict[str, dict[str, dict[str, float]]] = {}
    for spec in args.data or DEFAULT_DATA:
        windows = [s.window for s in load_samples(spec)]
        cells = readings(windows, args.frames, args.switches, args.seed)
        for model, grouper in groupers.items():
            row = {r: f1_with_groups(grouper, ws) for r, ws in cells.items()}
            out.setdefault(spec, {})[model] = row
            print(
                f"{spec}  {model}  " + "  ".join(f"{r} {v:.3f}" for r, v in row.items()), flush=True
            )
    if args.json:
        atomic_write_text(args.json, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
