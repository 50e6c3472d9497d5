"""Training from a ``sim:`` source: a recipe refuses a bad spec before any work with
FILE:LINE, a missing plugin is one clear line, every epoch draws new windows, validation
stays fixed, and the same recipe gives the same weights with one or two workers."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest
import torch

from groupdet.checkpoint import load_checkpoint
from groupdet.datasets import sources
from groupdet.datasets.spec import parse_data_spec
from groupdet.errors import SpecError
from groupdet.recipe import RecipeError, load_recipe, recipe_from_text, train_recipe
from groupdet.train import StreamingSet

ROOT = Path(__file__).resolve().parents[3]
SMOKE = ROOT / "recipes" / "sim-smoke.yaml"


def test_a_bad_sim_spec_in_a_recipe_is_refused_with_file_and_line():
    text = (
        "data:\n  train:\n  - {spec: 'sim:campus?windows=8', weight: 1}\n"
        "  - {spec: 'sim:campus?view=top', weight: 1}\n  val:\n  - ucy:zara02\n"
    )
    with pytest.raises(RecipeError) as err:
        recipe_from_text(text, "r.yaml")
    assert str(err.value).startswith(
        "r.yaml:4: data.train[1].spec: data spec 'sim:campus?view=top'"
    )
    assert "view: expected one of world, camera, both" in str(err.value)
    with pytest.raises(RecipeError) as err:
        recipe_from_text("data:\n  train:\n  - ucy:zara01\n  val:\n  - 'sim:atlantis'\n", "v.yaml")
    assert str(err.value).startswith("v.yaml:5: data.val[0]: data spec 'sim:atlantis'")


def test_groupdet_train_refuses_a_bad_sim_spec_before_any_work(tmp_path, capsys):
    from groupdet.cli import main

    bad = tmp_path / "r.yaml"
    bad.write_text(SMOKE.read_text().replace("per_scene=4", "per_scene=-1", 1))
    assert main(["train", "--recipe", str(bad), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"groupdet train: error: {bad}:18: data.train[0].spec: data spec "
        "'sim:campus,plaza?windows=24&per_scene=-1': per_scene: expected a value in [1, 1000], "
        "got '-1'"
    )
    assert not (tmp_path / "run").exists()


class _EntryPoint:
    def __init__(self, name, value, load):
        self.name, self.value, self._load = name, value, load

    def load(self):
        return self._load()


def test_an_unknown_prefix_names_the_installed_plugins_and_a_missing_one_says_so(monkeypatch):
    with pytest.raises(SpecError) as err:
        parse_data_spec("simm:campus")
    msg = str(err.value)
    assert "data spec 'simm:campus': unknown prefix 'simm'" in msg
    assert "data-source plugins installed: sim:" in msg
    monkeypatch.setattr(sources, "_entry_points", lambda: {})
    with pytest.raises(SpecError) as err:
        parse_data_spec("sim:campus")
    assert "data spec 'sim:campus': unknown prefix 'sim'" in str(err.value)
    assert "no data-source plugin is installed (entry-point group groupdet.data_sources)" in str(
        err.value
    )


def test_a_plugin_that_fails_to_load_is_one_line_naming_the_spec(monkeypatch):
    def broken():
        raise ImportError("No module named 'simcrowd'")

    eps = {"sim": _EntryPoint("sim", "simcrowd.datasets.stream:parse_source", broken)}
    monkeypatch.setattr(sources, "_entry_points", lambda: eps)
    with pytest.raises(SpecError) as err:
        parse_data_spec("sim:campus")
    assert str(err.value) == (
        "data spec 'sim:campus': the data source 'sim' (simcrowd.datasets.stream:parse_source, "
        "entry-point group groupdet.data_sources) could not be loaded: ImportError: No module "
        "named 'simcrowd'"
    )


def test_simcrowd_registers_sim_as_an_entry_point():
    names = {ep.name: ep.value for ep in metadata.entry_points(group=sources.ENTRY_POINT_GROUP)}
    assert names.get("sim") == "simcrowd.datasets.stream:parse_source"


def test_a_recipe_streams_new_training_windows_every_epoch_and_fixed_validation():
    recipe = load_recipe(SMOKE)
    recipe.check_data()  # no files to look for
    (train_set,) = recipe.training_sets()
    assert isinstance(train_set, StreamingSet)
    first = [w.boxes.tobytes() for w in train_set.epoch(0).windows]
    second = [w.boxes.tobytes() for w in train_set.epoch(1).windows]
    assert len(first) == len(second) == 24 and first != second
    val = [w.boxes.tobytes() for w in recipe.val_windows()]
    assert len(val) == 8
    assert val == [w.boxes.tobytes() for w in load_recipe(SMOKE).val_windows()]


def _weights(path: Path) -> list[bytes]:
    state = load_checkpoint(path).state_dict
    return [state[k].detach().numpy().tobytes() for k in sorted(state)]


def test_the_same_recipe_trains_the_same_weights_with_one_or_two_workers(tmp_path):
    recipe = load_recipe(SMOKE)
    one = train_recipe(recipe, tmp_path / "one", progress=False)
    two_workers = recipe.with_overrides(
        ["data.train=[{spec: 'sim:campus,plaza?windows=24&per_scene=4&workers=2', weight: 1.0}]"]
    )
    two = train_recipe(two_workers, tmp_path / "two", progress=False)
    assert _weights(one.last_path) == _weights(two.last_path)
    assert one.history[-1]["val_f1_23"] == two.history[-1]["val_f1_23"]
    prov = load_checkpoint(one.last_path).provenance
    assert prov["train_sets"][0]["new_every_epoch"] is True
    assert torch.isfinite(torch.tensor(one.history[-1]["loss"]["total"]))


def test_a_resumed_run_draws_the_windows_an_unbroken_one_would(tmp_path):
    recipe = load_recipe(SMOKE)
    whole = train_recipe(recipe, tmp_path / "whole", progress=False)
    first = recipe.with_overrides(["optim.epochs=1"])
    train_recipe(first, tmp_path / "parts", progress=False)
    resumed = train_recipe(recipe, tmp_path / "parts", resume=True, progress=False)
    assert _weights(whole.last_path) == _weights(resumed.last_path)
