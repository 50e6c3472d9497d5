"""tools/set_inference.py: a copy with other inference settings, the same weights, the change
in the provenance; bad arguments exit 2 and write nothing."""

import pytest
import torch
from project_scripts import load_script

from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.nn.config import DetectorConfig
from groupdet.train import build_net


@pytest.fixture(scope="module")
def tool():
    return load_script("tools/set_inference.py")


@pytest.fixture()
def src(tmp_path):
    net = build_net(DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=1), seed=3)
    return save_checkpoint(
        tmp_path / "src.pt", net, k_mode="components", provenance={"command": "groupdet train ..."}
    )


def test_copy_sets_the_inference_and_keeps_the_weights(tool, src, tmp_path, capsys):
    dst = tmp_path / "dst.pt"
    assert (
        tool.main([str(src), str(dst), "--symmetry", "ground", "--why", "benchmark reads it so"])
        == 0
    )
    a, b = load_checkpoint(src), load_checkpoint(dst)
    assert (b.symmetry, b.k_mode) == ("ground", "components") and (a.symmetry, a.k_mode) == (
        "none",
        "components",
    )
    assert a.state_dict.keys() == b.state_dict.keys()
    assert all(torch.equal(a.state_dict[k], b.state_dict[k]) for k in a.state_dict)
    assert b.config == a.config and b.provenance["command"] == "groupdet train ..."
    change = b.provenance["inference_set"][-1]
    assert change["from"] == {"k": "components", "symmetry": "none"} and change["to"] == {
        "k": "components",
        "symmetry": "ground",
    }
    assert change["why"] == "benchmark reads it so"
    # In place, a second change is appended to the first.
    assert tool.main([str(dst), str(dst), "--k", "linkage"]) == 0
    c = load_checkpoint(dst)
    assert (c.symmetry, c.k_mode) == ("ground", "linkage") and len(
        c.provenance["inference_set"]
    ) == 2


def test_bad_arguments_exit_2_and_write_nothing(tool, src, tmp_path, capsys):
    for argv, msg in (
        ([str(tmp_path / "missing.pt"), str(tmp_path / "o.pt")], "no such file"),
        ([str(src), str(tmp_path / "no" / "o.pt")], "does not exist"),
        ([str(src), str(tmp_path)], "is a folder"),
    ):
        assert tool.main(argv) == 2
        assert msg in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        tool.main([str(src), str(tmp_path / "o.pt"), "--symmetry", "sideways"])
    assert exc.value.code == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["src.pt"]
