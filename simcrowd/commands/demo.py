"""``simcrowd demo``: simulate, sense, detect groups and score, in one command.

Simulates the campus walkway scenario (a robot driving among students walking alone and in
groups; ``--scenario`` for another), senses it with the JRDB-like panorama and noise,
detects groups with the shipped model (``pretrained``) and the ``baseline:giou`` baseline,
prints their JRDB-Act scores side by side (ground-truth boxes and the noisy tracker's
boxes as input) and writes the camera view with the predicted groups as a GIF
(``--out``, default ``simcrowd-demo.gif``). Takes well under a minute.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..cli import UserError

BASELINE = "baseline:giou"
MODEL = "pretrained"


def _default_scenario() -> Path | None:
    here = Path(__file__).resolve().parents[1]
    for candidate in (here / "scenarios" / "campus.yaml", here.parent / "scenarios" / "campus.yaml"):
        if candidate.is_file():
            return candidate
    return None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default=None, help="scenario file (default: the campus walkway scenario)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the world and the sensor noise (default 0)")
    parser.add_argument("--duration", type=float, default=40.0, help="seconds to simulate (default 40)")
    parser.add_argument("--noise", default="jrdb-like", help="noise preset: clean, jrdb-like (default), harsh")
    parser.add_argument("--out", default="simcrowd-demo.gif", help="camera view with predicted groups (.gif or .png)")
    parser.add_argument("--model", default=MODEL, help=f"the learned model to compare with {BASELINE} (default {MODEL})")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _load_models(spec: str) -> list[tuple[str, object]]:
    from groupdet.errors import GroupdetError
    from groupdet.models import load_grouper

    models = []
    try:
        models.append((spec, load_grouper(spec)))
    except (GroupdetError, FileNotFoundError, ImportError) as exc:
        print(f"simcrowd demo: note: model {spec!r} is not available ({exc}); showing the baseline only", file=sys.stderr)
    models.append((BASELINE, load_grouper(BASELINE)))
    return models


def _fmt(v) -> str:
    return "    -" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:5.1f}"


def run(args: argparse.Namespace) -> int:
    import time

    from groupdet.evaluate import evaluate

    from ..generate import GenerateError, open_scenario, sequence_name
    from ..scenario import ScenarioError
    from ..sensors import recording_samples, sense, sensor_rng
    from ..sensors.noise import ConfigError
    from ..sensors.render import render_camera_frames, save_frames
    from ..simulation import simulate

    t0 = time.perf_counter()
    out = Path(args.out)
    if out.suffix.lower() not in (".gif", ".png"):
        raise UserError(f"--out {out}: expected a .gif or .png file name")
    if not args.duration >= 3:
        raise UserError(f"--duration: expected at least 3 seconds (one key frame needs 2 s of tracks), got {args.duration}")
    path = Path(args.scenario) if args.scenario is not None else _default_scenario()
    if path is None:
        raise UserError("no default scenario found (scenarios/campus.yaml); pass --scenario FILE")
    try:
        source, scenario = open_scenario(path, noise=args.noise)
    except (ScenarioError, ConfigError, GenerateError) as exc:
        raise UserError(str(exc)) from None
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    progress = not args.no_progress
    models = _load_models(args.model)

    states = list(simulate(scenario, seed=args.seed, duration=args.duration, progress=progress))
    name = sequence_name(source.name, args.seed)
    rec = sense(states, source.sensor, sensor_rng(args.seed), sequence=name, fps=float(scenario.fps))
    samples = {b: recording_samples(rec, b) for b in ("gt", "detections")}
    print(
        f"{source.name} (seed {args.seed}): {len(states)} frames, {sum(s.n for s in states) / len(states):.1f} people on average, "
        f"{len(samples['gt'])} key frames; sensor noise {source.sensor.noise.name}"
    )
    reports = {}
    for spec, grouper in models:
        for b, ss in samples.items():
            reports[spec, b] = evaluate(ss, grouper, progress=False, boxes=b, data=name, model=spec)
    print()
    print("JRDB-Act AP (%)                 G1    G2    G3    G4   G5+   mAP")
    for b, what in (("gt", "ground-truth boxes"), ("detections", "noisy tracks")):
        for spec, _ in models:
            j = reports[spec, b].jrdb
            cells = " ".join(_fmt(j[k]) for k in ("G1", "G2", "G3", "G4", "G5+", "mAP"))
            print(f"{spec:>15} / {what:<18}{cells}")
    # The camera view at the key frames, with the first model's groups on the noisy tracks.
    spec = models[0][0]
    predicted = {kf.key_frame: dict(zip(kf.person_ids.tolist(), kf.groups.tolist())) for kf in reports[spec, "detections"].detections}
    frames = sorted(predicted)
    if out.suffix.lower() == ".png":
        frames = frames[len(frames) // 2 : len(frames) // 2 + 1]
    images = render_camera_frames(rec, frames, predicted=predicted, title=f"{source.name}: {spec} groups (bands), GT groups (outlines)")
    try:
        save_frames(images, out, fps=3.0)
    except OSError as exc:
        raise UserError(f"--out {out}: {exc.strerror or exc}") from None
    print(f"\nwrote {out} ({len(images)} frames) in {time.perf_counter() - t0:.1f} s")
    return 0
