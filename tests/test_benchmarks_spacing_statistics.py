"""benchmarks/spacing_statistics.py: label-free spacing statistics against the members'
distance, on ETH/UCY-format sequences with group labels."""

import importlib
import json

import numpy as np
import pytest
from pairs_scene import pairs_scene


def test_statistics_against_the_members_distance(tmp_path, capsys):
    bench = importlib.import_module("benchmarks.spacing_statistics")
    scenes = [
        pairs_scene(tmp_path / f"s{i}", gap, density, stranger=True)
        for i, (gap, density) in enumerate([(0.8, 6.0), (1.2, 6.0), (0.8, 3.0)])
    ]
    out = tmp_path / "stats.json"
    assert bench.main([*map(str, scenes), "--speeds", "0.2,1", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert [r["member_m"] for r in d["sequences"]] == pytest.approx([0.8, 1.2, 0.8], rel=1e-5)
    assert (
        set(d["spread"]) == {"nearest", "co-moving@0.2", "co-moving@1"} and d["best"] in d["spread"]
    )
    logs = [np.log(r["nearest"] / r["member_m"]) for r in d["sequences"]]
    assert d["spread"]["nearest"] == pytest.approx(np.std(logs, ddof=1))
    assert "| nearest |" in capsys.readouterr().out


def test_bad_arguments_exit_2_and_write_nothing(tmp_path):
    bench = importlib.import_module("benchmarks.spacing_statistics")
    good = pairs_scene(tmp_path / "s", 0.8)
    for argv in (
        [str(tmp_path / "nowhere")],
        [str(good), "--speeds", "0,1"],
        [str(good), "--speeds", "x"],
        [str(good), "--json", str(tmp_path / "no" / "dir" / "out.json")],
    ):
        with pytest.raises(SystemExit) as exc:
            bench.main(argv + ([] if "--json" in argv else ["--json", str(tmp_path / "out.json")]))
        assert exc.value.code == 2 and not (tmp_path / "out.json").exists()
