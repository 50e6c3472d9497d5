"""``simcrowd render SCENARIO|DIR --out file.gif|png [--camera]``: draw a scenario or a run.

``SCENARIO`` is a YAML file or a shipped scenario's name (``campus``); it is simulated first
(``--seed``, ``--duration``, default 20 s). A run folder (from ``simcrowd run``) has its
``states.csv`` drawn. A ``.png`` gets one frame (``--time``, default the last), a ``.gif``
the frames between ``--start`` and the end, subsampled to ``--gif-fps``: drawn and written
one at a time (memory does not grow with their number), with a progress bar on stderr when
it is a terminal (``--no-progress``: none).

Top-down by default: walls grey, groups in colours. With ``--camera`` the scenario's sensor
(its ``sensor:`` section; ``--noise PRESET`` replaces the noise preset) senses the frames
and the camera view is drawn: every person's box outlined in their group's colour (dashed
when severely occluded), the noisy tracker's boxes in white with their track ids: what a
group detector gets to see.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SimcrowdError
from ..sensors.config import PRESETS


def add_arguments(parser) -> None:
    parser.add_argument(
        "source", help="scenario YAML file, shipped scenario name (campus, ...) or run folder"
    )
    parser.add_argument("--out", required=True, help="output .gif or .png")
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the world (scenario) and of the sensor noise (default: the scenario's / the run's)",
    )
    parser.add_argument(
        "--duration", type=float, default=20.0, help="seconds to simulate a scenario (default 20)"
    )
    parser.add_argument(
        "--time",
        type=float,
        default=None,
        help="PNG: the time (s) to draw (default: the last frame)",
    )
    parser.add_argument("--start", type=float, default=0.0, help="GIF: first time (s) to draw")
    parser.add_argument("--gif-fps", type=float, default=5.0, help="GIF frame rate (default 5)")
    parser.add_argument(
        "--width", type=int, default=900, help="top-down image width in pixels (default 900)"
    )
    parser.add_argument(
        "--camera",
        action="store_true",
        help="draw the camera view with ground-truth and noisy boxes instead of the top-down view",
    )
    parser.add_argument(
        "--noise",
        choices=sorted(PRESETS),
        default=None,
        help="--camera: noise preset (default: the scenario's sensor.noise, else clean)",
    )
    parser.add_argument(
        "--scale",
        type=float,
        default=0.4,
        help="--camera: image scale (default 0.4: the 3760 x 480 panorama at 1504 x 192)",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=None,
        help="GIF: threads computing the frames' palettes ahead of the writer (default: the CPU cores, at most 4; the file does not depend on it)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _pick(frames: list, args, fps: float) -> tuple[list[int], float]:
    """Indices into ``frames`` to draw and the GIF frame rate."""
    if args.out.lower().endswith(".png"):
        if args.time is None:
            return [len(frames) - 1], fps
        first, last = frames[0].time, frames[-1].time
        if not first - 0.5 / fps <= args.time <= last + 0.5 / fps:
            raise SimcrowdError(
                f"--time {args.time:g}: outside the frames drawn ({first:g} to {last:g} s)"
            )
        return [min(range(len(frames)), key=lambda i: abs(frames[i].time - args.time))], fps
    step = max(1, int(round(fps / args.gif_fps)))
    chosen = [i for i, f in enumerate(frames) if f.time >= args.start - 1e-9][::step]
    if not chosen:
        raise SimcrowdError(f"--start {args.start:g}: after the last frame ({frames[-1].time:g} s)")
    return chosen, fps / step


def run(args) -> int:
    from groupdet.fileio import check_output_file

    from ..datasets.io import read_run
    from ..datasets.record import sense_frames, simulate_and_sense
    from ..render.camera import iter_camera_frames, save_frames
    from ..render.topdown import render
    from ..scenario import open_scenario

    out = Path(args.out)
    if out.suffix.lower() not in (".gif", ".png"):
        raise SimcrowdError(f"--out {out}: expected a .gif or .png file name")
    check_output_file(out, "--out")
    if args.width < 100:
        raise SimcrowdError(f"--width: expected at least 100 pixels, got {args.width}")
    if not args.gif_fps > 0:
        raise SimcrowdError(f"--gif-fps: expected a positive number, got {args.gif_fps}")
    if not 0.05 <= args.scale <= 2:
        raise SimcrowdError(f"--scale: expected a number in [0.05, 2], got {args.scale}")
    if args.threads is not None and args.threads < 1:
        raise SimcrowdError(f"--threads: expected a positive integer, got {args.threads}")
    if args.seed is not None and args.seed < 0:
        raise SimcrowdError(f"--seed: expected a non-negative integer, got {args.seed}")
    if not args.camera and (args.noise is not None or args.scale != 0.4):
        raise SimcrowdError("--noise and --scale draw the camera view: add --camera")
    progress = not args.no_progress
    src = Path(args.source)
    rec = None
    if src.is_dir():
        run_folder = read_run(src)
        scenario, frames = run_folder.scenario, run_folder.frames
        seed = run_folder.seed if args.seed is None else args.seed
        if args.camera and frames:
            rec = sense_frames(frames, scenario, seed, scenario.sensor.with_noise(args.noise))
    else:
        from ..crowd.simulation import Simulation

        scenario = open_scenario(args.source)
        if not args.duration > 0:
            raise SimcrowdError(
                f"--duration: expected a positive number of seconds, got {args.duration}"
            )
        for name, t in (("--time", args.time), ("--start", args.start)):
            if t is not None and not 0 <= t <= args.duration:
                raise SimcrowdError(
                    f"{name} {t:g}: outside the {args.duration:g} s simulated (--duration)"
                )
        if args.camera:
            # Sense every frame (the tracker's ids and gaps depend on the history), draw the chosen.
            sensed = simulate_and_sense(
                scenario, args.seed, args.duration, noise=args.noise, progress=progress
            )
            seed, frames, rec = sensed.seed, sensed.states, sensed.recording
        else:
            sim = Simulation(scenario, args.seed)
            seed, frames = sim.seed, list(sim.frames(args.duration, progress))
    if not frames:
        raise SimcrowdError(f"{src}: no frames to draw")
    chosen, gif_fps = _pick(frames, args, float(scenario.fps))
    if rec is not None:
        title = f"{scenario.name}, seed {seed}, {rec.config.noise.name} noise: ground-truth boxes by group (dashed: occluded), tracks white"
        images = iter_camera_frames(
            rec, [frames[i].frame for i in chosen], scale=args.scale, title=title
        )
        try:
            save_frames(
                images, out, fps=gif_fps, progress=progress, total=len(chosen), threads=args.threads
            )
        except OSError as exc:
            raise SimcrowdError(f"--out {out}: {exc.strerror or exc}") from None
    elif out.suffix.lower() == ".png":
        # The top-down PNG draws the last frame given (earlier ones give the walkers' tails).
        render(frames[: chosen[0] + 1], scenario, out, width=args.width)
    else:
        render(
            [frames[i] for i in chosen],
            scenario,
            out,
            fps=gif_fps,
            width=args.width,
            progress=progress,
            threads=args.threads,
        )
    print(f"simcrowd render: {out}")
    return 0
