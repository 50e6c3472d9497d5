"""simcrowd.datasets.calibrate and ``simcrowd calibrate`` / ``run --group-spacing-scale``: the
member-distance statistic on hand-made windows, the scale's limits, the run folder that
records the scaled spacing, a fit that moves the simulated spacing to the target, and
argument errors before any work."""

from __future__ import annotations

import json

import numpy as np
import pytest

from groupdet.tracks import TrackWindow
from simcrowd.cli import main
from simcrowd.datasets.calibrate import (
    fit_group_spacing,
    member_distances,
    scale_group_spacing,
    simulated_member_distances,
)
from simcrowd.datasets.io import read_run
from simcrowd.errors import SimcrowdError
from simcrowd.scenario import open_scenario, parse_scenario

# Walking pairs crossing an open square for 24 s.
PAIRS = """name: pairs
duration: 24
fps: 5
group_sizes: {2: 1}
world: {bounds: [0, 0, 30, 12]}
sources:
  - {name: w, area: [1, 2, 3, 10], rate: 0.8, initial: 4, route: [e]}
sinks:
  e: [28, 0, 30, 12]
"""


def _window(centres, present, groups):
    """A meters window: ``centres float[n, T, 2]``, 0.6 m boxes."""
    c = np.asarray(centres, float)
    boxes = np.concatenate([c - 0.3, c + 0.3], axis=-1)
    boxes[~np.asarray(present)] = np.nan
    n, T = c.shape[:2]
    return TrackWindow(
        boxes.astype(np.float32),
        np.asarray(present),
        np.arange(n),
        np.arange(T) * 10,
        groups=np.asarray(groups),
        units="meters",
        fps=25.0,
    )


