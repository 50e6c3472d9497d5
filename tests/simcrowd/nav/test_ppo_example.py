"""``examples/ppo_groupnav.py`` runs a few training steps, saves a model and evaluates it with
nav-eval (skipped without stable-baselines3)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "ppo_groupnav.py"


def test_the_ppo_example_trains_a_few_steps_and_evaluates_the_model(tmp_path):
    spec = importlib.util.spec_from_file_location("ppo_groupnav", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--steps", "64", "--n-steps", "32", "--out", str(tmp_path), "--eval-episodes", "1"]) == 0
    assert (tmp_path / "model.zip").is_file()
    doc = json.loads((tmp_path / "eval.json").read_text())
    assert f"sb3:{tmp_path / 'model.zip'}" in doc["policies"]
    assert doc["policies"]["straight"]["summary"]["episodes"]["n"] == 1
