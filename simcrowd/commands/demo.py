"""``simcrowd demo``: simulate, sense, detect groups and score, in one command.

Simulates the campus walkway scenario (a robot driving among students walking alone and in
groups; ``simcrowd demo SCENARIO`` for another, a file or a shipped scenario's name), senses it with the JRDB-like panorama and noise,
detects groups with the shipped model (``pretrained``) and the ``baseline:giou`` baseline,
prints their JRDB-Act scores side by side (ground-truth boxes and the noisy tracker's
boxes as input) and writes the camera view with the predicted groups as a GIF
(``--out``, default ``simcrowd-demo.gif``). Takes well under a minute.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..errors import SimcrowdError
from ..sensors.config import PRESETS

BASELINE = "baseline:giou"
MODEL = "pretrained"
DEFAULT_SCENARIO = "campus"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help=f"scenario file or shipped scenario name (default {DEFAULT_SCENARIO}, the campus walkway)",
    )
    parser.add_argument(
        "--scenario",
        dest="scenario_option",
        default=None,
        metavar="SCENARIO",
        help="the same, as an option",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the world and the sensor noise (default 0)"
    )
    parser.add_argument(
        "--duration", type=float, default=40.0, help="seconds to simulate (default 40)"
    )
    parser.add_argument(
        "--noise",
        choices=sorted(PRESETS),
        default="jrdb-like",
        help="noise preset (default jrdb-like)",
    )
    parser.add_argument(
        "--out",
        default="simcrowd-demo.gif",
        help="camera view with predicted groups (.gif or .png)",
    )
    parser.add_argument(
        "--model",
        default=MODEL,
        help=f"the model to compare with {BASELINE}: pretrained, a checkpoint, baseline:NAME or MODULE:CLASS of your own (default {MODEL})",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _load_models(spec: str) -> list[tuple[str, object]]:
    from groupdet.errors import GroupdetError
    from groupdet.registry import load_grouper

    try:
        models = [(spec, load_grouper(spec))]
    except (GroupdetError, FileNotFoundError, ImportError) as exc:
        # a model that cannot be loaded is an input error, as for groupdet eval (before any work)
        raise SimcrowdError(f"--model: {exc}") from None
    models.append((BASELINE, load_grouper(BASELINE)))
    return models


def _fmt(v) -> str:
    return "    -" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:5.1f}"


def run(args: argparse.Namespace) -> int:
    import time

    from groupdet.evaluate import evaluate
    from groupdet.fileio import check_output_file

    from ..datasets.record import simulate_and_sense
    from ..render.camera import iter_camera_frames, save_frames
    from ..scenario import open_scenario
    from ..sensors import recording_samples

    t0 = time.perf_counter()
    if args.seed < 0:
        raise SimcrowdError(f"--seed: expected a non-negative integer, got {args.seed}")
    out = Path(args.out)
    if out.suffix.lower() not in (".gif", ".png"):
        raise SimcrowdError(f"--out {out}: expected a .gif or .png file name")
    check_output_file(out, "--out")
    if not args.duration >= 3:
        raise SimcrowdError(
            f"--duration: expected at least 3 seconds (one key frame needs 2 s of tracks), got {args.duration}"
        )
    if args.scenario is not None and args.scenario_option is not None:
        raise SimcrowdError(
            f"two scenarios given ({args.scenario} and --scenario {args.scenario_option}); give one"
        )
    spec = next(
        (s for s in (args.scenario, args.scenario_option) if s is not None), DEFAULT_SCENARIO
    )
    scenario = open_scenario(spec)
    progress = not args.no_progress
    models = _load_models(args.model)

    sensed = simulate_and_sense(
        scenario, args.seed, args.duration, noise=args.noise, progress=progress
    )
    states, rec = sensed.states, sensed.recording
    name = rec.sequence
    samples = {b: recording_samples(rec, b) for b in ("gt", "detections")}
    print(
        f"{scenario.name} (seed {args.seed}): {len(states)} frames, {sum(s.n for s in states) / len(states):.1f} people on average, "
        f"{len(samples['gt'])} key frames; sensor noise {rec.config.noise.name}"
    )
    reports = {}
    for spec, grouper in models:
        for b, ss in samples.items():
            reports[spec, b] = evaluate(
                ss, grouper, progress=False, box_source=b, data=name, model=spec
            )
    print()
    keys = ("G1", "G2", "G3", "G4", "G5+", "mAP")
    width = max(len(spec) for spec, _ in models)
    rows = [
        (f"{spec:>{width}} / {what:<18}", reports[spec, b].jrdb)
        for b, what in (("gt", "ground-truth boxes"), ("detections", "noisy tracks"))
        for spec, _ in models
    ]
    print(f"{'JRDB-Act AP (%)':<{len(rows[0][0])}} " + " ".join(f"{k:>5}" for k in keys))
    for head, j in rows:
        print(head + " " + " ".join(_fmt(j[k]) for k in keys))
    if any(
        j[k] is None or (isinstance(j[k], float) and math.isnan(j[k]))
        for _, j in rows
        for k in keys
    ):
        print("-: no ground-truth person in a group of that size (the bin is left out of the mAP)")
    # The camera view at the key frames, with the first model's groups on the noisy tracks.
    spec = models[0][0]
    predicted = {
        kf.key_frame: dict(zip(kf.person_ids.tolist(), kf.groups.tolist()))
        for kf in reports[spec, "detections"].detections
    }
    frames = sorted(predicted)
    if out.suffix.lower() == ".png":
        frames = frames[len(frames) // 2 : len(frames) // 2 + 1]
    images = iter_camera_frames(
        rec,
        frames,
        predicted=predicted,
        title=f"{scenario.name}: {spec} groups (bands), GT groups (outlines)",
    )
    try:
        save_frames(images, out, fps=3.0)
    except OSError as exc:
        raise SimcrowdError(f"--out {out}: {exc.strerror or exc}") from None
    print(f"\nwrote {out} ({len(frames)} frames) in {time.perf_counter() - t0:.1f} s")
    return 0
