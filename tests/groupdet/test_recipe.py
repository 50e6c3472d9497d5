"""Recipes: sections derived from the config records, defaults the paper's, YAML errors with
FILE:LINE and did-you-mean, --set overrides through the same checks, a complete to_yaml that
loads back equal, the shipped recipe is the shipped checkpoint's, and training from a recipe
is bit for bit the train() call of the same settings."""

from dataclasses import fields
from pathlib import Path

import pytest
import torch

from groupdet.augment import AugmentConfig
from groupdet.checkpoint import load_checkpoint
from groupdet.datasets.spec import load_samples
from groupdet.detector import pretrained_path
from groupdet.errors import ConfigError
from groupdet.losses import LossConfig
from groupdet.nn.config import DetectorConfig
from groupdet.recipe import (
    Recipe,
    RecipeError,
    inference_overrides,
    load_recipe,
    recipe_difference,
    recipe_from_text,
    train_recipe,
)
from groupdet.train import TrainConfig, TrainingSet, train

ROOT = Path(__file__).resolve().parents[2]
RECIPES = ROOT / "recipes"
MINIMAL = "data:\n  train:\n  - ucy:zara01\n  val:\n  - ucy:zara02\n"


def _names(cls, skip=()):
    return {f.name for f in fields(cls)} - set(skip)


def test_every_detector_recipe_is_one_of_the_tested_ones():
    # the policy's recipes (nav-*.yaml) have their own loader, simcrowd.nav.recipe
    found = {p.stem for p in RECIPES.glob("*.yaml") if not p.stem.startswith("nav-")}
    assert found == {"paper", "shipped", "prior-per-window", "smoke", "sim-smoke", "robust"}


@pytest.mark.parametrize(
    "name", ["paper", "shipped", "prior-per-window", "smoke", "sim-smoke", "robust"]
)
def test_shipped_recipes_load_and_write_back_equal(name):
    recipe = load_recipe(RECIPES / f"{name}.yaml")
    text = recipe.to_yaml()
    again = recipe_from_text(text, "again.yaml")
    assert again == recipe and again.to_yaml() == text and hash(again) == hash(recipe)
    # Complete: every key is written, so the text does not depend on the defaults.
    assert set(again.to_dict()) == {
        "model",
        "loss",
        "optim",
        "data",
        "selection",
        "inference",
        "seed",
        "members",
    }


def test_sections_are_the_config_records_fields_and_default_to_the_paper():
    recipe = recipe_from_text(MINIMAL)
    inference = ["linkage_cut", "fill_gaps", "pixel_linkage_cut", "pixel_cut_per_halving"]
    inference += ["pixel_window_frames", "pixel_window_seconds", "pixel_distance_frames"]
    inference += ["panorama_lift", "top_view_blend", "attention_neighbours", "pinhole_lift"]
    assert set(recipe.model) == _names(DetectorConfig, inference) | {"ablation"}
    assert set(recipe.loss) == _names(LossConfig)
    assert set(recipe.optim) == _names(TrainConfig, ["seed", "loss", "augment", "k_mode"])
    assert set(recipe.data["augment"]) == _names(AugmentConfig)
    keys = [
        k for section in recipe.to_dict().values() if isinstance(section, dict) for k in section
    ]
    assert "init" not in keys  # fine-tuning from a checkpoint is not a recipe's
    assert recipe.detector_config() == DetectorConfig()
    assert recipe.train_config() == TrainConfig()
    paper = load_recipe(RECIPES / "paper.yaml")
    assert paper.detector_config() == DetectorConfig() and paper.train_config() == TrainConfig()
    assert paper.inference == {
        "k": "selected",
        "symmetry": "none",
        "linkage_cut": 0.5,
        "pixel_linkage_cut": None,
        "pixel_cut_per_halving": 0.0,
        "pixel_window_frames": 16,
        "pixel_window_seconds": None,
        "pixel_distance_frames": "union",
        "fill_gaps": 0.0,
        "panorama_lift": "none",
        "top_view_blend": 0.0,
        "attention_neighbours": 0,
        "pinhole_lift": "none",
        "score": "product",
    }
    # A recipe is immutable; its sections are copies.
    with pytest.raises(AttributeError):
        recipe.seed = 3
    recipe.optim["lr"] = 1.0
    assert recipe.optim["lr"] == 1e-4


