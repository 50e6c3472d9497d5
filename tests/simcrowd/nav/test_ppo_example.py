"""``examples/ppo_groupnav.py`` runs a few training steps, saves a model with its observation
statistics and evaluates it with nav-eval; nav-eval normalises observations with the
statistics beside an ``sb3:`` model (skipped without stable-baselines3)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from project_scripts import load_script
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from simcrowd.nav.evaluate import load_policy, make_env, vecnormalize_path
from simcrowd.nav.policies import PolicyError


def _example():
    return load_script("examples/ppo_groupnav.py")


def test_the_ppo_example_trains_a_few_steps_and_evaluates_the_model(tmp_path):
    mod = _example()
    assert (
        mod.main(
            ["--steps", "64", "--n-steps", "32", "--out", str(tmp_path), "--eval-episodes", "1"]
        )
        == 0
    )
    assert (tmp_path / "model.zip").is_file() and (tmp_path / "model.vecnormalize.pkl").is_file()
    train = json.loads((tmp_path / "train.json").read_text())
    assert train["scenario"] == "courtyard" and train["steps"] == 64 and train["seeds"] == [0, 1]
    assert (
        train["reward"]["goal"] == 10
        and train["reward"]["collision"] == -5
        and train["reward"]["progress"] == 2
    )
    from simcrowd.nav.config import load_nav_config

    nav = load_nav_config(tmp_path / "train.json", section="nav")
    assert nav.scenario == "courtyard" and nav.reward.progress == 2 and nav.reward.goal == 10
    doc = json.loads((tmp_path / "eval.json").read_text())
    assert list(doc["policies"]) == [
        "random",
        "straight",
        "social-force",
        "group-sf",
        "mpc",
        f"sb3:{tmp_path / 'model.zip'}",
    ]
    assert doc["seeds"] == [1000] and doc["options"]["scenario"] == "courtyard"
    assert doc["policies"]["straight"]["summary"]["episodes"]["n"] == 1


def test_the_ppo_example_checks_its_input_before_any_work(tmp_path, capsys):
    mod = _example()
    out = tmp_path / "run"
    assert mod.main(["--scenario", "nowhere", "--steps", "64", "--out", str(out)]) == 2
    assert "nowhere" in capsys.readouterr().err and not out.exists()
    (tmp_path / "file").write_text("x")
    assert mod.main(["--steps", "64", "--out", str(tmp_path / "file" / "run")]) == 2
    with pytest.raises(SystemExit) as exc:
        mod.main(["--steps", "0", "--out", str(out)])
    assert exc.value.code == 2 and not out.exists()


def _tiny_model(path: Path, discrete: bool = False) -> DummyVecEnv:
    venv = DummyVecEnv([lambda: make_env({"scenario": "courtyard", "discrete": discrete})])
    PPO("MultiInputPolicy", venv, n_steps=8, batch_size=8, seed=0, device="cpu").save(str(path))
    return venv


def test_vecnormalize_statistics_beside_the_model_are_applied_to_the_observations(tmp_path):
    assert vecnormalize_path("runs/a/model.zip") == Path("runs/a/model.vecnormalize.pkl")
    path = tmp_path / "m.zip"
    venv = _tiny_model(path)
    norm = VecNormalize(
        venv, norm_obs_keys=["robot", "humans", "groups", "walls"], norm_reward=False
    )
    for key in norm.obs_rms:  # statistics far from the raw observations, so that scaling matters
        norm.obs_rms[key].mean[...] = 3.0
        norm.obs_rms[key].var[...] = 0.01
    norm.save(str(vecnormalize_path(path)))
    env = make_env({"scenario": "courtyard"})
    obs, _ = env.reset(seed=3)
    model = PPO.load(str(path), device="cpu")
    scaled, _ = model.predict(norm.normalize_obs(obs), deterministic=True)
    raw, _ = model.predict(obs, deterministic=True)
    assert not np.allclose(scaled, raw)
    assert np.allclose(load_policy(f"sb3:{path}", env).act(obs), scaled)
    vecnormalize_path(path).unlink()
    assert np.allclose(load_policy(f"sb3:{path}", env).act(obs), raw)


def test_an_unreadable_statistics_file_or_another_action_space_is_a_clear_error(tmp_path):
    path = tmp_path / "m.zip"
    _tiny_model(path)
    env = make_env({"scenario": "courtyard"})
    vecnormalize_path(path).write_bytes(b"not a pickle")
    with pytest.raises(
        PolicyError, match="cannot read the observation statistics .*m.vecnormalize.pkl"
    ):
        load_policy(f"sb3:{path}", env)
    vecnormalize_path(path).unlink()
    disc = tmp_path / "d.zip"
    _tiny_model(disc, discrete=True)
    with pytest.raises(PolicyError, match=r"acts in Discrete\(81\).*add --discrete"):
        load_policy(f"sb3:{disc}", env)
    assert load_policy(f"sb3:{disc}", make_env({"scenario": "courtyard", "discrete": True})).act(
        env.reset(seed=0)[0]
    ) in range(81)


class _Payload:
    """Unpickling this runs ``pathlib.Path(marker).touch()``: what a hostile file could do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        import pathlib

        return (pathlib.Path.touch, (pathlib.Path(self.marker),))


