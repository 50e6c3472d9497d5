"""Checkpoints of several networks (a recipe's ``members``): trained by ``groupdet train``
one network a seed and packed into one file, read as the mean of their affinities (the
``ensemble:`` reading of the member checkpoints, bit for bit), one of them picked with
``#network=K``, kept by ``tune``, resumed without retraining what is finished."""

from pathlib import Path

import numpy as np
import pytest
import torch

from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.cli import main
from groupdet.detector import load_detector
from groupdet.errors import GroupdetError
from groupdet.nn.config import DetectorConfig
from groupdet.nn.synthetic import random_walk_windows
from groupdet.recipe import load_recipe
from groupdet.registry import load_grouper
from groupdet.train import build_net

SMOKE = Path(__file__).resolve().parents[2] / "recipes" / "smoke.yaml"
TINY = DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=1)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """recipes/smoke.yaml with two members, through the command line."""
    out = tmp_path_factory.mktemp("members") / "run"
    args = ["train", "--recipe", str(SMOKE), "--set", "members=2", "--out", str(out)]
    assert main(args + ["--no-progress"]) == 0
    return out


def _windows():
    return random_walk_windows(np.random.default_rng(0), 6, (3, 9))


def test_a_members_run_packs_one_network_a_seed(run):
    ckpt = load_checkpoint(run / "best.pt")
    assert ckpt.networks == 2 and len(ckpt.build_all()) == 2
    recipe = load_recipe(SMOKE)
    assert ckpt.recipe["members"] == 2 and ckpt.recipe["seed"] == recipe.seed
    seeds = [m["seed"] for m in ckpt.provenance["members"]]
    assert seeds == [recipe.seed, recipe.seed + 1]
    assert all(m["epoch"] >= 1 and "val_f1_23" in m for m in ckpt.provenance["members"])
    for k in (0, 1):
        member = load_checkpoint(run / f"member-{k}" / "best.pt")
        assert member.networks == 1 and member.recipe["seed"] == recipe.seed + k
        weights = (ckpt.state_dict, *ckpt.members)[k]
        assert all(torch.equal(weights[n], member.state_dict[n]) for n in weights)
    first, second = ckpt.state_dict, ckpt.members[0]
    assert not all(torch.equal(first[n], second[n]) for n in first)  # other seeds


def test_the_packed_file_reads_as_the_ensemble_of_its_members(run):
    windows = _windows()
    packed = load_grouper(str(run / "best.pt")).predict_many(windows)
    members = ",".join(str(run / f"member-{k}" / "best.pt") for k in (0, 1))
    ensemble = load_grouper(f"ensemble:{members}").predict_many(windows)
    for p, q in zip(packed, ensemble):
        assert p.affinity.tobytes() == q.affinity.tobytes()
        np.testing.assert_array_equal(p.labels, q.labels)
    one = load_grouper(f"{run / 'best.pt'}#network=1").predict_many(windows)
    alone = load_grouper(str(run / "member-1" / "best.pt")).predict_many(windows)
    for p, q in zip(one, alone):
        assert p.affinity.tobytes() == q.affinity.tobytes()
    assert len(load_detector(f"{run / 'best.pt'}#network=0").nets) == 1
    with pytest.raises(GroupdetError, match="holds 2 network"):
        load_detector(f"{run / 'best.pt'}#network=2")
    with pytest.raises(GroupdetError, match="#network=K"):
        load_grouper(f"ensemble:{members}#network=0")


def test_resume_reads_finished_members_back_and_tune_keeps_them(run, tmp_path, capsys):
    before = {k: (run / f"member-{k}" / "best.pt").stat().st_mtime_ns for k in (0, 1)}
    args = ["train", "--recipe", str(SMOKE), "--set", "members=2", "--out", str(run)]
    assert main(args + ["--resume", "--no-progress"]) == 0
    assert {k: (run / f"member-{k}" / "best.pt").stat().st_mtime_ns for k in (0, 1)} == before
    tuned = tmp_path / "tuned.pt"
    set_ = ["--set", "inference.symmetry=canonical2"]
    assert main(["tune", str(run / "best.pt"), *set_, "--out", str(tuned)]) == 0
    a, b = load_checkpoint(run / "best.pt"), load_checkpoint(tuned)
    assert b.networks == 2 and b.symmetry == "canonical2"
    assert all(torch.equal(a.members[0][n], b.members[0][n]) for n in a.members[0])
    capsys.readouterr()
    assert main(["info", "--model", str(tuned)]) == 0
    assert "# networks    2" in capsys.readouterr().out
    # an earlier run of several networks is refused as one of one network is
    assert main(["train", "--recipe", str(SMOKE), "--out", str(run), "--no-progress"]) == 2
    assert "member-0" in capsys.readouterr().err


def test_members_must_share_the_config_and_a_bad_entry_names_the_file(tmp_path):
    net = build_net(TINY, seed=0)
    other = build_net(DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=2), seed=0)
    with pytest.raises(GroupdetError, match=r"members\[0\] has another config"):
        save_checkpoint(tmp_path / "x.pt", net, members=[other])
    path = save_checkpoint(tmp_path / "y.pt", net, members=[build_net(TINY, seed=1)])
    payload = torch.load(path, weights_only=True)
    payload["members"] = [{"no": torch.zeros(1)}]
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(GroupdetError, match=r"bad.pt: members\[0\] do not fit its config"):
        load_checkpoint(tmp_path / "bad.pt")
    payload["members"] = "weights"
    torch.save(payload, tmp_path / "worse.pt")
    with pytest.raises(GroupdetError, match="worse.pt: entry 'members' is not a list"):
        load_checkpoint(tmp_path / "worse.pt")