@pytest.mark.parametrize(
    "text, message",
    [
        ("optim:\n  lrr: 0.1\n", "r.yaml:2: optim.lrr: unknown key 'lrr'; did you mean 'lr'?"),
        ("optimm:\n  lr: 0.1\n", "r.yaml:1: optimm: unknown key 'optimm'; did you mean 'optim'?"),
        ("optim:\n  lr: -1\n", "r.yaml:2: optim.lr: expected a number > 0, got -1"),
        ("optim:\n  lr: 5e-3\n  lr: 1\n", "r.yaml:3: optim.lr: given twice"),
        ("model:\n  dim: 10\n", "r.yaml:2: model.heads: expected a divisor of dim=10, got 8"),
        ("model:\n  ablation: gatt\n", "r.yaml:2: model.ablation: expected one of 'none', 'gat'"),
        ("loss:\n  bce: -1\n", "r.yaml:2: loss.bce: expected a number >= 0, got -1"),
        (
            "data:\n  val: [ucy:zara02]\n  train: [ucy:zara01]\n  augment:\n    crop: -1\n",
            "r.yaml:5: data.augment.crop: expected an integer >= 0, got -1",
        ),
        (
            "data:\n  val: [ucy:zara02]\n  train:\n  - ucy:zara01\n  - {spec: ucy:zara02, weight: 0}\n",
            "r.yaml:5: data.train[1].weight: expected a number > 0, got 0",
        ),
        (
            "data:\n  val: [ucy:zara02]\n  train:\n  - {spec: ucy:nope}\n",
            "r.yaml:4: data.train[0].spec: data spec 'ucy:nope': unknown UCY scene",
        ),
        (
            "data:\n  val: [ucy:zara02]\n  train:\n  - {spec: ucy:zara01, weigth: 2}\n",
            "r.yaml:4: data.train[0].weigth: unknown key 'weigth'; did you mean 'weight'?",
        ),
        ("seed: -1\n", "r.yaml:1: seed: expected an integer >= 0, got -1"),
        ("selection:\n  k: sometimes\n", "r.yaml:2: selection.k: expected one of 'best'"),
        ("inference:\n  linkage_cut: 1.0\n", "r.yaml:2: inference.linkage_cut: expected a number"),
        (
            "optim:\n  symmetry: canonical\ninference:\n  symmetry: ground\n",
            "r.yaml:4: inference.symmetry: 'ground' for a network trained on canonical images",
        ),
        ("optim:\n  symmetry: ground\n", "r.yaml:2: optim.symmetry: expected one of 'none'"),
        ("optim: [1, 2\n", "r.yaml:2: not valid YAML"),
        ("- a\n- b\n", "r.yaml:1: expected a recipe: a mapping of model, loss, optim"),
    ],
)
def test_file_errors_name_the_line_and_the_key(text, message):
    base = "" if text.startswith(("- ", "data:", "optim: [")) else MINIMAL
    with pytest.raises(RecipeError) as exc:
        recipe_from_text(text + base, "r.yaml")
    assert str(exc.value).startswith(message), str(exc.value)
    assert isinstance(exc.value, ConfigError) and "\n" not in str(exc.value)


def test_a_retired_option_is_read_only_at_its_off_value(monkeypatch):
    import groupdet.recipe_schema as module  # (where a recipe is checked against its keys)

    monkeypatch.setattr(module, "RETIRED", {"model.old_switch": False})
    old = recipe_from_text("model:\n  old_switch: false\n" + MINIMAL, "r.yaml")
    assert old == recipe_from_text(MINIMAL) and "old_switch" not in old.model
    with pytest.raises(RecipeError, match=r"r.yaml:2: model.old_switch: a retired option"):
        recipe_from_text("model:\n  old_switch: true\n" + MINIMAL, "r.yaml")


def test_data_must_name_training_data_and_validation_for_a_chosen_k(tmp_path):
    with pytest.raises(RecipeError, match=r"r.yaml:1: data.train: no training data"):
        recipe_from_text("seed: 1\n", "r.yaml")
    with pytest.raises(RecipeError, match=r"data.val: no validation data .*selection.k"):
        recipe_from_text("data:\n  train: [ucy:zara01]\n", "r.yaml")
    fixed = recipe_from_text("data:\n  train: [ucy:zara01@0.5]\nselection:\n  k: linkage\n")
    assert fixed.data["train"] == [{"spec": "ucy:zara01", "weight": 0.5}]
    assert fixed.train_config().k_mode == "linkage"
    with pytest.raises(RecipeError, match="no such file"):
        load_recipe(tmp_path / "missing.yaml")


