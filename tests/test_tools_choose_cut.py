"""tools/choose_cut.py and groupdet.train.best_linkage_cut: the cut a checkpoint's validation
data choose, by the rule of benchmarks/sim_to_real.py's cut rows; bad arguments exit 2."""

import json

import pytest
from project_scripts import load_script

from groupdet.checkpoint import save_checkpoint
from groupdet.nn.config import DetectorConfig
from groupdet.train import LINKAGE_CUTS, best_linkage_cut, build_net


def test_best_cut_takes_the_highest_then_the_nearest_to_one_half_then_the_lower():
    assert best_linkage_cut({0.3: 0.5, 0.6: 0.7, 0.7: 0.69}) == 0.6
    assert best_linkage_cut({0.3: 0.7, 0.6: 0.7}) == 0.6  # 0.6 is nearer 0.5
    assert best_linkage_cut({0.4: 0.7, 0.6: 0.7, 0.7: 0.7}) == 0.4  # equally near: the lower
    assert best_linkage_cut({0.2: None, 0.5: 0.0}) == 0.5  # no score counts as -1
    with pytest.raises(ValueError):
        best_linkage_cut({})


@pytest.fixture(scope="module")
def tool():
    return load_script("tools/choose_cut.py")


def test_prints_every_cut_and_chooses_by_the_rule(tool, tmp_path, capsys):
    net = build_net(
        DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=1), seed=3, affinity_prior=0.3
    )
    ckpt = save_checkpoint(
        tmp_path / "m.pt", net, k_mode="linkage", provenance={"val": ["ucy:zara02"]}
    )
    assert tool.main([str(ckpt), "--json", str(tmp_path / "cut.json")]) == 0
    out = capsys.readouterr().out
    record = json.loads((tmp_path / "cut.json").read_text())
    assert record["val"] == ["ucy:zara02"] and record["windows"] > 0
    f1 = {float(c): v for c, v in record["f1_23_by_cut"].items()}
    assert sorted(f1) == sorted(LINKAGE_CUTS)
    assert record["chosen"] == best_linkage_cut(f1) and record["current"] == 0.5
    assert f"{record['chosen']:g}  {f1[record['chosen']]:.4f}  <- chosen" in out


def test_bad_arguments_exit_2_before_any_work(tool, tmp_path, capsys):
    net = build_net(DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=1), seed=3)
    bare = save_checkpoint(tmp_path / "bare.pt", net, k_mode="linkage")
    assert tool.main([str(bare)]) == 2
    assert "lists no validation data; give --val SPEC" in capsys.readouterr().err
    assert tool.main([str(bare), "--val", "nosuch:x"]) == 2
    assert "unknown prefix 'nosuch'" in capsys.readouterr().err
    assert (
        tool.main([str(bare), "--val", "ucy:zara01", "--json", str(tmp_path / "no" / "x.json")])
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    assert tool.main([str(tmp_path / "missing.pt")]) == 2
    assert "no such file" in capsys.readouterr().err
