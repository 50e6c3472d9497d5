"""``groupdet export --model M --onnx OUT``: the network as ONNX (see :mod:`groupdet.export`).

Example::

    groupdet export --model pretrained --onnx detector.onnx

Needs the ``onnx`` extra (``pip install -e ".[onnx]"``); without it the command says so and
exits with status 2 before loading the model.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", required=True, help="'pretrained' or a checkpoint path")
    parser.add_argument("--onnx", required=True, help="output .onnx file")
    parser.add_argument("--opset", type=int, default=17)


def run(args: argparse.Namespace) -> int:
    from ..detector import load_detector
    from ..errors import GroupdetError
    from ..export import export_onnx, require_onnx
    from ..fileio import check_output_file
    from ..registry import parse_model_spec

    check_output_file(args.onnx, "--onnx")
    require_onnx()
    parsed = parse_model_spec(args.model)
    if parsed.kind == "ensemble":
        raise GroupdetError(
            f"--model {args.model!r}: an ensemble is {len(parsed.members)} networks whose affinities are averaged "
            "outside any one graph; export each member checkpoint on its own and average their affinity outputs"
        )
    if parsed.kind == "blend":
        raise GroupdetError(
            f"--model {args.model!r}: a blend averages the affinities of several detectors outside any one graph; "
            "export its network member on its own and average its affinity output with the others'"
        )
    det = load_detector(args.model)
    if len(det.nets) > 1:
        raise GroupdetError(
            f"--model {args.model!r}: the checkpoint holds {len(det.nets)} networks whose affinities "
            "are averaged outside any one graph; export each with '#network=K' (K from 0) and "
            "average their affinity outputs"
        )
    path = export_onnx(det.net, args.onnx, opset=args.opset)
    print(
        f"wrote {path} (inputs x[1,n,T,5], dist[1,n,n], mask[1,n]; outputs affinity[1,n,n], count[1])"
    )
    if det.symmetry == "ground":
        print(
            "note: the graph is one network pass; this checkpoint reads metric windows as the mean over their "
            "eight images under turns by 90 degrees and mirrors (symmetry 'ground', groupdet.symmetry), "
            "which the graph does not do: run it on the eight images and average to get the same affinity"
        )
    return 0
