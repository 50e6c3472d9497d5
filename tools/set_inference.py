"""Copy a detector checkpoint with other inference settings: the k rule and the ground-plane
symmetry (``groupdet.symmetry``). The weights, the config and the training provenance are
unchanged; the change is recorded in the copy's provenance (``inference_set``).

    python tools/set_inference.py SRC DST [--k count|eigengap|components|linkage]
                                  [--symmetry none|ground] [--why TEXT]

How the shipped model is made (``docs/detector.md``): trained and selected as
``benchmarks/sim_to_real.py`` trains its cells, then read with ``--symmetry ground``, the
way that benchmark's ``+ground`` rows read the same checkpoints. Every argument and path is
checked before anything is written (exit 2); DST is written atomically, so SRC may be DST.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from groupdet.checkpoint import K_MODES, load_checkpoint, save_checkpoint
from groupdet.errors import GroupdetError
from groupdet.fileio import check_output_file
from groupdet.symmetry import SYMMETRIES


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", help="checkpoint to read")
    ap.add_argument("dst", help="checkpoint to write (may be SRC)")
    ap.add_argument("--k", choices=K_MODES, default=None, help="k rule (default: SRC's)")
    ap.add_argument(
        "--symmetry",
        choices=SYMMETRIES,
        default=None,
        help="ground-plane symmetry (default: SRC's)",
    )
    ap.add_argument("--why", default=None, help="a sentence for the provenance")
    args = ap.parse_args(argv)
    try:
        ckpt = load_checkpoint(args.src)
        dst = check_output_file(args.dst, "DST")
    except GroupdetError as exc:
        print(f"set_inference.py: error: {exc}", file=sys.stderr)
        return 2
    k = args.k or ckpt.k_mode
    symmetry = args.symmetry or ckpt.symmetry
    provenance = dict(ckpt.provenance)
    change = {
        "from": {"k": ckpt.k_mode, "symmetry": ckpt.symmetry},
        "to": {"k": k, "symmetry": symmetry},
        "by": "tools/set_inference.py",
        "weights": "unchanged",
    }
    if args.why:
        change["why"] = args.why
    provenance["inference_set"] = [*provenance.get("inference_set", []), change]
    save_checkpoint(dst, ckpt.build(), k_mode=k, provenance=provenance, symmetry=symmetry)
    print(f"wrote {dst}: k {ckpt.k_mode} -> {k}, symmetry {ckpt.symmetry} -> {symmetry}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
