"""Residual policy learning: a network whose action corrects mpc's, zero at the start, and
model selection on validation seeds (``validate`` in a recipe)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from simcrowd.cli import main
from simcrowd.nav.evaluate import run_episodes
from simcrowd.nav.learned import (
    BASE_KEY,
    NetConfig,
    TokenPolicyNet,
    load_checkpoint,
    save_checkpoint,
)
from simcrowd.nav.policies import PolicyError
from simcrowd.nav.recipe import NavRecipeError, nav_recipe_from_text

SMOKE = """\
nav: {robot: holonomic, max_humans: 8, max_groups: 4, time_limit: 6}
scenes: [courtyard]
model: {d_model: 16, heads: 2, layers: 1, residual: mpc}
bc: {expert: mpc, episodes: 1, dagger_rounds: 0, epochs: 1, batch_size: 64}
ppo: {timesteps: 128, iterations: 2, n_envs: 2, n_steps: 32, batch_size: 32, epochs: 1}
eval: {episodes: 1}
validate: {episodes: 1, seed: 500000}
seed: 0
"""


@pytest.mark.parametrize("robot", ["holonomic", "unicycle"])
def test_an_untrained_residual_network_drives_exactly_as_mpc(tmp_path, robot):
    torch.manual_seed(0)
    net = TokenPolicyNet(NetConfig(16, 2, 1, residual="mpc"))
    assert not net.action.weight.any() and not net.action.bias.any()
    path = tmp_path / "res.pt"
    save_checkpoint(path, net, robot=robot, recipe="")
    kwargs = {"scenario": "crossing", "time_limit": 8.0, "robot": robot}
    assert run_episodes(f"learned:{path}", kwargs, [1, 2]) == run_episodes("mpc", kwargs, [1, 2])
    # a trained correction changes the action
    with torch.no_grad():
        net.action.bias.fill_(0.3)
    save_checkpoint(path, net, robot=robot, recipe="")
    assert run_episodes(f"learned:{path}", kwargs, [1]) != run_episodes("mpc", kwargs, [1])
    assert load_checkpoint(path)[0].encoder.config.residual == "mpc"
    with pytest.raises(PolicyError, match="residual"):
        TokenPolicyNet(NetConfig(16, 2, 1, residual="straight"))


def test_the_residual_vec_env_adds_the_base_action():
    pytest.importorskip("stable_baselines3")
    from simcrowd.nav import training

    recipe = nav_recipe_from_text(SMOKE)
    venv = training._vec_env(recipe, 0)
    plain = training._vec_env(nav_recipe_from_text(SMOKE.replace("residual: mpc", "")), 0)
    assert venv.action_space.shape == (2,) and BASE_KEY in venv.observation_space.spaces
    obs, ref = venv.reset(), plain.reset()
    for _ in range(30):
        for k in ref:
            np.testing.assert_array_equal(obs[k], ref[k])
        base = obs[BASE_KEY]
        obs, rew, done, infos = venv.step(np.zeros((2, 2), np.float32))
        ref, rew2, done2, _ = plain.step(base)  # mpc's own actions, in the plain env
        np.testing.assert_array_equal(rew, rew2)
        for i in np.flatnonzero(done):
            assert BASE_KEY in infos[i]["terminal_observation"]
    venv.close()
    plain.close()


@pytest.mark.parametrize(
    "text, match",
    [
        ("model: {residual: straight}\n", r"model.residual"),
        ("validate: {episodes: 5, seed: 50}\n", r"validate.seed"),
        ("eval: {episodes: 10, seed: 100000}\nvalidate: {episodes: 5, seed: 100005}\n", r"apart"),
        ("validate: {episodes: 10, seed: 999995}\n", r"validate.episodes"),
    ],
)
def test_bad_residual_and_validation_recipes_are_refused(text, match):
    with pytest.raises(NavRecipeError, match=match):
        nav_recipe_from_text(text)


def test_a_validated_run_ships_the_best_validated_checkpoint(tmp_path):
    pytest.importorskip("stable_baselines3")
    recipe = tmp_path / "r.yaml"
    recipe.write_text(SMOKE)
    out = tmp_path / "run"
    assert main(["nav-train", "--recipe", str(recipe), "--out", str(out), "--no-progress"]) == 0
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    val = [e for e in log if e["stage"] == "validate"]
    assert [e["checkpoint"] for e in val] == ["bc.pt", "ppo-000.pt", "ppo-001.pt"]
    _, doc = load_checkpoint(out / "policy.pt")
    best = max(val, key=lambda e: (e["success"], -e["collision"], val.index(e)))
    assert doc["selected"]["checkpoint"] == best["checkpoint"]
    chosen = torch.load(out / "checkpoints" / best["checkpoint"], weights_only=True)
    for k, v in chosen["state_dict"].items():
        assert torch.equal(doc["state_dict"][k], v)
    assert Path(out / "curve.png").is_file()
