import filecmp
from pathlib import Path

import numpy as np
import pytest

from simcrowd.cli import main
from simcrowd.crowd.simulation import simulate
from simcrowd.datasets.io import read_run, read_states, write_run
from simcrowd.errors import RunFolderError
from simcrowd.render import render
from simcrowd.scenario import load_scenario, open_scenario

ROOT = Path(__file__).parents[2]


def _run(tmp, name, seed, dur="8"):
    out = tmp / f"{name}_{seed}"
    assert (
        main(
            [
                "run",
                str(ROOT / "simcrowd" / "scenarios" / f"{name}.yaml"),
                "--seed",
                str(seed),
                "--duration",
                dur,
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    return out


def test_same_seed_same_files_bit_for_bit(tmp_path):
    a, b = _run(tmp_path / "a", "plaza", 4), _run(tmp_path / "b", "plaza", 4)
    names = ["states.csv", "obsmat.txt", "groups.txt", "export_ids.csv", "run.json"]
    assert all(filecmp.cmp(a / n, b / n, shallow=False) for n in names)
    c = _run(tmp_path / "c", "plaza", 5)
    assert not filecmp.cmp(a / "states.csv", c / "states.csv", shallow=False)
    # run.json names the versions that made the folder.
    import json

    import pymunk

    software = json.loads((a / "run.json").read_text())["software"]
    assert software["pymunk"] == pymunk.version and software["numpy"] == np.__version__


def test_states_read_back_and_render(tmp_path):
    out = _run(tmp_path, "campus", 1, "4")
    frames = read_states(out)
    assert len(frames) == 61 and frames[-1].robot is not None
    assert frames[10].position.shape == (frames[10].n, 2)
    png = render(frames, load_scenario(out / "scenario.yaml"), tmp_path / "f.png", width=400)
    from PIL import Image

    img = Image.open(png)
    assert img.size[0] == 400 and len(img.convert("RGB").getcolors(1 << 20)) > 10
    assert main(["render", str(out), "--out", str(tmp_path / "f.gif")]) == 0
    assert main(["render", str(out), "--out", str(tmp_path / "f.txt")]) == 2


def test_eth_ucy_export_round_trip(tmp_path):
    biwi = pytest.importorskip("groupdet.datasets.biwi")
    out = _run(tmp_path, "plaza", 2, "40")
    biwi.read_obsmat(out / "obsmat.txt")
    groups = biwi.read_groups(out / "groups.txt")
    ids = np.loadtxt(out / "export_ids.csv", delimiter=",", skiprows=1, dtype=np.int64, ndmin=2)
    group_of = {int(e): int(g) for e, _, g, _, _ in ids}
    # every line is one simulated group, and every labelled segment is on its group's line
    for line in groups:
        assert len({group_of[i] for i in line}) == 1 and group_of[line[0]] >= 0
    assert sum(len(line) for line in groups) == sum(1 for g in group_of.values() if g >= 0)
    frames = read_states(out)
    f = next(fr for fr in frames if abs(fr.time - 20.0) < 1e-6)
    rows = np.loadtxt(out / "obsmat.txt")
    at = rows[rows[:, 0] == 500]  # 20 s at 25 video frames per second
    assert len(at) == f.n and np.allclose(np.sort(at[:, 2]), np.sort(f.position[:, 0]), atol=1e-5)
    samples = biwi.load_biwi(out, mode="world")
    assert len(samples) > 0


def test_run_folder_write_and_read_round_trip(tmp_path):
    sc = open_scenario("campus")
    meta = write_run(tmp_path / "r", sc, seed=7, duration=2.0)
    assert meta["seed"] == 7 and meta["frames"] == 31 and meta["scenario"] == sc.name
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == [
        "export_ids.csv",
        "groups.txt",
        "obsmat.txt",
        "robot.csv",
        "run.json",
        "scenario.yaml",
        "states.csv",
    ]
    run = read_run(tmp_path / "r")
    assert run.seed == 7 and run.scenario.name == sc.name and len(run.frames) == 31
    want = list(simulate(sc, seed=7, duration=2.0))
    for got, ref in zip(run.frames, want):
        assert (
            got.frame == ref.frame
            and got.ids.tolist() == ref.ids.tolist()
            and got.group.tolist() == ref.group.tolist()
        )
        np.testing.assert_allclose(got.position, ref.position, atol=5e-5)
        assert got.robot is not None and abs(got.robot.x - ref.robot.x) < 5e-5


def test_read_run_names_what_is_wrong(tmp_path):
    with pytest.raises(RunFolderError, match="not a run folder"):
        read_run(tmp_path)
    write_run(tmp_path / "r", open_scenario("plaza"), seed=1, duration=0.5)
    (tmp_path / "r" / "states.csv").write_text("time,frame\n")
    with pytest.raises(RunFolderError, match=r"states\.csv:1: expected the header"):
        read_run(tmp_path / "r")


def test_a_rerun_removes_the_temporary_files_a_killed_run_left(tmp_path):
    """kill -9 in the middle of writing states.csv leaves its temporary file; a rerun into
    the same --out removes it (and only the temporary files of the run's own names)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    code = "import sys; from simcrowd.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "run", "campus", "--out", str(out), "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    t0 = time.monotonic()
    while not [p for p in out.glob(".states.csv.*.tmp") if p.stat().st_size > 0]:
        assert proc.poll() is None and time.monotonic() - t0 < 60
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    left = list(out.glob(".states.csv.*.tmp"))
    assert left
    mine = out / ".notes.txt.abcd1234.tmp"  # not a name the run writes: kept
    mine.write_text("mine")
    assert main(["run", "campus", "--duration", "2", "--out", str(out), "--no-progress"]) == 0
    assert sorted(p.name for p in out.glob(".*")) == [mine.name]
    assert (out / "states.csv").is_file()


@pytest.mark.parametrize("seed", range(4))
def test_the_in_memory_export_rows_are_its_text_parsed_back(seed):
    from simcrowd.crowd.state import FrameState
    from simcrowd.datasets.io import EthUcyWriter

    rng = np.random.default_rng(seed)
    writer = EthUcyWriter(None, 15)
    if seed == 3:
        writer._next = 10**7 - 2  # export ids past 7 digits: their text rounds them
    for f in range(0, 60, 6):
        n = int(rng.integers(0, 12))
        scale = 10.0 ** rng.integers(-9, 9, (n, 1))
        writer.write(
            FrameState(
                frame=f,
                time=f / 15,
                ids=rng.choice(20, n, replace=False),
                position=rng.normal(0, 1, (n, 2)) * scale,
                velocity=np.where(rng.random((n, 2)) < 0.2, -0.0, rng.normal(0, 1, (n, 2))),
                heading=np.zeros(n),
                radius=np.full(n, 0.25),
                height=np.full(n, 1.7),
                group=rng.integers(-1, 3, n),
            )
        )
    want = np.array("".join(writer.obsmat_lines()).split(), dtype=np.float64).reshape(-1, 8)
    assert writer.obsmat_rows().tobytes() == want.tobytes()
