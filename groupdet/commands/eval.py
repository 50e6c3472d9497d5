"""``groupdet eval``: detect groups on a dataset and score them.

    groupdet eval --data ucy:zara01 --model baseline:giou [--json out.json]

``--data``: ``jrdb:ROOT[:SPLIT]``, ``biwi:SCENE_DIR[:world|image[=HFILE]]`` or a bundled
``ucy:SCENE`` (:mod:`groupdet.datasets.spec`). ``--model``: ``baseline:NAME[?KEY=VALUE&...]``,
``pretrained`` or a checkpoint (:mod:`groupdet.registry`). Prints a table of the grouping
scores and the JRDB-Act AP (:mod:`groupdet.evaluate`); ``--json`` writes the same figures
(written to a temporary file and renamed, so an interrupted run leaves nothing partial);
``--toolkit-dir`` also writes the run's ``gt_group.txt`` / ``det_group.txt`` for the JRDB
toolkit (or ``groupdet jrdb-eval``): the files the printed JRDB AP was computed on, so
scoring them gives the same figures.

``--spacing METERS``: test-time adaptation for a scene whose people keep more (or less)
room than a detector's training data: every box centre is multiplied by one factor, box
sizes kept, so that the scene's median nearest-neighbour distance at the key frames becomes
METERS (:mod:`groupdet.spacing`; no label is read). Metric data only (ETH/UCY world mode).
``--spacing model`` takes the spacing the checkpoint's training data had (its
``provenance["spacing_m"]``, which ``groupdet train`` records; an ensemble: its members'
mean). The printed line and the JSON (``"spacing"``) say what was measured and applied.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..fileio import atomic_write_text, check_output_file, check_output_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        required=True,
        metavar="SPEC",
        help="jrdb:ROOT[:SPLIT], biwi:SCENE_DIR[:world|image[=HFILE]] or ucy:SCENE",
    )
    parser.add_argument(
        "--model",
        required=True,
        metavar="MODEL",
        help="baseline:NAME[?KEY=VALUE&...], pretrained, a checkpoint path, ensemble:A.pt,B.pt[,...] (checkpoints averaged) or MODULE:CLASS[?KEY=VALUE&...] (your own class)",
    )
    parser.add_argument(
        "--boxes",
        choices=("gt", "detections"),
        default="gt",
        help="input boxes: ground truth (default) or the dataset's detection files",
    )
    parser.add_argument(
        "--toolkit-dir",
        metavar="DIR",
        help="also write gt_group.txt and det_group.txt of the run here",
    )
    parser.add_argument("--json", metavar="OUT", help="write the figures as JSON")
    parser.add_argument(
        "--spacing",
        type=_meters,
        metavar="METERS|model",
        help="scale the scene so its median nearest-neighbour distance is METERS, or the one the "
        "checkpoint's training data had ('model'); metric data, box sizes kept",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _meters(text: str) -> float | str:
    """``--spacing``: a positive, finite number of meters, or ``"model"``."""
    import math

    if text == "model":
        return text
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(
            f"expected a positive number of meters or 'model', got {text!r}"
        )
    return value


def _checkpoint_paths(model: str) -> list[Path]:
    """The checkpoint files behind a learned model spec: the one of a checkpoint or
    ``pretrained`` spec, each member's of an ensemble (the paths are not checked to exist);
    ``[]`` for any other kind."""
    from ..registry import parse_checkpoint_spec, parse_model_spec

    parsed = parse_model_spec(model)
    if not parsed.learned:
        return []
    members = parsed.members if parsed.kind == "ensemble" else [parsed.text]
    return [parse_checkpoint_spec(m).checkpoint_path() for m in members]


def model_spacing(model: str) -> float:
    """Meters: the training spacing a checkpoint model spec records (``provenance["spacing_m"]``;
    an ensemble's: its members' mean).

    Raises:
        SpecError: the model is not a checkpoint or an ensemble of them, or a checkpoint does
            not record it (trained before groupdet recorded it, or on pixel data only).
    """
    from ..checkpoint import load_checkpoint
    from ..errors import SpecError

    paths = _checkpoint_paths(model)
    if not paths or not all(p.is_file() for p in paths):
        raise SpecError(
            f"--spacing model: --model {model!r} is not a checkpoint and records no training spacing; "
            "give METERS"
        )
    values = []
    for path in paths:
        value = load_checkpoint(path).provenance.get("spacing_m")
        if not isinstance(value, (int, float)) or not value > 0:
            raise SpecError(
                f"--spacing model: checkpoint {path} records no training spacing (provenance 'spacing_m'; "
                "trained before groupdet recorded it, or on pixel data only); give METERS"
            )
        values.append(float(value))
    return sum(values) / len(values)


def _one_thread_per_window() -> None:
    """Run the per-window linear algebra on one thread, unless ``OMP_NUM_THREADS`` says
    otherwise. A window's matrices are tens of people across: threaded LAPACK (torch's
    eigendecomposition from 16 people on) only adds hand-offs, and on a busy 2-core machine
    made ``baseline:giou`` 5x slower per window (4 vs 20 ms over a 120-window campus
    sequence)."""
    if "OMP_NUM_THREADS" in os.environ:
        return
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)
    else:
        os.environ["OMP_NUM_THREADS"] = "1"  # read when torch is imported


def trained_on(model: str, data) -> list[str]:
    """The training and validation data specs of a checkpoint model that name the same data
    as ``data`` (a parsed :class:`~groupdet.datasets.spec.DataSpec`), from the checkpoint's
    provenance (of an ensemble or a blend: every member's); ``[]`` for a baseline, a user's
    class or a checkpoint that does not say.

    Two specs name the same data when they have the same kind and folder (relative folders
    resolved from the current directory; the provenance keeps them as they were given)."""
    from ..blend import blend_members
    from ..datasets.spec import parse_data_spec, parse_weighted_spec
    from ..errors import GroupdetError
    from ..registry import parse_model_spec

    kind = parse_model_spec(model).kind
    if kind == "blend":
        found: list[str] = []
        for member in blend_members(model):
            found += [t for t in trained_on(member, data) if t not in found]
        return found
    if kind not in ("pretrained", "checkpoint", "ensemble"):
        return []
    try:
        from ..checkpoint import load_checkpoint

        provs = [
            load_checkpoint(path).provenance for path in _checkpoint_paths(model) if path.is_file()
        ]
    except (GroupdetError, ImportError):
        return []
    found = []
    for key in ("data", "val"):
        for text in [t for prov in provs for t in prov.get(key) or []]:
            try:
                other = parse_data_spec(parse_weighted_spec(str(text)).spec)
            except GroupdetError:
                continue
            if (
                other.kind == data.kind
                and other.path.resolve() == data.path.resolve()
                and text not in found
            ):
                found.append(str(text))
    return found


def run(args: argparse.Namespace) -> int:
    from ..datasets.spec import load_samples, parse_data_spec
    from ..evaluate import evaluate
    from ..registry import load_grouper

    progress = not args.no_progress
    spec = parse_data_spec(args.data)  # bad specs fail before anything is loaded
    if args.spacing is not None and (spec.kind == "jrdb" or spec.mode == "image"):
        from ..errors import SpecError

        raise SpecError(
            f"--spacing: --data {args.data!r} holds pixel boxes; the spacing is measured in meters "
            "(read an ETH/UCY scene in world mode)"
        )
    json_path = Path(args.json) if args.json else None
    if json_path is not None:
        check_output_file(json_path, "--json")
    if args.toolkit_dir:
        check_output_folder(args.toolkit_dir, "--toolkit-dir")
    grouper = load_grouper(args.model)
    target = model_spacing(args.model) if args.spacing == "model" else args.spacing
    if spec.kind == "jrdb":
        from ..datasets.jrdb import missing_sequences

        missing, listed = missing_sequences(spec.path)
        if missing:
            shown = ", ".join(missing[:3]) + (", ..." if len(missing) > 3 else "")
            print(
                f"groupdet eval: warning: {spec.path} holds {listed - len(missing)} of the {listed} sequences its "
                f"manifest.json lists (missing: {shown}); an interrupted generation? Rerun it to finish, or the "
                "scores cover only what is there",
                file=sys.stderr,
            )
    samples = load_samples(spec, box_source=args.boxes, progress=progress)
    adapted = None
    if args.spacing is not None:
        from ..spacing import adapt_spacing

        adapted = adapt_spacing(
            samples, target
        )  # a windows file in pixels fails here, before any run
        samples = adapted.samples
        print(
            f"spacing: median nearest-neighbour distance {adapted.measured:.3f} m, scaled by {adapted.factor:.4f} "
            f"to {adapted.target:.3f} m"
        )
    _one_thread_per_window()
    report = evaluate(
        samples, grouper, progress=progress, box_source=args.boxes, data=args.data, model=args.model
    )
    print(report.format_table())
    seen = trained_on(args.model, spec)
    if seen:
        print(
            f"in-sample: {args.model} was trained or validated on {', '.join(seen)} (its checkpoint's provenance); "
            "figures on scenes a model never saw: docs/detector.md, benchmarks/sim_to_real.py"
        )
    if args.toolkit_dir:
        gt_path, det_path = report.toolkit.write(
            args.toolkit_dir
        )  # the files the printed AP was computed on
        print(f"wrote {gt_path} and {det_path}", file=sys.stderr)
    if json_path is not None:
        record = report.as_dict()
        if adapted is not None:
            record["spacing"] = adapted.as_dict()
        if seen:
            record["in_sample"] = seen
        atomic_write_text(json_path, json.dumps(record, indent=2, allow_nan=False) + "\n")
        print(f"wrote {json_path}", file=sys.stderr)
    return 0
