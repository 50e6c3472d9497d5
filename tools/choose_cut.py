"""The average-linkage cut a checkpoint's own validation data choose (log E18's rule).

    python tools/choose_cut.py CKPT [--val SPEC ...] [--json OUT]

Scores the checkpoint as trained (one view, ``groupdet.train.validate``) on the ``--val``
specs its provenance lists, or on the ``--val`` given, grouping with average linkage at each
cut of ``groupdet.train.LINKAGE_CUTS``, and prints every cut's group match F1@2/3 and the
cut with the best one (a tie: the cut nearest 0.5, then the lower;
``groupdet.train.best_linkage_cut``), the rule ``benchmarks/sim_to_real.py``'s ``cut`` rows
use. It changes nothing: a cut is an inference setting stored in the checkpoint's config.
Every argument and path is checked before any work (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from groupdet.checkpoint import load_checkpoint
from groupdet.datasets.spec import load_samples, parse_data_spec
from groupdet.detector import checkpoint_for
from groupdet.errors import GroupdetError
from groupdet.fileio import atomic_write_text, check_output_file
from groupdet.train import LINKAGE_CUTS, best_linkage_cut, linkage_cut_f1


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "ckpt", help="a checkpoint path, or 'pretrained' (inference options after '#' are ignored)"
    )
    ap.add_argument(
        "--val",
        action="append",
        default=None,
        metavar="SPEC",
        help="validation data spec (repeatable; default: the checkpoint's provenance 'val')",
    )
    ap.add_argument("--json", default=None, metavar="OUT", help="also write the scores here")
    args = ap.parse_args(argv)
    try:
        ckpt = load_checkpoint(checkpoint_for(args.ckpt).path)
        specs = args.val if args.val else list(ckpt.provenance.get("val", []))
        if not specs:
            raise GroupdetError(
                f"{args.ckpt}: its provenance lists no validation data; give --val SPEC"
            )
        for spec in specs:
            parse_data_spec(spec)
        out = check_output_file(args.json, "--json") if args.json else None
        windows = [s.window for spec in specs for s in load_samples(spec)]
    except GroupdetError as exc:
        print(f"choose_cut.py: error: {exc}", file=sys.stderr)
        return 2
    f1 = linkage_cut_f1(ckpt.build(), windows)
    cut = best_linkage_cut(f1)
    print(
        f"{len(windows)} validation windows of {len(specs)} spec(s); F1@2/3 by cut (average linkage, one view):"
    )
    for c in LINKAGE_CUTS:
        mark = "  <- chosen" if c == cut else ""
        print(f"  {c:g}  {'-' if f1[c] is None else f'{f1[c]:.4f}'}{mark}")
    print(f"checkpoint's cut now: {ckpt.config.linkage_cut:g}")
    if out is not None:
        atomic_write_text(
            out,
            json.dumps(
                {
                    "checkpoint": str(args.ckpt),
                    "val": specs,
                    "windows": len(windows),
                    "f1_23_by_cut": {f"{c:g}": f1[c] for c in LINKAGE_CUTS},
                    "chosen": cut,
                    "current": ckpt.config.linkage_cut,
                },
                indent=1,
            ),
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
