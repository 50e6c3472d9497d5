"""``simcrowd stress``: every argument checked before any work (exit 2, nothing written), and
a tiny run that writes the results, the summary and the plots."""

import json

import pytest

from simcrowd.cli import main

TINY = """name: tiny
scenario: campus
duration: 3
seeds: [0]
axes:
  - {name: jitter, description: Box jitter, unit: fraction of box size, parameter: sensor.noise.detector.center_sigma, levels: [0.04, 0.3]}
"""


@pytest.fixture
def plan_file(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY)
    return p


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--workers", "0"], "--workers: expected an integer >= 1"),
        (["--duration", "1"], "--duration: expected at least 3 seconds"),
        (["--seeds", "x"], "--seeds: expected non-negative ints"),
        (["--model", "baseline:gio"], "--model baseline:gio: "),
        (["--model", "baseline:giou"], "--model baseline:giou given twice"),
    ],
)
def test_bad_arguments_exit_2_before_any_work(plan_file, tmp_path, capsys, extra, message):
    out = tmp_path / "out"
    assert (
        main(["stress", str(plan_file), "--model", "baseline:giou", "--out", str(out), *extra]) == 2
    )
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_bad_plan_and_output_exit_2(plan_file, tmp_path, capsys):
    a_file = tmp_path / "file"
    a_file.write_text("")
    assert main(["stress", str(plan_file), "--model", "baseline:giou", "--out", str(a_file)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert (
        main(
            [
                "stress",
                str(plan_file),
                "--model",
                "baseline:giou",
                "--out",
                str(tmp_path / "no" / "out"),
            ]
        )
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY.replace("seeds: [0]", "seed: [0]"))
    assert main(["stress", str(bad), "--model", "baseline:giou", "--out", str(tmp_path / "o")]) == 2
    assert f"{bad}:4: seed: unknown key 'seed'; did you mean 'seeds'?" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_tiny_run_writes_results_summary_and_plots(plan_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(
            [
                "stress",
                str(plan_file),
                "--model",
                "baseline:giou",
                "--model",
                "baseline:proximity",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "| `baseline:giou` (ref) |" in printed and "| jitter |" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reference"] == "baseline:giou"
    assert summary["metrics"]["mAP"]["baseline:giou"]["score"] == 100.0
    assert (out / "summary.md").read_text().startswith("| model |")
    pngs = sorted(p.name for p in (out / "plots").glob("*.png"))
    assert "mAP.png" in pngs and "F1_T2-3.png" in pngs and len(pngs) == 12
    assert (out / "plots" / "mAP.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
