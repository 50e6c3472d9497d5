"""``simcrowd render SCENARIO|DIR --out file.gif|png``: draw a scenario or a run top-down.

With a scenario file, it is simulated first (``--seed``, ``--duration``, default 20 s);
with a run folder (from ``simcrowd run``) its ``states.csv`` is drawn. A ``.png`` gets one
frame (``--time``, default the last), a ``.gif`` the frames between ``--start`` and the end,
subsampled to ``--gif-fps``.
"""

from __future__ import annotations

from pathlib import Path

from ..cli import UserError


def add_arguments(parser) -> None:
    parser.add_argument("source", help="scenario YAML file or run folder")
    parser.add_argument("--out", required=True, help="output .gif or .png")
    parser.add_argument("--seed", type=int, default=None, help="seed when simulating a scenario")
    parser.add_argument("--duration", type=float, default=20.0, help="seconds to simulate a scenario (default 20)")
    parser.add_argument("--time", type=float, default=None, help="PNG: the time (s) to draw (default: the last frame)")
    parser.add_argument("--start", type=float, default=0.0, help="GIF: first time (s) to draw")
    parser.add_argument("--gif-fps", type=float, default=5.0, help="GIF frame rate (default 5)")
    parser.add_argument("--width", type=int, default=900, help="image width in pixels")


def run(args) -> int:
    from ..io import read_states
    from ..render import render
    from .run import load_or_fail

    out = Path(args.out)
    if out.suffix.lower() not in (".gif", ".png"):
        raise UserError(f"--out {out}: expected a .gif or .png file name")
    if args.width < 100:
        raise UserError(f"--width: expected at least 100 pixels, got {args.width}")
    if not args.gif_fps > 0:
        raise UserError(f"--gif-fps: expected a positive number, got {args.gif_fps}")
    src = Path(args.source)
    if src.is_dir():
        if not (src / "states.csv").exists() or not (src / "scenario.yaml").exists():
            raise UserError(f"{src}: not a run folder (expected states.csv and scenario.yaml from 'simcrowd run')")
        scenario = load_or_fail(str(src / "scenario.yaml"))
        try:
            frames = read_states(src)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    else:
        from ..simulation import Simulation

        scenario = load_or_fail(args.source)
        if not args.duration > 0:
            raise UserError(f"--duration: expected a positive number of seconds, got {args.duration}")
        frames = list(Simulation(scenario, args.seed).frames(args.duration))
    if not frames:
        raise UserError(f"{src}: no frames to draw")
    if out.suffix.lower() == ".png":
        if args.time is not None:
            k = min(range(len(frames)), key=lambda i: abs(frames[i].time - args.time))
            frames = frames[: k + 1]
        render(frames, scenario, out, width=args.width)
    else:
        step = max(1, int(round(scenario.fps / args.gif_fps)))
        chosen = [f for f in frames if f.time >= args.start - 1e-9][::step]
        if not chosen:
            raise UserError(f"--start {args.start:g}: after the last frame ({frames[-1].time:g} s)")
        render(chosen, scenario, out, fps=scenario.fps / step, width=args.width)
    print(f"simcrowd render: {out}")
    return 0