def test_overrides_go_through_the_same_checks():
    base = recipe_from_text(MINIMAL, "r.yaml")
    new = base.with_overrides(
        [
            "optim.lr=1e-3",
            "data.augment.crop=24",
            "model.ablation=gat",
            "data.train=[ucy:zara01@0.5, {spec: ucy:students03, weight: 2}]",
            "data.prepare=make it",
            "seed=4",
        ]
    )
    assert new.optim["lr"] == 1e-3 and new.data["augment"]["crop"] == 24 and new.seed == 4
    assert new.data["train"] == [
        {"spec": "ucy:zara01", "weight": 0.5},
        {"spec": "ucy:students03", "weight": 2.0},
    ]
    assert new.detector_config().gat and new.data["prepare"] == "make it"
    assert base.optim["lr"] == 1e-4 and base.data["augment"]["crop"] == 0  # unchanged
    assert new.with_overrides(["optim.epochs=3"]).optim["epochs"] == 3
    # Errors about a value point at where it was given: the file's line, or the override.
    assert base.where("data.val[0]") == "r.yaml:5" and base.where("optim.lr") == "r.yaml:1"
    moved = base.with_overrides(["data.val=[biwi:/gone]"])
    assert moved.where("data.val[0]") == "--set data.val=[biwi:/gone]"
    with pytest.raises(RecipeError, match=r"^--set data.val=\[biwi:/gone\]: data.val\[0\]: "):
        moved.check_data()
    assert (
        recipe_difference(base.to_dict(), new.to_dict())
        == "model.ablation: 'none' there, 'gat' here"
    )
    for text, message in [
        ("optim.lr=abc", "--set optim.lr=abc: optim.lr: expected a number > 0, got 'abc'"),
        ("optim.lrr=1", "--set optim.lrr=1: optim.lrr: unknown key 'lrr'; did you mean 'lr'?"),
        ("optim.lr", "--set optim.lr: expected KEY.PATH=VALUE"),
        ("model.heads=3", "--set model.heads=3: model.heads: expected a divisor of dim=104"),
        ("data.val=[ucy:nope]", "--set data.val=[ucy:nope]: data.val[0]: data spec 'ucy:nope'"),
        ("seed.x=1", "--set seed.x=1: seed.x: seed is a value, not a section"),
    ]:
        with pytest.raises(RecipeError) as exc:
            base.with_overrides([text])
        assert str(exc.value).startswith(message), str(exc.value)
    assert inference_overrides(["inference.k=count"], {"k": "linkage"}) == {"k": "count"}
    with pytest.raises(RecipeError, match="need a new training run"):
        inference_overrides(["optim.lr=1"], {})


