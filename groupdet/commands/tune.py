"""``groupdet tune CKPT``: a copy of a checkpoint with other inference settings.

Examples::

    groupdet tune runs/shipped/best.pt --set inference.symmetry=ground --out ground.pt
    groupdet tune pretrained --choose-cut                      # report only
    groupdet tune runs/shipped/best.pt --choose-cut --out cut.pt

``--set inference.KEY=VALUE`` (``k``, ``symmetry``, ``linkage_cut``, ``pixel_linkage_cut``,
``pixel_cut_per_halving``, ``pixel_window_frames``, ``pixel_window_seconds``,
``pixel_distance_frames``,
``fill_gaps``, ``panorama_lift``, ``pinhole_lift``, ``top_view_blend``,
``attention_neighbours``, ``score``;
docs/recipes.md) changes how the checkpoint turns its affinity into groups and scores; the weights and the architecture are
copied unchanged. ``inference.k=selected`` is the k rule the training's selection chose
(``provenance["val_k"]``). ``--choose-cut`` scores the checkpoint as trained (one view) on
its recipe's validation data (``data.val``; ``--val SPEC`` instead), grouping with average
linkage at each cut of :data:`groupdet.train.LINKAGE_CUTS`, prints every cut's group match
F1@2/3 and takes the best (a tie: the cut nearest 0.5, then the lower;
:func:`groupdet.train.best_linkage_cut`). The copy records the change in its provenance
(``inference_set``: from, to, by, why, and the scores of a chosen cut) and in its recipe's
``inference`` section, so that the recipe still says how to make it. Every argument and path
is checked before any work (exit 2); ``--out`` is written atomically and may be CKPT itself.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("ckpt", help="a checkpoint path or 'pretrained'")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="inference.KEY=VALUE",
        help="an inference setting: inference.k, inference.symmetry, inference.linkage_cut, "
        "inference.pixel_linkage_cut, inference.pixel_cut_per_halving, "
        "inference.pixel_window_frames, inference.pixel_window_seconds, "
        "inference.pixel_distance_frames, inference.fill_gaps, inference.panorama_lift, "
        "inference.pinhole_lift, inference.top_view_blend, inference.attention_neighbours "
        "or inference.score "
        "(repeatable)",
    )
    parser.add_argument(
        "--choose-cut",
        action="store_true",
        help="choose inference.linkage_cut on the validation data (recipe's data.val)",
    )
    parser.add_argument(
        "--val",
        action="append",
        default=None,
        metavar="SPEC",
        help="with --choose-cut: validation data instead of the recipe's (repeatable)",
    )
    parser.add_argument("--why", default=None, help="a sentence for the provenance record")
    parser.add_argument(
        "--out", default=None, metavar="NEW.pt", help="the checkpoint to write (may be CKPT)"
    )


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..checkpoint import load_checkpoint, save_checkpoint
    from ..datasets.spec import load_samples, parse_data_spec
    from ..detector import checkpoint_for
    from ..errors import GroupdetError
    from ..fileio import check_output_file
    from ..recipe import INFERENCE_FIELDS, inference_overrides
    from ..train import LINKAGE_CUTS, best_linkage_cut, linkage_cut_f1

    if "#" in args.ckpt:
        raise GroupdetError(
            f"CKPT {args.ckpt!r}: give inference settings with --set inference.KEY=VALUE, not '#'"
        )
    ckpt = load_checkpoint(checkpoint_for(args.ckpt).path)
    before = {
        "k": ckpt.k_mode,
        "symmetry": ckpt.symmetry,
        **{name: getattr(ckpt.config, name) for name in INFERENCE_FIELDS},
        "score": ckpt.score,
    }
    recipe_inf = (ckpt.recipe or {}).get("inference") or before
    asked = inference_overrides(args.set, {})
    if args.val is not None and not args.choose_cut:
        raise GroupdetError("--val: goes with --choose-cut")
    if args.choose_cut and "linkage_cut" in asked:
        raise GroupdetError("--choose-cut chooses inference.linkage_cut; do not --set it too")
    if not args.set and not args.choose_cut:
        raise GroupdetError("nothing to change: give --set inference.KEY=VALUE or --choose-cut")
    if args.out is None and args.set:
        raise GroupdetError("--set: give --out NEW.pt, the checkpoint to write")
    out = check_output_file(args.out, "--out") if args.out else None
    after = {**before, **asked}
    if after["k"] == "selected":
        after["k"] = ckpt.provenance.get("val_k")
        if after["k"] is None:
            raise GroupdetError(
                f"--set inference.k=selected: {ckpt.path} records no selected k rule "
                "(provenance val_k); name one"
            )
    record = {"from": before, "to": after, "by": "groupdet tune", "weights": "unchanged"}
    if args.choose_cut:
        specs = args.val or list((ckpt.recipe or {}).get("data", {}).get("val") or [])
        specs = specs or list(ckpt.provenance.get("val", []))
        if not specs:
            raise GroupdetError(
                f"--choose-cut: {ckpt.path} names no validation data (no recipe data.val); "
                "give --val SPEC"
            )
        for spec in specs:
            path = parse_data_spec(spec).path
            if not path.exists():
                prepare = ((ckpt.recipe or {}).get("data") or {}).get("prepare")
                hint = f"; make it with: {prepare}" if prepare else ""
                raise GroupdetError(f"--choose-cut: {spec}: no such file or folder {path}{hint}")
        windows = [s.window for spec in specs for s in load_samples(spec)]
        f1 = linkage_cut_f1(ckpt.build_all(), windows)
        after["linkage_cut"] = best_linkage_cut(f1)
        print(
            f"{len(windows)} validation windows of {len(specs)} spec(s); "
            "F1@2/3 by cut (average linkage, one view):"
        )
        for c in LINKAGE_CUTS:
            mark = "  <- chosen" if c == after["linkage_cut"] else ""
            print(f"  {c:g}  {'-' if f1[c] is None else f'{f1[c]:.4f}'}{mark}")
        print(f"checkpoint's cut now: {before['linkage_cut']:g}")
        record["cut_chosen_on"] = {
            "val": specs,
            "windows": len(windows),
            "f1_23_by_cut": {f"{c:g}": f1[c] for c in LINKAGE_CUTS},
        }
    if out is None:
        return 0
    if args.why:
        record["why"] = args.why
    provenance = dict(ckpt.provenance)
    provenance["inference_set"] = [*provenance.get("inference_set", []), record]
    recipe = None
    if ckpt.recipe is not None:
        recipe = {**ckpt.recipe, "inference": {**recipe_inf, **asked}}
        if args.choose_cut:
            recipe["inference"]["linkage_cut"] = after["linkage_cut"]
    config = replace(ckpt.config, **{name: after[name] for name in INFERENCE_FIELDS})
    net, *members = replace(ckpt, config=config).build_all()
    save_checkpoint(
        out,
        net,
        members=members,
        k_mode=after["k"],
        symmetry=after["symmetry"],
        score=after["score"],
        provenance=provenance,
        recipe=recipe,
    )
    changes = ", ".join(f"{k} {before[k]} -> {after[k]}" for k in before if before[k] != after[k])
    print(f"wrote {out}: {changes or 'inference settings unchanged'}; weights unchanged")
    return 0