def test_member_distances_average_over_the_frames_both_are_present():
    T = 4
    a = [[0.0, 0.0]] * T
    b = [[1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [0.5, 0.0]]  # absent at frame 2 (3 m there)
    c = [[0.0, 0.4]] * T  # alone (label -1), though closest to a
    d = [[9.0, 0.0]] * T  # the only one of its group in the window
    present = np.ones((4, T), bool)
    present[1, 2] = False
    w = _window([a, b, c, d], present, [0, 0, -1, 1])
    got = member_distances([w])
    assert got.tolist() == pytest.approx([(1.0 + 2.0 + 0.5) / 3])
    # One entry per window and pair; a window without labels adds nothing.
    unlabelled = _window([a, b], np.ones((2, T), bool), [-1, -1])
    assert member_distances([w, unlabelled, w]).tolist() == pytest.approx([got[0], got[0]])
    assert member_distances([]).shape == (0,)


def test_scale_keeps_to_the_accepted_range_and_names_the_file():
    sc = parse_scenario(PAIRS, "pairs.yaml")
    assert scale_group_spacing(sc, 1.0) is sc
    assert scale_group_spacing(sc, 0.8).group_spacing == pytest.approx(0.8)
    for bad, msg in (
        (0.3, "lies outside [0.5, 2.0]"),
        (-1.0, "positive"),
        (float("nan"), "positive"),
    ):
        with pytest.raises(SimcrowdError, match=msg.replace("[", r"\[").replace("]", r"\]")) as exc:
            scale_group_spacing(sc, bad)
        if bad == 0.3:
            assert "pairs.yaml" in str(exc.value)


def test_closer_spacing_brings_simulated_members_closer():
    sc = parse_scenario(PAIRS, "pairs.yaml")
    wide = np.median(simulated_member_distances([sc], [0], 1.2))
    close = np.median(simulated_member_distances([sc], [0], 0.7))
    assert close < wide - 0.1


def test_a_fit_moves_the_simulated_median_to_the_target():
    sc = parse_scenario(PAIRS, "pairs.yaml")
    start = float(np.median(simulated_member_distances([sc], [0], 1.0)))
    target = start - 0.12
    steps = []
    fit = fit_group_spacing(
        target, [sc], [0], steps=4, tolerance=0.01, on_step=lambda *s: steps.append(s)
    )
    assert len(steps) == len(fit.history) >= 2 and fit.history[0][0] == 1.0
    assert fit.history[0][1] == pytest.approx(start)
    assert fit.scale < 1.0 and abs(fit.median - target) < abs(start - target) / 2
    assert fit.median == min(fit.history, key=lambda h: abs(h[1] - target))[1]
    # Same inputs, same fit (every step is a seeded simulation).
    assert fit_group_spacing(target, [sc], [0], steps=4, tolerance=0.01) == fit
    with pytest.raises(SimcrowdError, match="meters > 0"):
        fit_group_spacing(0.0, [sc], [0])


def test_a_fit_to_an_unreachable_target_stops_at_the_smallest_accepted_scale():
    sc = parse_scenario(PAIRS + "group_spacing: 1.5\n", "pairs.yaml")
    fit = fit_group_spacing(0.2, [sc], [0], steps=4)
    # 0.5 / 1.5 rounded up to 4 decimals: 1.5 x 0.3334 is still accepted, and it is not tried twice.
    assert [h[0] for h in fit.history] == [1.0, 0.3334] and fit.scale == 0.3334
    assert scale_group_spacing(sc, fit.scale).group_spacing >= 0.5


def test_run_with_a_scale_records_the_scaled_spacing(tmp_path):
    (tmp_path / "s.yaml").write_text(PAIRS)
    (tmp_path / "t.yaml").write_text(PAIRS + "group_spacing: 1.2\n")
    assert (
        main(
            [
                "run",
                str(tmp_path / "s.yaml"),
                "--seed",
                "1",
                "--duration",
                "4",
                "--group-spacing-scale",
                "0.8",
                "--out",
                str(tmp_path / "a"),
                "--no-progress",
            ]
        )
        == 0
    )
    assert read_run(tmp_path / "a").scenario.group_spacing == pytest.approx(0.8)
    assert (
        main(
            [
                "run",
                str(tmp_path / "t.yaml"),
                "--seed",
                "1",
                "--duration",
                "4",
                "--group-spacing-scale",
                "0.5",
                "--out",
                str(tmp_path / "b"),
                "--no-progress",
            ]
        )
        == 0
    )
    text = (tmp_path / "b" / "scenario.yaml").read_text()
    assert text.count("group_spacing:") == 1 and read_run(
        tmp_path / "b"
    ).scenario.group_spacing == pytest.approx(0.6)
    # Unscaled: the file as it is, byte for byte (Windows line ends included).
    (tmp_path / "u.yaml").write_bytes(PAIRS.replace("\n", "\r\n").encode())
    assert (
        main(
            [
                "run",
                str(tmp_path / "u.yaml"),
                "--seed",
                "1",
                "--duration",
                "4",
                "--out",
                str(tmp_path / "c"),
                "--no-progress",
            ]
        )
        == 0
    )
    assert (tmp_path / "c" / "scenario.yaml").read_bytes() == (tmp_path / "u.yaml").read_bytes()
    # Out of range: exit 2, nothing written.
    assert (
        main(
            [
                "run",
                str(tmp_path / "s.yaml"),
                "--group-spacing-scale",
                "3",
                "--out",
                str(tmp_path / "d"),
            ]
        )
        == 2
    )
    assert not (tmp_path / "d").exists()


def test_calibrate_command_fits_and_writes_json(tmp_path, capsys):
    # The "real" data: a simulated run at spacing 0.8, read as an ETH/UCY scene.
    (tmp_path / "s.yaml").write_text(PAIRS)
    assert (
        main(
            [
                "run",
                str(tmp_path / "s.yaml"),
                "--seed",
                "5",
                "--group-spacing-scale",
                "0.8",
                "--out",
                str(tmp_path / "real"),
                "--no-progress",
            ]
        )
        == 0
    )
    out = tmp_path / "fit.json"
    assert (
        main(
            [
                "calibrate",
                str(tmp_path / "s.yaml"),
                "--real",
                f"biwi:{tmp_path / 'real'}",
                "--seeds",
                "5",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["scale"] < 0.95 and abs(doc["median_m"] - doc["target_m"]) <= 0.03
    assert (
        f"group spacing scale {doc['scale']:.4f}" in printed and doc["history"][0]["scale"] == 1.0
    )


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--real", "nope"], "expected PREFIX:"),
        (["--real", "ucy:zara02", "--steps", "0"], "--steps"),
        (["--real", "ucy:zara02", "--tolerance", "0"], "--tolerance"),
        (["--real", "ucy:zara02", "--seeds", "x"], "seeds"),
        (["--real", "ucy:zara02", "--json", "/nonexistent/dir/fit.json"], "--json"),
        (["--real", "ucy:zara02:image"], "windows in pixels"),
    ],
)
def test_calibrate_arguments_are_checked_before_any_work(argv, msg, tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(PAIRS)
    assert main(["calibrate", str(tmp_path / "s.yaml"), *argv]) == 2
    assert msg in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [tmp_path / "s.yaml"]


def test_generate_with_a_scale_simulates_the_scaled_scenario(tmp_path, capsys):
    from groupdet.datasets.spec import load_samples
    from simcrowd.datasets.generate import generate
    from simcrowd.errors import GenerateError

    (tmp_path / "s.yaml").write_text(PAIRS)
    out = tmp_path / "d"
    common = dict(formats=("windows",), windows="world", duration=8.0, progress=False)
    generate([tmp_path / "s.yaml"], [3], out, group_spacing_scale=0.7, **common)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["group_spacing_scale"] == 0.7
    got = member_distances(s.window for s in load_samples(f"windows:{out}/windows/world"))
    sc = scale_group_spacing(open_scenario(tmp_path / "s.yaml"), 0.7)
    assert got.tolist() == simulated_member_distances([sc], [3], duration=8.0).tolist()
    assert got.size and not np.array_equal(
        got, simulated_member_distances([sc], [3], 1 / 0.7, duration=8.0)
    )
    # Another scale is another dataset: refused in the same folder.
    with pytest.raises(GenerateError, match="other settings"):
        generate([tmp_path / "s.yaml"], [3], out, group_spacing_scale=0.8, **common)
    # Out of range: exit 2 before anything is written.
    assert (
        main(
            [
                "generate",
                str(tmp_path / "s.yaml"),
                "--formats",
                "windows",
                "--group-spacing-scale",
                "9",
                "--out",
                str(tmp_path / "e"),
                "--no-progress",
            ]
        )
        == 2
    )
    assert "--group-spacing-scale" in capsys.readouterr().err and not (tmp_path / "e").exists()
