"""``groupdet info --model M``: a model's recipe, parameter count and provenance.

Example::

    groupdet info --model pretrained > shipped.yaml
    groupdet train --recipe shipped.yaml --out runs/again      # the checkpoint retrains itself

The text output is YAML: the facts about the file (path, parameters, inference settings,
provenance) as ``#`` comments, then the recipe the checkpoint was trained with
(:mod:`groupdet.recipe`), which ``groupdet train --recipe`` reads back. A checkpoint written
before recipes has none: its architecture and provenance are printed instead.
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
    from ..errors import ConfigError, GroupdetError
    from ..recipe import Recipe
    from ..registry import parse_model_spec
    from ..yamlio import dump_yaml

    parsed = parse_model_spec(args.model)
    if parsed.kind in ("ensemble", "blend"):
        kind = "an ensemble" if parsed.kind == "ensemble" else "a blend"
        raise GroupdetError(
            f"--model {args.model!r}: {kind}; groupdet info reads one checkpoint, "
            "give it each member in turn"
        )
    path = checkpoint_for(args.model).path
    ckpt = load_checkpoint(path)
    params = ckpt.build().num_parameters()
    info = {
        "model": args.model,
        "path": str(ckpt.path),
        "parameters": params,
        "networks": ckpt.networks,
        "k_mode": ckpt.k_mode,
        "symmetry": ckpt.symmetry,
        "score": ckpt.score,
        "groupdet_version": ckpt.groupdet_version,
        "config": ckpt.config.to_dict(),
        "provenance": ckpt.provenance,
        "recipe": ckpt.recipe,
    }
    if args.json:
        print(json.dumps(info, indent=1, default=str))
        return 0
    ground = "  (metric windows: mean over turns by 90 degrees and mirrors)"
    print(f"# model       {args.model} ({ckpt.path})")
    print(f"# parameters  {params:,}" + (" per network" if ckpt.networks > 1 else ""))
    if ckpt.networks > 1:
        print(f"# networks    {ckpt.networks}  (their affinities averaged; '#network=K' reads one)")
    print(f"# k from      {ckpt.k_mode}")
    print(f"# linkage cut {ckpt.config.linkage_cut:g}")
    if ckpt.config.pixel_linkage_cut is not None:
        print(f"#   pixels    {ckpt.config.pixel_linkage_cut:g}  (the cut of pixel windows)")
    if ckpt.config.pixel_cut_per_halving > 0:
        print(
            f"#   short     +{ckpt.config.pixel_cut_per_halving:g} per halving of a pixel window "
            + (
                f"below {ckpt.config.pixel_window_frames} frames"
                if ckpt.config.pixel_window_seconds is None
                else f"below {ckpt.config.pixel_window_seconds:g} s of history"
            )
        )
    if ckpt.config.pixel_distance_frames != "union":
        print("#   pixels    D over the frames both are seen")
    if ckpt.config.panorama_lift == "ground":
        print("#   panoramas read on the ground plane (groupdet.lift)")
    if ckpt.config.pinhole_lift == "ground":
        print("#   pinhole windows with intrinsics read on the ground plane (groupdet.lift)")
    if ckpt.config.top_view_blend > 0:
        print(
            f"#   top views blended with baseline:proximity, weight {ckpt.config.top_view_blend:g}"
            " (windows in meters)"
        )
    if ckpt.config.attention_neighbours > 0:
        print(
            f"#   attention each person's {ckpt.config.attention_neighbours} nearest "
            "(by track distance) and themselves"
        )
    gaps = ckpt.config.fill_gaps
    print(
        f"# fill gaps   {gaps:g} s" + ("  (none filled)" if gaps == 0 else "  (longest gap filled)")
    )
    pair = "  (metric windows: mean over their canonical image and its mirror)"
    note = ground if ckpt.symmetry == "ground" else pair if ckpt.symmetry == "canonical2" else ""
    print(f"# symmetry    {ckpt.symmetry}" + note)
    print(f"# score       {ckpt.score}  (per person; docs/detector.md)")
    print(f"# written by  groupdet {ckpt.groupdet_version}")
    if ckpt.provenance:
        print("# provenance:")
        for k, v in ckpt.provenance.items():
            print(f"#   {k:<17} {json.dumps(v, default=str)}")
    if ckpt.recipe is None:
        print("# recipe: none (a checkpoint written before recipes; its provenance says how it")
        print("# was made); its architecture:")
        for k, v in ckpt.config.to_dict().items():
            print(f"#   {k:<17} {v}")
        return 0
    try:
        text = Recipe(ckpt.recipe).to_yaml()
        print("# the recipe it was trained with (groupdet train --recipe reads it back):")
    except ConfigError as exc:
        text = dump_yaml(ckpt.recipe)
        print(f"# the recipe it was trained with; this groupdet does not read it ({exc}):")
    print(text, end="")
    return 0
