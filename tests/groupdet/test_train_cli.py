"""``groupdet train --recipe``, ``info`` and ``tune`` on the command line: a run of
``recipes/smoke.yaml`` carries its recipe, ``info`` prints YAML that retrains the checkpoint
bit for bit, every bad input is refused before any work (exit 2, one line), and ``tune``
copies a checkpoint with other inference settings and the same weights."""

from dataclasses import replace
from pathlib import Path

import pytest
import torch

from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.cli import main
from groupdet.nn.config import DetectorConfig
from groupdet.recipe import Recipe, load_recipe, recipe_from_text
from groupdet.train import LINKAGE_CUTS, best_linkage_cut, build_net

SMOKE = Path(__file__).resolve().parents[2] / "recipes" / "smoke.yaml"
TINY = DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=1)


def _same_weights(a, b):
    wa, wb = load_checkpoint(a).state_dict, load_checkpoint(b).state_dict
    return wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)


def _error(capsys):
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    return err


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One run of recipes/smoke.yaml through the command line."""
    out = tmp_path_factory.mktemp("smoke") / "run"
    assert main(["train", "--recipe", str(SMOKE), "--out", str(out), "--no-progress"]) == 0
    return out


def test_a_smoke_run_carries_its_recipe_and_info_retrains_it(run, tmp_path, capsys):
    recipe = load_recipe(SMOKE)
    for name in ("best.pt", "last.pt"):
        ckpt = load_checkpoint(run / name)
        assert Recipe(ckpt.recipe) == recipe
        assert ckpt.provenance["recipe_file"] == str(SMOKE)
    assert load_recipe(run / "recipe.yaml") == recipe
    capsys.readouterr()
    assert main(["info", "--model", str(run / "best.pt")]) == 0
    text = capsys.readouterr().out
    assert "# parameters" in text and "layers: 1" in text
    (tmp_path / "again.yaml").write_text(text)
    assert load_recipe(tmp_path / "again.yaml") == recipe
    again = tmp_path / "again"
    args = ["train", "--recipe", str(tmp_path / "again.yaml"), "--out", str(again)]
    assert main(args + ["--no-progress"]) == 0
    assert _same_weights(run / "best.pt", again / "best.pt")
    assert _same_weights(run / "last.pt", again / "last.pt")


def test_the_shipped_checkpoint_prints_its_recipe(capsys):
    assert main(["info", "--model", "pretrained"]) == 0
    out = capsys.readouterr().out
    assert "symmetry: canonical2" in out and "prepare: benchmarks/make_training_data.sh" in out
    assert "# networks    3" in out and "members: 3" in out
    assert "# score       product" in out
    assert recipe_from_text(out) == load_recipe(SMOKE.with_name("shipped.yaml"))


def test_a_checkpoint_without_a_recipe_says_so(tmp_path, capsys):
    path = save_checkpoint(tmp_path / "old.pt", build_net(TINY, 0), provenance={"command": "x y"})
    assert main(["info", "--model", str(path)]) == 0
    out = capsys.readouterr().out
    assert "# recipe: none" in out and '"x y"' in out and "layers" in out


def test_bad_input_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "run"
    bad = tmp_path / "bad.yaml"
    bad.write_text("optim:\n  epocs: 2\n")
    cases = [
        (["--recipe", str(bad)], f"{bad}:2: optim.epocs: unknown key 'epocs'; did you mean"),
        (["--recipe", str(tmp_path / "none.yaml")], "none.yaml: no such file"),
        (["--recipe", str(SMOKE), "--set", "optim.lr=0"], "--set optim.lr=0: optim.lr: expected"),
        (["--recipe", str(SMOKE), "--set", "modle.dim=4"], "did you mean 'model'?"),
    ]
    missing = tmp_path / "missing.yaml"
    missing.write_text(
        SMOKE.read_text() + "  prepare: make_data.sh here\n".replace("here", str(tmp_path))
    )
    cases.append(
        (
            ["--recipe", str(missing), "--set", f"data.val=[biwi:{tmp_path}/gone]"],
            f"data.val[0]: biwi:{tmp_path}/gone: no such file or folder {tmp_path}/gone; "
            f"make it with: make_data.sh {tmp_path}",
        )
    )
    for argv, message in cases:
        assert main(["train", *argv, "--out", str(out)]) == 2
        assert message in _error(capsys)
        assert not out.exists()
    (tmp_path / "file").write_text("x")
    assert main(["train", "--recipe", str(SMOKE), "--out", str(tmp_path / "file" / "o")]) == 2
    assert "--out" in _error(capsys)


def test_an_earlier_run_is_kept_unless_resumed_or_replaced(run, tmp_path, capsys):
    import shutil

    out = tmp_path / "run"
    shutil.copytree(run, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    base = ["train", "--recipe", str(SMOKE), "--out", str(out), "--no-progress"]
    assert main(base) == 2
    assert "holds an earlier run (best.pt, last.pt, history.json, recipe.yaml)" in _error(capsys)
    assert main(base + ["--resume", "--set", "optim.lr=1e-3"]) == 2
    assert "another recipe (optim.lr: 0.003 there, 0.001 here)" in _error(capsys)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing touched
    with pytest.raises(SystemExit) as exc:
        main(base + ["--resume", "--force"])
    assert exc.value.code == 2 and "not allowed with" in capsys.readouterr().err
    assert main(["train", "--recipe", str(SMOKE), "--out", str(tmp_path / "new"), "--resume"]) == 2
    assert "no such file (no run to continue" in _error(capsys)
    # --resume with more epochs continues the run: as a three-epoch run from the start.
    assert main(base + ["--resume", "--set", "optim.epochs=3"]) == 0
    full = tmp_path / "full"
    argv = ["train", "--recipe", str(SMOKE), "--set", "optim.epochs=3", "--out", str(full)]
    assert main(argv + ["--no-progress"]) == 0
    assert _same_weights(out / "last.pt", full / "last.pt")
    # --force replaces the run.
    assert main(base + ["--force"]) == 0
    assert _same_weights(out / "last.pt", run / "last.pt")
    assert load_recipe(out / "recipe.yaml").optim["epochs"] == 2


def test_tune_copies_with_other_inference_settings_and_the_same_weights(run, tmp_path, capsys):
    src, dst = run / "best.pt", tmp_path / "tuned.pt"
    argv = ["tune", str(src), "--set", "inference.symmetry=ground", "--set", "inference.k=linkage"]
    argv += ["--set", "inference.score=odds", "--set", "inference.fill_gaps=1.5"]
    argv += [
        "--set",
        "inference.pixel_linkage_cut=0.45",
        "--set",
        "inference.pixel_cut_per_halving=0.2",
        "--set",
        "inference.panorama_lift=ground",
        "--set",
        "inference.top_view_blend=0.5",
        "--set",
        "inference.attention_neighbours=12",
    ]
    assert main(argv + ["--why", "read it so", "--out", str(dst)]) == 0
    a, b = load_checkpoint(src), load_checkpoint(dst)
    assert (b.symmetry, b.k_mode, b.score) == ("ground", "linkage", "odds")
    assert (a.config.fill_gaps, b.config.fill_gaps) == (0.0, 1.5)
    assert (a.config.pixel_linkage_cut, b.config.pixel_linkage_cut) == (None, 0.45)
    assert (a.config.pixel_cut_per_halving, b.config.pixel_cut_per_halving) == (0.0, 0.2)
    assert (a.config.panorama_lift, b.config.panorama_lift) == ("none", "ground")
    assert (a.config.top_view_blend, b.config.top_view_blend) == (0.0, 0.5)
    assert (a.config.attention_neighbours, b.config.attention_neighbours) == (0, 12)
    assert a.score == "product" and _same_weights(src, dst)
    untuned = replace(
        b.config,
        fill_gaps=0.0,
        pixel_linkage_cut=None,
        pixel_cut_per_halving=0.0,
        panorama_lift="none",
        top_view_blend=0.0,
        attention_neighbours=0,
    )
    assert untuned == a.config
    assert Recipe(b.recipe).inference == {
        "k": "linkage",
        "symmetry": "ground",
        "linkage_cut": 0.5,
        "pixel_linkage_cut": 0.45,
        "pixel_cut_per_halving": 0.2,
        "pixel_window_frames": 16,
        "pixel_window_seconds": None,
        "pixel_distance_frames": "union",
        "fill_gaps": 1.5,
        "panorama_lift": "ground",
        "top_view_blend": 0.5,
        "attention_neighbours": 12,
        "pinhole_lift": "none",
        "score": "odds",
    }
    record = b.provenance["inference_set"][-1]
    assert record["from"] == {
        "k": a.k_mode,
        "symmetry": "none",
        "linkage_cut": 0.5,
        "fill_gaps": 0.0,
        "pixel_linkage_cut": None,
        "pixel_cut_per_halving": 0.0,
        "pixel_window_frames": 16,
        "pixel_window_seconds": None,
        "pixel_distance_frames": "union",
        "panorama_lift": "none",
        "top_view_blend": 0.0,
        "attention_neighbours": 0,
        "pinhole_lift": "none",
        "score": "product",
    }
    assert record["to"]["symmetry"] == "ground" and record["why"] == "read it so"
    # In place; inference.k=selected is the rule the selection chose.
    assert main(["tune", str(dst), "--set", "inference.k=selected", "--out", str(dst)]) == 0
    c = load_checkpoint(dst)
    assert c.k_mode == a.provenance["val_k"] and len(c.provenance["inference_set"]) == 2
    # A checkpoint without a recipe is tuned too (and gains none).
    old = save_checkpoint(tmp_path / "old.pt", build_net(TINY, 0), k_mode="count")
    assert main(["tune", str(old), "--set", "inference.linkage_cut=0.3", "--out", str(old)]) == 0
    assert load_checkpoint(old).config.linkage_cut == 0.3 and load_checkpoint(old).recipe is None
    capsys.readouterr()
    for extra, message in [
        (["--set", "model.dim=4", "--out", str(tmp_path / "x.pt")], "need a new training run"),
        (["--set", "inference.k=sometimes", "--out", str(tmp_path / "x.pt")], "inference.k"),
        (["--set", "inference.symmetry=ground"], "give --out NEW.pt"),
        ([], "nothing to change"),
        (["--set", "inference.k=count", "--out", str(tmp_path / "no" / "x.pt")], "does not exist"),
        (["--choose-cut", "--val", "ucy:nope"], "unknown UCY scene"),
        (["--val", "ucy:zara01"], "--val: goes with --choose-cut"),
    ]:
        assert main(["tune", str(src), *extra]) == 2
        assert message in _error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.pt", "tuned.pt"]


def test_tune_chooses_the_cut_on_the_recipes_validation_data(run, tmp_path, capsys):
    assert best_linkage_cut({0.3: 0.5, 0.6: 0.7, 0.7: 0.69}) == 0.6
    assert best_linkage_cut({0.3: 0.7, 0.6: 0.7}) == 0.6  # 0.6 is nearer 0.5
    assert best_linkage_cut({0.4: 0.7, 0.6: 0.7, 0.7: 0.7}) == 0.4  # equally near: the lower
    assert best_linkage_cut({0.2: None, 0.5: 0.0}) == 0.5  # no score counts as -1
    with pytest.raises(ValueError):
        best_linkage_cut({})
    dst = tmp_path / "cut.pt"
    assert main(["tune", str(run / "best.pt"), "--choose-cut", "--out", str(dst)]) == 0
    out = capsys.readouterr().out
    record = load_checkpoint(dst).provenance["inference_set"][-1]["cut_chosen_on"]
    assert record["val"] == ["ucy:zara02"] and record["windows"] > 0
    f1 = {float(c): v for c, v in record["f1_23_by_cut"].items()}
    assert sorted(f1) == sorted(LINKAGE_CUTS)
    cut = best_linkage_cut(f1)
    assert f"{cut:g}  {f1[cut]:.4f}  <- chosen" in out
    tuned = load_checkpoint(dst)
    assert tuned.config.linkage_cut == cut and tuned.recipe["inference"]["linkage_cut"] == cut
    assert _same_weights(run / "best.pt", dst)
