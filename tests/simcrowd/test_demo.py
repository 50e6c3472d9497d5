"""``simcrowd demo``: one command from simulation to scores and a picture."""

from __future__ import annotations

import re
from pathlib import Path

from PIL import Image

from simcrowd.cli import main


def test_demo_prints_scores_and_writes_the_camera_view(tmp_path: Path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "--duration", "4", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "baseline:giou / ground-truth boxes" in text and "baseline:giou / noisy tracks" in text
    row = next(line for line in text.splitlines() if "baseline:giou / ground-truth boxes" in line)
    mAP = float(row.split()[-1])
    assert 0 <= mAP <= 100
    img = Image.open(out)
    assert img.size == (1504, 192)


def test_demo_bad_arguments_exit_2_and_write_nothing(tmp_path: Path, capsys):
    assert main(["demo", "--out", str(tmp_path / "x.jpg")]) == 2
    assert main(["demo", "--scenario", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert re.search(r"missing\.yaml: no such file", err)
    assert not list(tmp_path.iterdir())