def test_statistics_are_read_without_running_code_from_the_file(tmp_path):
    import pickle

    from simcrowd.nav.sb3 import read_vecnormalize

    path = tmp_path / "m.zip"
    venv = _tiny_model(path)
    norm = VecNormalize(
        venv, norm_obs_keys=["robot", "humans", "groups", "walls"], norm_reward=False
    )
    rng = np.random.default_rng(0)
    for key in norm.obs_rms:
        norm.obs_rms[key].mean[...] = rng.normal(size=norm.obs_rms[key].mean.shape)
        norm.obs_rms[key].var[...] = rng.uniform(0.01, 4, size=norm.obs_rms[key].var.shape)
    norm.save(str(vecnormalize_path(path)))
    scaler = read_vecnormalize(vecnormalize_path(path))
    env = make_env({"scenario": "courtyard"})
    obs, _ = env.reset(seed=5)
    for _ in range(3):
        want, got = norm.normalize_obs(obs), scaler.normalize_obs(obs)
        for key in want:  # bit for bit what VecNormalize gives
            assert want[key].dtype == got[key].dtype and np.array_equal(want[key], got[key]), key
        obs, *_ = env.step(env.action_space.sample())
    # a file that runs code when unpickled is refused, and the code does not run
    marker = tmp_path / "ran"
    vecnormalize_path(path).write_bytes(pickle.dumps({"obs_rms": _Payload(marker)}))
    with pytest.raises(PolicyError, match=r"cannot read the observation statistics .*pathlib"):
        load_policy(f"sb3:{path}", env)
    assert not marker.exists()


def test_the_model_is_loaded_without_unpickling_its_entries(tmp_path, monkeypatch):
    import base64
    import pickle
    import zipfile

    import cloudpickle

    path = tmp_path / "m.zip"
    _tiny_model(path)
    # a hostile entry in place of the pickled observation space
    marker = tmp_path / "ran"
    with zipfile.ZipFile(path) as z:
        parts = {n: z.read(n) for n in z.namelist()}
    data = json.loads(parts["data"])
    data["observation_space"][":serialized:"] = base64.b64encode(
        pickle.dumps(_Payload(marker))
    ).decode()
    parts["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as z:
        for n, b in parts.items():
            z.writestr(n, b)

    def refuse(*a, **k):
        raise AssertionError("cloudpickle.loads called")

    monkeypatch.setattr(cloudpickle, "loads", refuse)
    env = make_env({"scenario": "courtyard"})
    policy = load_policy(f"sb3:{path}", env)
    assert policy.unpickled == [] and not marker.exists()
    assert env.action_space.contains(policy.act(env.reset(seed=0)[0]))


def test_nav_eval_says_to_load_only_trusted_models(tmp_path, capsys):
    from simcrowd.cli import main

    path = tmp_path / "m.zip"
    _tiny_model(path)
    argv = ["nav-eval", "--policy", f"sb3:{path}", "--scenario", "courtyard", "--episodes", "1"]
    assert main([*argv, "--json", str(tmp_path / "r.json")]) == 0
    assert "load only models you trust" in capsys.readouterr().err
