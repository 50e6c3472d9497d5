"""The README's sim-to-real summary (benchmarks.results.render_summary): every figure read
from a kept JSON, changes set against their references, each family's checks."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("zara01", "zara02", "students03")


@pytest.fixture(scope="module")
def summ():
    return importlib.import_module("benchmarks.results.render_summary")


def _report(rows: dict[str, tuple[float, float, float]], seeds=(0, 1, 2), runs=()) -> dict:
    """A sim_to_real JSON with the given per-scene means and, optionally, per-seed runs."""
    summary = {
        row: {s: {"f1_23": {"mean": v, "std": 0.0, "n": len(seeds)}} for s, v in zip(SCENES, vals)}
        for row, vals in rows.items()
    }
    from benchmarks.sim_to_real import CHECK_FAMILIES

    return {  # the families as the benchmark records them with its runs
        "protocol": {"seeds": list(seeds), "chosen_where": {"check_families": CHECK_FAMILIES}},
        "summary": {"with_groups": summary},
        "runs": list(runs),
    }


def _write(folder: Path, name: str, report: dict) -> None:
    (folder / name).write_text(json.dumps(report))


def _run(summ, row: str, scene: str, seed: int, f1: float, ground: float) -> dict:
    """A run record as sim_to_real writes it: every metric of both window sets (the value ``f1``
    as trained, ``ground`` read with the symmetry)."""
    from groupdet.loso import METRICS, WINDOW_SETS

    scores = lambda v: {ws: {m: v for m in METRICS} for ws in WINDOW_SETS}
    return {
        "row": row,
        "scene": scene,
        "seed": seed,
        "scores": scores(f1),
        "scores_ground": scores(ground),
    }


def test_tables_read_their_rows_and_set_changes_against_their_references(summ, tmp_path):
    runs = [
        _run(summ, "net", s, seed, 0.5 + 0.1 * seed, 0.6 + 0.1 * seed)
        for s in SCENES
        for seed in (0, 1, 2)
    ]
    _write(
        tmp_path,
        "a.json",
        _report(
            {
                "net": (0.80, 0.70, 0.60),
                "net +ground": (0.82, 0.75, 0.66),
                "baseline:x": (0.90, 0.60, 0.65),
            },
            runs=runs,
        ),
    )
    _write(
        tmp_path, "b.json", _report({"net +ground": (0.70, 0.70, 0.70)}, seeds=(3, 4, 5, 6, 7, 8))
    )
    res = summ.Results(tmp_path)
    R = summ.Reading
    # Seeds picked from the runs: seed 2 alone as trained is .7 on every scene, seeds 0-1 with the symmetry .65.
    assert res.means(R("a.json", "net", seeds=(2,))) == pytest.approx(dict.fromkeys(SCENES, 0.7))
    assert res.means(R("a.json", "net +ground", seeds=(0, 1))) == pytest.approx(
        dict.fromkeys(SCENES, 0.65)
    )
    # A pool weights each reading by its seeds: (3 x .82 + 6 x .70) / 9 on zara01.
    pooled = res.means(summ.Pool((R("a.json", "net +ground"), R("b.json", "net +ground"))))
    assert pooled["zara01"] == pytest.approx((3 * 0.82 + 6 * 0.70) / 9)

    table = summ.standing_table(
        res,
        [
            summ.Line("net", "E1", R("a.json", "net +ground")),
            summ.Line("x", "E1", R("a.json", "baseline:x")),
        ],
    )
    net, base = [ln for ln in table.splitlines() if ln.startswith(("| net", "| x"))]
    # Best per column in bold: the baseline on zara01, the network on zara02 and students03 and the mean.
    assert net == "| net | E1 | 0-2 | .820 | **.750** | **.660** | **.743** |"
    assert base == "| x | E1 | - | **.900** | .600 | .650 | .717 |"

    changes = summ.changes_table(
        res, [summ.Change("symmetry", "E1", R("a.json", "net +ground"), R("a.json", "net"), "kept")]
    )
    assert (
        changes.splitlines()[-1]
        == "| symmetry | E1 | +.020 | +.050 | +.060 | +.043 | .743 | kept |"
    )


def test_a_missing_row_file_or_scene_is_named(summ, tmp_path):
    _write(
        tmp_path,
        "a.json",
        _report({"net": (0.8, 0.7, 0.6)}, runs=[_run(summ, "net", "zara01", 0, 0.5, 0.5)]),
    )
    res = summ.Results(tmp_path)
    with pytest.raises(ValueError, match=r"a\.json: no row 'other'"):
        res.means(summ.Reading("a.json", "other"))
    with pytest.raises(
        ValueError, match=r"a\.json: row 'net' seeds \[0\] has no score on zara02, students03"
    ):
        res.means(summ.Reading("a.json", "net", seeds=(0,)))
    # A scene where one of the picked seeds has no run is missing too, not averaged over the others.
    with pytest.raises(
        ValueError, match=r"seeds \[0, 1\] has no score on zara01, zara02, students03"
    ):
        res.means(summ.Reading("a.json", "net", seeds=(0, 1)))
    with pytest.raises(ValueError, match=r"gone\.json"):
        res.means(summ.Reading("gone.json", "net"))


def test_family_checks_use_the_tuned_baselines_and_the_adapted_ones_where_asked(summ, tmp_path):
    fam = {
        "prior per-window +ground": (0.92, 0.80, 0.87),
        "prior per-window": (0.85, 0.80, 0.80),
        "real prior per-window": (0.84, 0.79, 0.78),
        "sim prior per-window": (0.80, 0.76, 0.75),
    }
    _write(tmp_path, "fam.json", _report(fam))
    base = {f"baseline:{b}": (0.5, 0.5, 0.5) for b in summ.BASELINES}
    base["baseline:coherent"] = (0.90, 0.77, 0.81)
    base.update({f"baseline:{b}{summ.SPACING}": (0.5, 0.5, 0.5) for b in summ.BASELINES})
    base["baseline:threshold spacing"] = (0.93, 0.70, 0.80)
    _write(tmp_path, summ.BASELINES_FROM, _report(base))
    res = summ.Results(tmp_path)
    plain, adapted = summ.family_table(
        res,
        [
            summ.Family("prior per-window", "E1", "fam.json"),
            summ.Family("prior per-window", "E2", "fam.json", adapted=True),
        ],
    ).splitlines()[2:]
    # Above coherent (.90) everywhere, and above the published reference; 2 passes; 3: .80 / .84 = 95.2 %,
    # .76 / .79 = 96.2 %, .75 / .78 = 96.2 %.
    assert plain == (
        "| prior per-window | E1 | PASS | PASS: 101.2 / 101.3 / 102.6 % | PASS: 95.2 / 96.2 / 96.2 % |"
    )
    # The adapted threshold baseline (.93) beats the detector on zara01.
    assert adapted.startswith(
        "| prior per-window | E2 | FAIL: zara01 .920 < .930 threshold spacing | PASS"
    )


def test_the_readme_summary_and_the_full_table_are_the_kept_jsons(summ):
    """The figures of docs/results.md are the renderers' output of the kept JSONs, not
    typed by hand."""
    doc = (ROOT / "docs" / "results.md").read_text()
    block = doc[doc.index(summ.BEGIN) + len(summ.BEGIN) : doc.index(summ.END)]
    assert block.strip() == summ.render(summ.Results()).strip()
    table = importlib.import_module("benchmarks.results.render_table")
    full = doc[doc.index(table.BEGIN) + len(table.BEGIN) : doc.index(table.END)]
    kept = json.loads((ROOT / "benchmarks" / "results" / "sim_to_real_3seeds.json").read_text())
    assert full.strip() == table.render(kept).strip()


def test_cli_refuses_a_file_without_markers_and_a_missing_folder(summ, tmp_path, capsys):
    target = tmp_path / "README.md"
    target.write_text("no markers\n")
    assert summ.main(["--write", str(target)]) == 2
    assert target.read_text() == "no markers\n" and "expected one line" in capsys.readouterr().err
    assert summ.main(["--results", str(tmp_path / "nowhere")]) == 2
    assert "not a folder" in capsys.readouterr().err
    target.write_text(f"intro\n{summ.BEGIN}\nold\n{summ.END}\nrest\n")
    _write(tmp_path, "a.json", _report({"net": (0.8, 0.7, 0.6)}))
    assert (
        summ.main(["--results", str(tmp_path), "--write", str(target)]) == 2
    )  # the kept rows are not there
    assert "old" in target.read_text()


def test_plot_draws_the_standing_table_and_refuses_a_bad_path_first(summ, tmp_path, capsys):
    from PIL import Image

    _write(
        tmp_path,
        "a.json",
        _report(
            {
                "net +ground": (0.82, 0.75, 0.66),
                "baseline:x": (0.90, 0.60, 0.65),
                "baseline:x spacing": (0.91, 0.58, 0.70),
            }
        ),
    )
    R = summ.Reading
    lines = [
        summ.Line("net", "E1", R("a.json", "net +ground")),
        summ.Line("x", "E1", R("a.json", "baseline:x")),
        summ.Line("x adapted", "E1", R("a.json", "baseline:x spacing")),
    ]
    png = summ.plot_standing(summ.Results(tmp_path), tmp_path / "s.png", lines)
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > im.size[1] > 200
    with pytest.raises(ValueError, match="picked seeds"):
        summ.spreads(summ.Results(tmp_path), R("a.json", "net +ground", seeds=(0,)))
    target = tmp_path / "README.md"
    target.write_text(f"{summ.BEGIN}\nold\n{summ.END}\n")
    for bad in (str(tmp_path / "nowhere" / "s.png"), str(tmp_path / "s.jpg")):
        assert summ.main(["--write", str(target), "--plot", bad]) == 2
        assert "expected a .png path" in capsys.readouterr().err and "old" in target.read_text()
