"""Run folders: :func:`write_run` simulates a scenario into one, :func:`read_run` reads it
back. Every file is written atomically (:mod:`groupdet.fileio`: a temporary file renamed
when complete).

A run folder (``simcrowd run``) holds:

``states.csv``
    One row per person per output frame: ``time,frame,person_id,x,y,vx,vy,heading,group_id,radius,height``
    (seconds, frame index, id, meters, m/s, radians counter-clockwise from +x, group id or
    -1 alone, meters, meters). Rows grouped by frame, in the world's person order.
``robot.csv``
    With a robot only: ``time,frame,x,y,yaw,vx,vy`` per output frame.
``obsmat.txt``, ``groups.txt``, ``export_ids.csv``
    The ETH/UCY ("BIWI") export, read by :func:`groupdet.datasets.biwi.load_biwi`:
    ``obsmat.txt`` has rows ``frame id pos_x pos_z pos_y v_x v_z v_y`` every 0.4 s, the
    frame column counting 25 fps video frames (step 10, like the real scenes), ``pos_z``
    and ``v_z`` 0. That format has static group labels, so changing memberships are written
    by **splitting tracks**: an export id is one person during one stretch of constant group
    membership, and a new export id starts whenever the person's group changes (joins a
    standing group, leaves it, the group dissolves). ``groups.txt`` then has one line per
    group id that ever existed (with at least two export ids at the sampled times): the
    export ids of its members; people alone are on no line. ``export_ids.csv``
    (``export_id,person_id,group_id,first_frame,last_frame``, video frames) maps export ids
    back to people. World mode needs no homography, so no ``H.txt`` is written.
``scenario.yaml``, ``run.json``
    The scenario as run (a copy of its file) and the run's parameters: ``scenario``
    (name), ``seed``, ``duration`` (simulated seconds), ``fps``, ``dt`` (seconds),
    ``frames``, ``people`` (people spawned), and ``software``, the versions that made it
    (:func:`groupdet.environment.software`: the same seed gives the same folder bit for bit
    with the same versions on one machine).
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterable
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from groupdet.environment import software
from groupdet.fileio import atomic_path, atomic_write_text
from groupdet.tracks import Sample

from ..crowd.state import FrameState, RobotPose
from ..errors import RunFolderError
from ..scenario import Scenario, load_scenario

__all__ = [
    "STATES_HEADER",
    "ROBOT_HEADER",
    "ETH_UCY_STEP_S",
    "VIDEO_FPS",
    "RUN_FILES",
    "StatesWriter",
    "EthUcyWriter",
    "world_samples",
    "write_run",
    "Run",
    "is_run_folder",
    "read_run",
    "read_states",
]

STATES_HEADER = "time,frame,person_id,x,y,vx,vy,heading,group_id,radius,height"
ROBOT_HEADER = "time,frame,x,y,yaw,vx,vy"
ETH_UCY_STEP_S = 0.4  # annotation step of the ETH/UCY scenes
VIDEO_FPS = 25  # the frame column of obsmat.txt counts frames of a 25 fps video
#: The files :func:`write_run` writes.
RUN_FILES = (
    "states.csv",
    "robot.csv",
    "obsmat.txt",
    "groups.txt",
    "export_ids.csv",
    "scenario.yaml",
    "run.json",
)


class StatesWriter:
    """Streams :class:`FrameState` s as ``states.csv`` rows to ``states`` (and ``robot.csv``
    rows to ``robot``), open text files; the headers are written first."""

    def __init__(self, states: TextIO, robot: TextIO | None = None):
        self._states = states
        self._states.write(STATES_HEADER + "\n")
        self._robot = robot
        if self._robot is not None:
            self._robot.write(ROBOT_HEADER + "\n")

    def write(self, s: FrameState) -> None:
        if s.n:
            fmt = ["%.4f", "%d", "%d", "%.4f", "%.4f", "%.4f", "%.4f", "%.4f", "%d", "%.3f", "%.3f"]
            cols = [
                np.full(s.n, s.time),
                np.full(s.n, s.frame),
                s.ids,
                s.position[:, 0],
                s.position[:, 1],
                s.velocity[:, 0],
                s.velocity[:, 1],
                s.heading,
                s.group,
                s.radius,
                s.height,
            ]
            self._states.write(_format_rows(fmt, cols))
        if self._robot is not None and s.robot is not None:
            r = s.robot
            self._robot.write(
                f"{s.time:.4f},{s.frame},{r.x:.4f},{r.y:.4f},{r.yaw:.4f},{r.vx:.4f},{r.vy:.4f}\n"
            )


def _format_rows(fmt: list[str], cols: list[np.ndarray]) -> str:
    line = ",".join(fmt) + "\n"
    return "".join(line % row for row in zip(*[c.tolist() for c in cols]))


class EthUcyWriter:
    """Collects frames every 0.4 s and writes the ETH/UCY export (see the module docstring).

    Args:
        folder: the run folder (None: kept in memory, :func:`world_samples`).
        fps: the output frame rate of the frames it is given (0.4 s must be whole frames).
    """

    def __init__(self, folder: str | Path | None, fps: int):
        self.folder = None if folder is None else Path(folder)
        step = ETH_UCY_STEP_S * fps
        if abs(step - round(step)) > 1e-9:
            raise ValueError(f"fps {fps}: 0.4 s is not a whole number of frames")
        self.every = int(round(step))
        self._rows: list[tuple] = []
        self._current: dict[int, tuple[int, int]] = {}  # person -> (export id, group)
        self._segments: dict[int, list] = {}  # export id -> [person, group, first, last]
        self._next = 1

    def write(self, s: FrameState) -> None:
        if s.frame % self.every:
            return
        video = int(round(s.time * VIDEO_FPS))
        current, segments, rows = self._current, self._segments, self._rows
        for pid, g, (x, y), (vx, vy) in zip(
            s.ids.tolist(), s.group.tolist(), s.position.tolist(), s.velocity.tolist()
        ):
            cur = current.get(pid)
            if cur is None or cur[1] != g:
                cur = (self._next, g)
                self._next += 1
                current[pid] = cur
                segments[cur[0]] = [pid, g, video, video]
            segments[cur[0]][3] = video
            rows.append((video, cur[0], x, y, vx, vy))

    def obsmat_lines(self) -> list[str]:
        """The lines of ``obsmat.txt`` so far (``frame id pos_x pos_z pos_y v_x v_z v_y``)."""
        return [
            f"{f:.6e} {i:.6e} {x:.6e} {0.0:.6e} {y:.6e} {vx:.6e} {0.0:.6e} {vy:.6e}\n"
            for f, i, x, y, vx, vy in self._rows
        ]

    def groups(self) -> list[list[int]]:
        """The lines of ``groups.txt`` so far: per group id that ever existed with at least two
        export ids, its export ids (in the order they started)."""
        by_group: dict[int, list[int]] = {}
        for eid, (_pid, g, _first, _last) in self._segments.items():
            if g >= 0:
                by_group.setdefault(g, []).append(eid)
        return [ids for g, ids in sorted(by_group.items()) if len(ids) >= 2]

    def obsmat_rows(self) -> np.ndarray:
        """``float64[N, 8]``: the rows of ``obsmat.txt`` as reading the file back gives them
        (the numbers parsed from their 7-digit text, so not the simulator's full precision)."""
        # the numbers of obsmat_lines() parsed back: the positions' and velocities' texts
        # (one split and parse of them all), the frame and id columns as they are where their
        # text has every digit (an integer below 10**7), the zero columns zero
        rows = self._rows
        out = np.zeros((len(rows), 8))
        if not rows:
            return out
        text = " ".join([f"{x:.6e} {y:.6e} {vx:.6e} {vy:.6e}" for _, _, x, y, vx, vy in rows])
        out[:, [2, 4, 5, 7]] = np.array(text.split(), dtype=np.float64).reshape(-1, 4)
        out[:, 0:2] = [(f, i) for f, i, *_ in rows]
        if np.abs(out[:, 0:2]).max() >= 1e7:
            text = " ".join([f"{f:.6e} {i:.6e}" for f, i, *_ in rows])
            out[:, 0:2] = np.array(text.split(), dtype=np.float64).reshape(-1, 2)
        return out

    def commit(self) -> None:
        """Write ``obsmat.txt``, ``groups.txt`` and ``export_ids.csv`` into the folder."""
        if self.folder is None:
            raise ValueError(
                "EthUcyWriter(folder=None) keeps the export in memory; it has no folder to write"
            )
        groups = [" ".join(str(e) for e in ids) + "\n" for ids in self.groups()]
        ids = ["export_id,person_id,group_id,first_frame,last_frame\n"] + [
            f"{eid},{pid},{g},{first},{last}\n"
            for eid, (pid, g, first, last) in sorted(self._segments.items())
        ]
        atomic_write_text(self.folder / "obsmat.txt", "".join(self.obsmat_lines()))
        atomic_write_text(self.folder / "groups.txt", "".join(groups))
        atomic_write_text(self.folder / "export_ids.csv", "".join(ids))


def world_samples(
    states: Iterable[FrameState], fps: int, sequence: str, key_every: int = 5
) -> list[Sample]:
    """The ETH/UCY-protocol windows of a run's world, in meters, without writing files.

    Exactly the samples :func:`groupdet.datasets.biwi.load_biwi` (``mode="world"``) reads from
    the ETH/UCY export :func:`write_run` writes for the same frames, when the run folder is
    named ``sequence``: the export is built in memory (:class:`EthUcyWriter`, track
    splitting included), its rows parsed as the file would be, and cut into windows by
    :func:`groupdet.datasets.biwi.scene_samples` (0.6 m footprints, 2.5 Hz steps, 15-step
    windows, a key frame every ``key_every`` steps, key frames with nobody skipped).

    Args:
        states: the run's frames in order (``fps`` per second, frame 0 first).
        fps: their frame rate (0.4 s must be a whole number of frames).
        sequence: the windows' sequence name (``simcrowd generate``: ``<scenario>_<seed>``).
        key_every: annotation steps between key frames (5 = 2 s, the protocol's).

    Returns:
        ``list[Sample]`` in key-frame order (empty for a run nobody was ever in); window
        frames count 25 fps video frames, person ids are export ids (``export_ids.csv``).
    """
    from groupdet.datasets.biwi import merge_groups, obsmat_from_rows, scene_samples

    writer = EthUcyWriter(None, fps)
    for s in states:
        writer.write(s)
    rows = writer.obsmat_rows()
    if rows.shape[0] == 0:
        return []
    obs = obsmat_from_rows(rows, f"{sequence} (ETH/UCY export in memory)")
    return scene_samples(
        obs, merge_groups(writer.groups(), obs.ids), sequence, mode="world", key_every=key_every
    )


def _open_atomic(stack: ExitStack, path: Path) -> TextIO:
    """A text file that appears at ``path`` when ``stack`` closes without an error."""
    tmp = stack.enter_context(atomic_path(path))
    return stack.enter_context(open(tmp, "w", encoding="utf-8", newline="\n"))


def scaled_scenario_text(scenario: Scenario) -> str | None:
    """The text of ``scenario``'s file with its top-level ``group_spacing`` set to the
    scenario's, when that differs from the file's (``simcrowd run --group-spacing-scale``), so
    that the ``scenario.yaml`` of a run parses to the scenario that ran; None when the file
    already says so (the run keeps a byte-for-byte copy)."""
    from ..scenario.nodes import compose_yaml
    from ..scenario.parse import parse_scenario, read_text

    text = read_text(scenario.path)
    if parse_scenario(text, str(scenario.path)).group_spacing == scenario.group_spacing:
        return None
    value = repr(scenario.group_spacing)
    root = compose_yaml(text, str(scenario.path), "a scenario mapping")
    for knode, vnode in root.value:  # the file parsed: a mapping with string keys
        if knode.value == "group_spacing":  # the value's own span, from the node's marks
            return text[: vnode.start_mark.index] + value + text[vnode.end_mark.index :]
    return text.rstrip("\n") + f"\ngroup_spacing: {value}  # set by --group-spacing-scale\n"


def write_run(
    folder: str | Path,
    scenario: Scenario,
    seed: int | None = None,
    duration: float | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Simulate ``scenario`` and write the run folder ``folder`` (created if missing; see
    the module docstring). Each file appears only when complete; the temporary files of
    these names that a killed run left in ``folder`` are removed first.

    Args:
        seed: the world's seed (default: the scenario's).
        duration: seconds to simulate (default: the scenario's).
        progress: show the simulator's progress bar.

    Returns:
        The content of ``run.json``.
    """
    from groupdet.workers import remove_temporaries

    from ..crowd.simulation import Simulation

    folder = Path(folder)
    sim = Simulation(scenario, seed)
    folder.mkdir(parents=True, exist_ok=True)
    remove_temporaries(folder, RUN_FILES)
    eth = EthUcyWriter(folder, scenario.fps)
    n_frames = 0
    with ExitStack() as stack:
        states = _open_atomic(stack, folder / "states.csv")
        robot = _open_atomic(stack, folder / "robot.csv") if scenario.robot is not None else None
        writer = StatesWriter(states, robot)
        for frame in sim.frames(duration, progress=progress):
            writer.write(frame)
            eth.write(frame)
            n_frames += 1
    eth.commit()
    scaled = scaled_scenario_text(scenario)
    if scaled is None:
        with atomic_path(folder / "scenario.yaml") as tmp:
            shutil.copyfile(scenario.path, tmp)
    else:
        atomic_write_text(folder / "scenario.yaml", scaled)
    meta = {
        "scenario": scenario.name,
        "seed": sim.seed,
        "duration": sim.time,
        "fps": scenario.fps,
        "dt": scenario.dt,
        "frames": n_frames,
        "people": sim.people.issued,
        "software": software("pymunk", "pyyaml"),
    }
    atomic_write_text(folder / "run.json", json.dumps(meta, indent=2) + "\n")
    return meta


@dataclass(frozen=True, eq=False)
class Run:
    """A run folder read back.

    Attributes:
        folder: where it lies.
        scenario: its ``scenario.yaml``, validated.
        seed: the run's seed (``run.json``; the scenario's when that is missing or unreadable).
        frames: the world's frames from ``states.csv`` (and ``robot.csv``).
    """

    folder: Path
    scenario: Scenario
    seed: int
    frames: list[FrameState]


def is_run_folder(folder: str | Path) -> bool:
    """Whether ``folder`` holds a run (``states.csv`` and ``scenario.yaml``)."""
    folder = Path(folder)
    return (folder / "states.csv").is_file() and (folder / "scenario.yaml").is_file()


def read_run(folder: str | Path) -> Run:
    """Read a run folder written by :func:`write_run`.

    Raises:
        RunFolderError: not a run folder, or a malformed ``states.csv`` / ``robot.csv``.
        ScenarioError: its ``scenario.yaml`` is not a valid scenario.
    """
    folder = Path(folder)
    if not is_run_folder(folder):
        raise RunFolderError(
            f"{folder}: not a run folder (expected states.csv and scenario.yaml from 'simcrowd run')"
        )
    scenario = load_scenario(folder / "scenario.yaml")
    frames = read_states(folder)
    return Run(
        folder=folder, scenario=scenario, seed=_run_seed(folder, scenario.seed), frames=frames
    )


def _run_seed(folder: Path, default: int) -> int:
    try:
        meta = json.loads((folder / "run.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return default
    seed = meta.get("seed") if isinstance(meta, dict) else None
    return seed if isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0 else default


def read_states(folder: str | Path) -> list[FrameState]:
    """Read ``states.csv`` (and ``robot.csv``) of a run folder back into frames.

    Raises:
        RunFolderError: malformed content, naming the file (and the line where known).
    """
    folder = Path(folder)
    path = folder / "states.csv"
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip()
        if header != STATES_HEADER:
            raise RunFolderError(f"{path}:1: expected the header '{STATES_HEADER}', got '{header}'")
        try:
            data = np.loadtxt(fh, delimiter=",", ndmin=2)
        except ValueError as exc:
            raise RunFolderError(f"{path}: {exc}") from None
    if data.size and data.shape[1] != 11:
        raise RunFolderError(f"{path}: expected 11 columns, got {data.shape[1]}")
    robots: dict[int, RobotPose] = {}
    rpath = folder / "robot.csv"
    if rpath.exists():
        try:
            r = np.loadtxt(rpath, delimiter=",", skiprows=1, ndmin=2)
        except ValueError as exc:
            raise RunFolderError(f"{rpath}: {exc}") from None
        if r.size and r.shape[1] != 7:
            raise RunFolderError(f"{rpath}: expected 7 columns, got {r.shape[1]}")
        robots = {int(row[1]): RobotPose(*map(float, row[2:7])) for row in r}
    frames = []
    if data.size == 0:
        return frames
    fidx = data[:, 1].astype(np.int64)
    cuts = np.flatnonzero(np.diff(fidx)) + 1
    times = {}
    for block in np.split(data, cuts):
        f = int(block[0, 1])
        times[f] = float(block[0, 0])
        frames.append(
            FrameState(
                frame=f,
                time=float(block[0, 0]),
                ids=block[:, 2].astype(np.int64),
                position=block[:, 3:5].copy(),
                velocity=block[:, 5:7].copy(),
                heading=block[:, 7].copy(),
                group=block[:, 8].astype(np.int64),
                radius=block[:, 9].copy(),
                height=block[:, 10].copy(),
                robot=robots.get(f),
            )
        )
    return frames