def test_the_shipped_recipe_is_how_the_shipped_checkpoint_was_made():
    recipe = load_recipe(RECIPES / "shipped.yaml")
    ckpt = load_checkpoint(pretrained_path())
    prov = ckpt.provenance
    # Keys the provenance lacks were added later, off by default: they take their defaults.
    tc, default = recipe.train_config().to_dict(), TrainConfig().to_dict()
    for key in tc:
        for sub in tc[key] if isinstance(tc[key], dict) else [None]:
            ours = tc[key] if sub is None else tc[key][sub]
            theirs = prov["train_config"].get(key, default[key])
            theirs = theirs if sub is None else theirs.get(sub, default[key][sub])
            assert ours == theirs, (key, sub)
    dc = recipe.detector_config().to_dict()
    assert all(dc[k] == v for k, v in ckpt.config.to_dict().items())
    # The data in the command's order (the windows are drawn in it), its validation, its cut.
    assert [(s["spec"], s["weight"]) for s in recipe.data["train"]] == [
        (s["name"], s["weight"]) for s in prov["train_sets"]
    ]
    assert prov["command"].startswith("groupdet train --recipe ")  # trained from a recipe
    assert recipe.data["key_every"] == 3
    assert (ckpt.k_mode, ckpt.symmetry) == (recipe.inference["k"], recipe.inference["symmetry"])
    assert ckpt.config.fill_gaps == recipe.inference["fill_gaps"] == float("inf")
    assert Recipe(ckpt.recipe) == recipe  # the checkpoint carries it
    assert ckpt.config.pixel_linkage_cut == recipe.inference["pixel_linkage_cut"] == 0.45
    # Set after training by `groupdet tune`, which records what it changed and why.
    assert ckpt.config.pixel_cut_per_halving == recipe.inference["pixel_cut_per_halving"] == 0.1
    assert ckpt.config.panorama_lift == recipe.inference["panorama_lift"] == "ground"
    assert ckpt.config.top_view_blend == recipe.inference["top_view_blend"] == 0.5
    assert ckpt.config.pinhole_lift == recipe.inference["pinhole_lift"] == "ground"
    gaps, cut, short, seconds, lift, blend, pair, pinhole = prov["inference_set"]
    assert gaps["from"]["fill_gaps"] == 0.0 and gaps["to"]["fill_gaps"] == float("inf")
    assert cut["to"]["pixel_linkage_cut"] == 0.45 and "E50" in cut["why"]
    assert short["to"]["pixel_cut_per_halving"] == 0.1 and "E52" in short["why"]
    assert ckpt.config.pixel_window_seconds == pytest.approx(16 / 7.5)
    assert seconds["to"]["pixel_window_seconds"] == ckpt.config.pixel_window_seconds
    assert "E53" in seconds["why"]
    assert lift["to"]["panorama_lift"] == "ground" and "E58" in lift["why"]
    assert blend["to"]["top_view_blend"] == 0.5 and "E70" in blend["why"]
    assert pair["to"]["symmetry"] == "canonical2" and "E76" in pair["why"]
    assert pinhole["to"]["pinhole_lift"] == "ground" and "E79" in pinhole["why"]
    # Three networks, seeds 0-2, packed (log E76): the recipe's members, each its own seed.
    assert ckpt.networks == recipe.members == 3
    assert [m["seed"] for m in prov["members"]] == [0, 1, 2]
    assert all(m["command"].startswith("groupdet train --recipe ") for m in prov["members"])
    first, *others = ckpt.build_all()
    assert all(
        not torch.equal(first.state_dict()[k], o.state_dict()[k])
        for o in others
        for k in ["affinity_mlp.0.weight"]
    )


def test_training_from_a_recipe_is_bit_for_bit_the_train_call(tmp_path):
    """The same settings through ``train(...)`` as the old command built them, and through a
    recipe: the same weights, the same history."""
    text = """
model: {lstm_hidden: 8, dim: 8, heads: 2, layers: 1, ablation: no_residual}
loss: {bce: 1.0, eig: 0.01, count: 0.01, per_window: true}
optim: {epochs: 2, lr: 5e-3, batch_size: 4, affinity_prior: 0.05, lr_patience: 1}
data:
  train: [ucy:zara01, "ucy:students03@0.5"]
  val: [ucy:zara02]
  key_every: 40
  augment: {crop: 6}
seed: 1
"""
    recipe = recipe_from_text(text)
    model = DetectorConfig(lstm_hidden=8, dim=8, heads=2, layers=1).with_ablation("no_residual")
    cfg = TrainConfig(
        epochs=2,
        lr=5e-3,
        batch_size=4,
        lr_patience=1,
        seed=1,
        affinity_prior=0.05,
        loss=LossConfig(bce=1.0, eig=0.01, count=0.01, per_window=True),
        augment=AugmentConfig(crop=6),
    )
    assert recipe.detector_config() == model and recipe.train_config() == cfg
    sets = [
        TrainingSet(spec, [s.window for s in load_samples(spec, key_every=40)], weight)
        for spec, weight in (("ucy:zara01", 1.0), ("ucy:students03", 0.5))
    ]
    val = [s.window for s in load_samples("ucy:zara02")]
    old = train(model, sets, val, cfg, tmp_path / "old", progress=False)
    new = train_recipe(recipe, tmp_path / "new", progress=False)
    for a, b in ((old.best_path, new.best_path), (old.last_path, new.last_path)):
        wa, wb = load_checkpoint(a).state_dict, load_checkpoint(b).state_dict
        assert wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)

    def scores(result):
        return [{k: v for k, v in row.items() if k != "seconds"} for row in result.history]

    assert scores(old) == scores(new) and old.best_epoch == new.best_epoch
    best = load_checkpoint(new.best_path)
    assert Recipe(best.recipe) == recipe and load_checkpoint(old.best_path).recipe is None
    assert load_recipe(tmp_path / "new" / "recipe.yaml") == recipe
