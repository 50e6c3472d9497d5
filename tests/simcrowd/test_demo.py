"""``simcrowd demo``: one command from simulation to scores and a picture; the scores it
prints say what they should (the shipped model and the baseline far above broken groupers,
ground-truth boxes above noisy tracks)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from PIL import Image

from simcrowd.cli import main

#: Obviously broken groupers, as baseline specs: every person alone, everyone in one group.
SINGLETONS = "baseline:proximity?threshold=0.0001"
ONE_GROUP = "baseline:proximity?threshold=1000000"
BOX_SOURCES = {"ground-truth boxes": "gt", "noisy tracks": "detections"}
COLUMNS = ("G1", "G2", "G3", "G4", "G5+", "mAP")


def _demo(tmp_path: Path, capsys, *args: str) -> dict[tuple[str, str], dict[str, float | None]]:
    """Run a short campus demo (8 s: 8 key frames); its score table as ``{(model, box source): {column: AP %}}``."""
    out = tmp_path / f"demo{len(list(tmp_path.iterdir()))}.png"
    assert main(["demo", "--duration", "8", "--out", str(out), "--no-progress", *args]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("JRDB-Act AP (%)"))
    assert lines[head].split()[-6:] == list(COLUMNS)
    table = {}
    for line in lines[head + 1 :]:
        if " / " not in line:
            break
        model, rest = line.split(" / ", 1)
        m = re.fullmatch(
            r"(ground-truth boxes|noisy tracks)\s+" + r"\s+".join([r"(\S+)"] * 6), rest.strip()
        )
        assert m, line
        values = [None if v == "-" else float(v) for v in m.groups()[1:]]
        assert all(v is None or 0.0 <= v <= 100.0 for v in values), line
        table[model.strip(), BOX_SOURCES[m.group(1)]] = dict(zip(COLUMNS, values))
    assert Image.open(out).size == (1504, 192)
    return table


def test_demo_scores_mean_something(tmp_path: Path, capsys):
    shipped = _demo(tmp_path, capsys)
    assert set(shipped) == {
        (m, b) for m in ("pretrained", "baseline:giou") for b in ("gt", "detections")
    }
    broken = {spec: _demo(tmp_path, capsys, "--model", spec) for spec in (SINGLETONS, ONE_GROUP)}
    for table in broken.values():
        # The baseline's figures do not depend on the model it is compared with.
        assert table["baseline:giou", "gt"] == shipped["baseline:giou", "gt"]
        assert table["baseline:giou", "detections"] == shipped["baseline:giou", "detections"]
    for model in ("pretrained", "baseline:giou"):
        gt, noisy = shipped[model, "gt"]["mAP"], shipped[model, "detections"]["mAP"]
        # Noisy, fragmented tracks make grouping harder than the annotated boxes.
        assert gt > noisy + 10.0, (model, gt, noisy)
        for spec, table in broken.items():
            assert gt > table[spec, "gt"]["mAP"] + 10.0, (model, spec, gt, table[spec, "gt"])
    # The learned model is really the one scored (not the baseline twice).
    assert shipped["pretrained", "gt"] != shipped["baseline:giou", "gt"]
    # Every person alone finds every singleton; one group for everyone finds none.
    assert broken[SINGLETONS][SINGLETONS, "gt"]["G1"] == 100.0
    assert broken[ONE_GROUP][ONE_GROUP, "gt"]["G1"] == 0.0


def test_demo_bad_arguments_exit_2_and_write_nothing(tmp_path: Path, capsys):
    assert main(["demo", "--out", str(tmp_path / "x.jpg")]) == 2
    assert (
        main(
            ["demo", "--scenario", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "x.gif")]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert re.search(r"missing\.yaml: no such file", err)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("command", ["demo", "run", "render", "nav-eval"])
def test_a_negative_seed_is_one_line_and_exit_2(tmp_path: Path, capsys, command):
    args = {
        "demo": ["demo", "--seed", "-1", "--out", str(tmp_path / "x.gif")],
        "run": ["run", "corridor", "--seed", "-1", "--out", str(tmp_path / "run")],
        "render": ["render", "corridor", "--seed", "-1", "--out", str(tmp_path / "x.gif")],
        "nav-eval": [
            "nav-eval",
            "--policy",
            "straight",
            "--scenario",
            "plaza",
            "--episodes",
            "1",
            "--seed",
            "-1",
            "--json",
            str(tmp_path / "x.json"),
        ],
    }[command]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(r"--seed: expected an? (non-negative )?integer", err[0]), err
    assert not list(tmp_path.iterdir())
