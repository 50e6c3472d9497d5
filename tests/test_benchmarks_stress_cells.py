"""benchmarks.stress_cells: the cells where a model is behind the best other one."""

import pytest

from benchmarks.stress_cells import behind, main


def _rows(table):
    """table: {(model, axis, level): value}, one seed, metric mAP."""
    return [
        {"model": m, "axis": a, "level": str(lv), "seed": "0", "metric": "mAP", "value": str(v)}
        for (m, a, lv), v in table.items()
    ]


def test_cells_behind_the_best_other_model_and_the_tie_at_the_harshest_level():
    rows = _rows(
        {
            ("ours", "miss", 0): 0.70,
            ("a", "miss", 0): 0.60,
            ("b", "miss", 0): 0.65,
            ("ours", "miss", 1): 0.50,
            ("a", "miss", 1): 0.55,
            ("b", "miss", 1): 0.40,
            ("ours", "miss", 2): 0.300,
            ("a", "miss", 2): 0.305,
            ("b", "miss", 2): 0.1,
        }
    )
    cells, found = behind(rows, "ours", ["mAP"], tie=1.0)["mAP"]
    assert cells == 3
    assert [(axis, level, who) for axis, level, _, who, _ in found] == [("miss", 1, "a")]
    _, strict = behind(rows, "ours", ["mAP"], tie=0.0)["mAP"]
    assert [level for _, level, *_ in strict] == [1, 2]  # 30.0 < 30.5 counts without the tie
    with pytest.raises(ValueError, match="no score"):
        behind(rows, "missing", ["mAP"], tie=1.0)


def test_bad_arguments_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(tmp_path / "none.csv")])
    assert exc.value.code == 2 and "no such file" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(SystemExit) as exc:
        main([str(bad)])
    assert exc.value.code == 2 and "not a stress results.csv" in capsys.readouterr().err
