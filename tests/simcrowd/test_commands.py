"""Command-line behaviour shared by the sub-commands: ``render --camera`` and finding a
shipped scenario by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from simcrowd.cli import main
from simcrowd.render import group_colour
from simcrowd.scenario import (
    SCENARIOS_DIR,
    ScenarioNotFoundError,
    available_scenarios,
    resolve_scenario,
)

# A robot standing at (4, 5) facing +x, a standing pair 4 m ahead of it; no sinks at all.
VIEW = """name: view
duration: 3
world: {bounds: [0, 0, 16, 10]}
formations:
  - {name: pair, center: [8, 5], size: 2, idle: 0}
robot: {path: [[4, 5], [5, 5]], speed: 0}
sensor:
  noise: clean
"""


@pytest.fixture()
def view(tmp_path: Path) -> Path:
    p = tmp_path / "view.yaml"
    p.write_text(VIEW)
    return p


def _columns(px: np.ndarray, colour) -> np.ndarray:
    return np.flatnonzero(np.all(px == np.array(colour), axis=2).any(axis=0))


def test_render_camera_draws_the_pair_ahead_in_its_group_colour_with_detections(view, tmp_path):
    out = tmp_path / "v.png"
    assert main(["render", str(view), "--camera", "--duration", "1", "--out", str(out)]) == 0
    px = np.asarray(Image.open(out).convert("RGB"))
    assert px.shape == (192, 1504, 3)  # the 3760 x 480 panorama at scale 0.4
    # The pair (group 0, 4 m ahead, members 0.55 m either side of the axis) is drawn near
    # the forward column 752, and nothing else has its colour.
    cols = _columns(px, group_colour(0))
    assert cols.size and 752 - 80 < cols.min() < 752 < cols.max() < 752 + 80
    # Clean noise: both are detected; the white detection boxes sit on the same columns
    # (below the title strip).
    white = _columns(px[20:], (255, 255, 255))
    assert white.size and abs(white.min() - cols.min()) <= 2 and abs(white.max() - cols.max()) <= 2
    # A GIF has one image per drawn frame; --scale changes the size.
    gif = tmp_path / "v.gif"
    assert (
        main(
            [
                "render",
                str(view),
                "--camera",
                "--duration",
                "2",
                "--gif-fps",
                "5",
                "--scale",
                "0.2",
                "--out",
                str(gif),
            ]
        )
        == 0
    )
    im = Image.open(gif)
    assert im.size == (752, 96) and im.n_frames == 11  # frames 0, 3, ..., 30 of 0-2 s at 15 fps


def test_render_camera_noise_option_and_errors(view, tmp_path, capsys):
    clean, harsh = tmp_path / "c.png", tmp_path / "h.png"
    assert (
        main(
            ["render", str(view), "--camera", "--duration", "2", "--seed", "3", "--out", str(clean)]
        )
        == 0
    )
    assert (
        main(
            [
                "render",
                str(view),
                "--camera",
                "--duration",
                "2",
                "--seed",
                "3",
                "--noise",
                "harsh",
                "--out",
                str(harsh),
            ]
        )
        == 0
    )
    assert not np.array_equal(np.asarray(Image.open(clean)), np.asarray(Image.open(harsh)))
    capsys.readouterr()
    bad = tmp_path / "bad"
    bad.mkdir()
    assert main(["render", str(view), "--noise", "harsh", "--out", str(bad / "x.png")]) == 2
    assert "add --camera" in capsys.readouterr().err
    assert main(["render", str(view), "--camera", "--scale", "0", "--out", str(bad / "x.png")]) == 2
    assert main(["render", str(view), "--camera", "--out", str(bad / "x.jpg")]) == 2
    assert not list(bad.iterdir())


def test_shipped_scenarios_are_found_by_name():
    known = available_scenarios()
    assert {"campus", "plaza", "corridor"} <= set(known)
    assert resolve_scenario("campus") == SCENARIOS_DIR / "campus.yaml"
    assert (
        resolve_scenario(SCENARIOS_DIR / "plaza.yaml") == SCENARIOS_DIR / "plaza.yaml"
    )  # a path as given
    with pytest.raises(
        ScenarioNotFoundError,
        match=r"campsu: no such file or shipped scenario; did you mean 'campus'\? shipped scenarios: .*plaza",
    ):
        resolve_scenario("campsu")
    with pytest.raises(ScenarioNotFoundError, match=r"^nowhere/campus\.yaml: no such file$"):
        resolve_scenario("nowhere/campus.yaml")


def test_commands_take_a_scenario_name_and_list_the_shipped_ones_for_an_unknown_one(
    tmp_path, capsys
):
    assert main(["validate", "campus", "queue"]) == 0
    assert "campus: ok (campus:" in capsys.readouterr().out
    out = tmp_path / "run"
    assert main(["run", "corridor", "--duration", "0.4", "--out", str(out), "--no-progress"]) == 0
    assert (out / "scenario.yaml").read_bytes() == (SCENARIOS_DIR / "corridor.yaml").read_bytes()
    capsys.readouterr()
    for argv in (
        ["run", "campsu", "--out", str(tmp_path / "r2")],
        ["validate", "campsu"],
        ["render", "campsu", "--out", str(tmp_path / "x.png")],
        ["generate", "campsu", "--out", str(tmp_path / "g")],
        ["demo", "campsu", "--out", str(tmp_path / "d.png")],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert (
            err.count("\n") == 0
            and "did you mean 'campus'?" in err
            and "shipped scenarios: bottleneck, cafe, campus" in err
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_render_time_outside_the_frames_is_an_error_before_drawing(tmp_path, capsys):
    out = tmp_path / "view.png"
    # a scenario: checked against --duration before anything is simulated
    assert main(["render", "plaza", "--duration", "4", "--time", "500", "--out", str(out)]) == 2
    assert "--time 500: outside the 4 s simulated" in capsys.readouterr().err
    run = tmp_path / "run"
    assert main(["run", "plaza", "--duration", "3", "--out", str(run), "--no-progress"]) == 0
    # a run folder: checked against its frames (it used to draw the last frame silently)
    assert main(["render", str(run), "--time", "50", "--out", str(out)]) == 2
    assert "outside the frames drawn (0 to 3 s)" in capsys.readouterr().err
    assert not out.exists()
    assert main(["render", str(run), "--time", "2", "--out", str(out)]) == 0 and out.is_file()
