"""``simcrowd render SCENARIO|DIR --out file.gif|png [--camera]``: draw a scenario or a run.

``SCENARIO`` is a YAML file or a shipped scenario's name (``campus``); it is simulated first
(``--seed``, ``--duration``, default 20 s). A run folder (from ``simcrowd run``) has its
``states.csv`` drawn. A ``.png`` gets one frame (``--time``, default the last), a ``.gif``
the frames between ``--start`` and the end, subsampled to ``--gif-fps``.

Top-down by default: walls grey, groups in colours. With ``--camera`` the scenario's sensor
(its ``sensor:`` section; ``--noise PRESET`` replaces the noise preset) senses the frames
and the camera view is drawn: every person's box outlined in their group's colour (dashed
when severely occluded), the noisy tracker's boxes in white with their track ids: what a
group detector gets to see.
"""

from __future__ import annotations

from pathlib import Path

from ..cli import UserError
from ..sensors.noise import PRESETS


def add_arguments(parser) -> None:
    parser.add_argument("source", help="scenario YAML file, shipped scenario name (campus, ...) or run folder")
    parser.add_argument("--out", required=True, help="output .gif or .png")
    parser.add_argument("--seed", type=int, default=None, help="seed of the world (scenario) and of the sensor noise (default: the scenario's / the run's)")
    parser.add_argument("--duration", type=float, default=20.0, help="seconds to simulate a scenario (default 20)")
    parser.add_argument("--time", type=float, default=None, help="PNG: the time (s) to draw (default: the last frame)")
    parser.add_argument("--start", type=float, default=0.0, help="GIF: first time (s) to draw")
    parser.add_argument("--gif-fps", type=float, default=5.0, help="GIF frame rate (default 5)")
    parser.add_argument("--width", type=int, default=900, help="top-down image width in pixels (default 900)")
    parser.add_argument("--camera", action="store_true", help="draw the camera view with ground-truth and noisy boxes instead of the top-down view")
    parser.add_argument("--noise", choices=sorted(PRESETS), default=None, help="--camera: noise preset (default: the scenario's sensor.noise, else clean)")
    parser.add_argument("--scale", type=float, default=0.4, help="--camera: image scale (default 0.4: the 3760 x 480 panorama at 1504 x 192)")


def _pick(frames: list, args, fps: float) -> tuple[list[int], float]:
    """Indices into ``frames`` to draw and the GIF frame rate."""
    if args.out.lower().endswith(".png"):
        if args.time is None:
            return [len(frames) - 1], fps
        return [min(range(len(frames)), key=lambda i: abs(frames[i].time - args.time))], fps
    step = max(1, int(round(fps / args.gif_fps)))
    chosen = [i for i, f in enumerate(frames) if f.time >= args.start - 1e-9][::step]
    if not chosen:
        raise UserError(f"--start {args.start:g}: after the last frame ({frames[-1].time:g} s)")
    return chosen, fps / step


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
    if not 0.05 <= args.scale <= 2:
        raise UserError(f"--scale: expected a number in [0.05, 2], got {args.scale}")
    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed: expected a non-negative integer, got {args.seed}")
    if not args.camera and (args.noise is not None or args.scale != 0.4):
        raise UserError("--noise and --scale draw the camera view: add --camera")
    src = Path(args.source)
    seed = args.seed
    if src.is_dir():
        if not (src / "states.csv").exists() or not (src / "scenario.yaml").exists():
            raise UserError(f"{src}: not a run folder (expected states.csv and scenario.yaml from 'simcrowd run')")
        scenario = load_or_fail(str(src / "scenario.yaml"))
        try:
            frames = read_states(src)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        if seed is None:
            seed = _run_seed(src, scenario.seed)
    else:
        from ..simulation import Simulation

        scenario = load_or_fail(args.source)
        if not args.duration > 0:
            raise UserError(f"--duration: expected a positive number of seconds, got {args.duration}")
        sim = Simulation(scenario, seed)
        seed = sim.seed
        frames = list(sim.frames(args.duration))
    if not frames:
        raise UserError(f"{src}: no frames to draw")
    chosen, gif_fps = _pick(frames, args, float(scenario.fps))
    if args.camera:
        _render_camera(frames, chosen, scenario, seed, args, out, gif_fps)
    elif out.suffix.lower() == ".png":
        # The top-down PNG draws the last frame given (earlier ones give the walkers' tails).
        render(frames[: chosen[0] + 1], scenario, out, width=args.width)
    else:
        render([frames[i] for i in chosen], scenario, out, fps=gif_fps, width=args.width)
    print(f"simcrowd render: {out}")
    return 0


def _run_seed(folder: Path, default: int) -> int:
    import json

    try:
        meta = json.loads((folder / "run.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return default
    seed = meta.get("seed") if isinstance(meta, dict) else None
    return seed if isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0 else default


def _render_camera(frames: list, chosen: list[int], scenario, seed: int, args, out: Path, gif_fps: float) -> None:
    from ..sensors import sense, sensor_rng
    from ..sensors.noise import ConfigError
    from ..sensors.render import render_camera_frames, save_frames

    try:
        config = scenario.sensor_config(args.noise)
    except ConfigError as exc:
        raise UserError(f"--noise: {exc.message}") from None
    try:
        # Sense every frame (the tracker's ids and gaps depend on the history), draw the chosen.
        rec = sense(frames, config, sensor_rng(seed), sequence=f"{scenario.name}_{seed:04d}", fps=float(scenario.fps))
    except ValueError as exc:  # e.g. a camera mounted on a robot the scenario does not have
        raise UserError(f"{scenario.path}: sensor: {exc}") from None
    title = f"{scenario.name}, seed {seed}, {config.noise.name} noise: ground-truth boxes by group (dashed: occluded), tracks white"
    images = render_camera_frames(rec, [frames[i].frame for i in chosen], scale=args.scale, title=title)
    try:
        save_frames(images, out, fps=gif_fps)
    except OSError as exc:
        raise UserError(f"--out {out}: {exc.strerror or exc}") from None
