"""``groupdet info --model M``: a model's configuration, parameter count and provenance.

Example::

    groupdet info --model pretrained
"""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", required=True, help="'pretrained' or a checkpoint path")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")


def run(args: argparse.Namespace) -> int:
    from ..checkpoint import load_checkpoint
    from ..detector import checkpoint_for
    from ..errors import GroupdetError
    from ..registry import parse_model_spec

    parsed = parse_model_spec(args.model)
    if parsed.kind in ("ensemble", "blend"):
        kind = "an ensemble" if parsed.kind == "ensemble" else "a blend"
        raise GroupdetError(
            f"--model {args.model!r}: {kind}; groupdet info reads one checkpoint, "
            "give it each member in turn"
        )
    path = checkpoint_for(args.model).path
    ckpt = load_checkpoint(path)
    net = ckpt.build()
    params = net.num_parameters()
    info = {
        "model": args.model,
        "path": str(ckpt.path),
        "parameters": params,
        "k_mode": ckpt.k_mode,
        "symmetry": ckpt.symmetry,
        "groupdet_version": ckpt.groupdet_version,
        "config": ckpt.config.to_dict(),
        "provenance": ckpt.provenance,
    }
    if args.json:
        print(json.dumps(info, indent=1, default=str))
        return 0
    print(f"model       {args.model} ({ckpt.path})")
    print(f"parameters  {params:,}")
    print(f"k from      {ckpt.k_mode}")
    print(
        f"symmetry    {ckpt.symmetry}"
        + (
            "  (metric windows: mean over turns by 90 degrees and mirrors)"
            if ckpt.symmetry == "ground"
            else ""
        )
    )
    print(f"written by  groupdet {ckpt.groupdet_version}")
    print("config:")
    for k, v in ckpt.config.to_dict().items():
        print(f"  {k:<17} {v}")
    if ckpt.provenance:
        print("provenance:")
        for k, v in ckpt.provenance.items():
            print(f"  {k:<17} {json.dumps(v, default=str)}")
    return 0
