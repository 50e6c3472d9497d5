"""The learned navigation policy: masks, behaviour cloning, checkpoints, recipes and
``simcrowd nav-train`` end to end on ``recipes/nav-smoke.yaml`` (a few seconds)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from simcrowd.cli import main
from simcrowd.nav.env import GroupNavEnv
from simcrowd.nav.evaluate import check_policy_spec, load_policy
from simcrowd.nav.learned import (
    LearnedPolicy,
    NetConfig,
    TokenPolicyNet,
    load_checkpoint,
    obs_to_tensors,
    save_checkpoint,
)
from simcrowd.nav.policies import PolicyError
from simcrowd.nav.recipe import (
    TRAIN_SEED_FLOOR,
    NavRecipeError,
    bc_seed,
    load_nav_recipe,
    nav_recipe_from_text,
    ppo_seed,
)
from simcrowd.nav.training import collect, fit_bc, imitation_loss

ROOT = Path(__file__).resolve().parents[3]
SMOKE = ROOT / "recipes" / "nav-smoke.yaml"
SHIPPED = ROOT / "recipes" / "nav-shipped.yaml"


def _obs(scenario="plaza", seed=3):
    env = GroupNavEnv(scenario=scenario)
    obs, _ = env.reset(seed=seed)
    env.close()
    return obs


def _net(seed=0, **kw):
    torch.manual_seed(seed)
    return TokenPolicyNet(NetConfig(**kw)).eval()


def test_a_masked_token_changes_nothing():
    obs = _obs("plaza")
    assert 0 < obs["humans_mask"].sum() and 0 < obs["groups_mask"].sum()
    net = _net()
    with torch.no_grad():
        base = net(obs_to_tensors(obs))
    rng = np.random.default_rng(0)
    for key in ("humans", "groups", "walls"):
        changed = {k: np.array(v, copy=True) for k, v in obs.items()}
        mask = changed[f"{key}_mask"].copy()
        mask[len(mask) // 2 :] = 0  # mask the second half of the rows, and scramble them
        changed[f"{key}_mask"] = mask
        with torch.no_grad():
            before = net(obs_to_tensors(changed))
        rows = changed[key]
        rows[mask == 0] = rng.normal(0, 50, rows[mask == 0].shape)
        with torch.no_grad():
            after = net(obs_to_tensors(changed))
        assert torch.equal(before, after), key
    # a real row does count
    changed = {k: np.array(v, copy=True) for k, v in obs.items()}
    changed["humans"][0, 0:2] += 0.5
    with torch.no_grad():
        assert not torch.allclose(net(obs_to_tensors(changed)), base)


def test_masked_rows_count_as_absent():
    """The output with padding rows equals the output with the padding cut off (the network
    takes any number of rows): masked tokens are not attended."""
    obs = _obs("plaza")
    net = _net()
    cut = dict(obs)
    for key in ("humans", "groups", "walls"):
        keep = max(1, int(obs[f"{key}_mask"].sum()))
        cut[key], cut[f"{key}_mask"] = obs[key][:keep], obs[f"{key}_mask"][:keep]
        assert keep < len(obs[key]), key
    with torch.no_grad():
        assert torch.allclose(net(obs_to_tensors(obs)), net(obs_to_tensors(cut)), atol=1e-6)


def test_masked_batches_equal_their_single_rows():
    """Rows with different numbers of real tokens in one batch give what each gives alone."""
    a, b = _obs("plaza"), _obs("courtyard", 5)
    net = _net()
    batch = {k: torch.as_tensor(np.stack([a[k], b[k]]).astype(np.float32)) for k in a}
    with torch.no_grad():
        both = net(batch)
        one = torch.cat([net(obs_to_tensors(a)), net(obs_to_tensors(b))])
    assert torch.allclose(both, one, atol=1e-5)


def test_behaviour_cloning_reduces_the_imitation_loss():
    recipe = load_nav_recipe(SMOKE)
    obs, acts, rets, stats = collect(recipe, 0, None)
    assert len(acts) > 10 and stats["episodes"] == 2
    net = _net(d_model=16, heads=2, layers=1)
    before = imitation_loss(net, obs, acts, (1.0, 1.0))
    losses = fit_bc(
        net,
        obs,
        acts,
        rets,
        epochs=25,
        lr=3e-3,
        batch_size=32,
        value_weight=0.5,
        action_scale=(1.0, 1.0),
        seed=0,
    )
    after = imitation_loss(net, obs, acts, (1.0, 1.0))
    assert len(losses) == 25 and after < 0.7 * before


def test_the_oracle_teaches_a_residual_its_action_less_the_base_policys():
    """With ``bc.expert: oracle`` and a residual on mpc, the labels are the oracle's action
    less mpc's on the same observation, and the oracle drives the episode."""
    from simcrowd.nav.oracle import OraclePlanner
    from simcrowd.nav.training import _make_env, base_policy, net_config

    text = SMOKE.read_text().replace("bc: {expert: mpc,", "bc: {expert: oracle,")
    text = text.replace(
        "model: {d_model: 16, heads: 2, layers: 1}",
        "model: {d_model: 16, heads: 2, layers: 1, residual: mpc}",
    )
    recipe = nav_recipe_from_text(text)
    assert recipe["bc"]["expert"] == "oracle" and net_config(recipe).residual == "mpc"
    obs, acts, _, stats = collect(recipe, 0, None)
    assert stats["episodes"] == 2 and np.abs(acts).max() > 0.05  # not mpc's own zero labels
    # the first step, again by hand
    env = _make_env(recipe.nav_config("courtyard").to_dict())
    first, _ = env.reset(seed=bc_seed(recipe["seed"], 0, 0, 0))
    oracle = OraclePlanner.from_env(env, seed=0)
    oracle.reset(bc_seed(recipe["seed"], 0, 0, 0))
    base = base_policy("mpc", env.robot_kind, env.v_max, env.w_max, env.dt)
    base.reset(bc_seed(recipe["seed"], 0, 0, 0))
    np.testing.assert_allclose(acts[0], oracle.act(first) - base.act(first), atol=1e-6)
    env.close()


def test_checkpoint_round_trip_and_the_policy_acts_in_the_box(tmp_path):
    net = _net(d_model=16, heads=2, layers=1)
    path = tmp_path / "p.pt"
    save_checkpoint(path, net, robot="unicycle", recipe="seed: 0\n")
    back, doc = load_checkpoint(path)
    assert doc["recipe"] == "seed: 0\n" and doc["robot"] == "unicycle"
    for k, v in net.state_dict().items():
        assert torch.equal(back.state_dict()[k], v)
    env = GroupNavEnv(scenario="courtyard", robot="unicycle")
    policy = LearnedPolicy.from_checkpoint(path, env)
    obs, _ = env.reset(seed=1)
    for _ in range(5):
        a = policy.act(obs)
        assert env.action_space.contains(a)
        obs, *_ = env.step(a)
    with pytest.raises(PolicyError, match="trained for a unicycle robot"):
        LearnedPolicy.from_checkpoint(path, GroupNavEnv(scenario="courtyard"))
    with pytest.raises(PolicyError, match="no learned-policy checkpoint"):
        check_policy_spec(f"learned:{tmp_path / 'none.pt'}")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(PolicyError, match="cannot read"):
        check_policy_spec(f"learned:{tmp_path / 'bad.pt'}")
    assert isinstance(load_policy(f"learned:{path}", env), LearnedPolicy)


def test_training_and_evaluation_seeds_come_from_separate_streams():
    recipe = load_nav_recipe(SHIPPED)
    ev = recipe["eval"]
    assert ev["seed"] + ev["episodes"] <= TRAIN_SEED_FLOOR
    firsts = [bc_seed(recipe["seed"], r, s, e) for r in range(3) for s in range(5) for e in (0, 99)]
    firsts += [ppo_seed(recipe["seed"], i, e) for i in range(100) for e in range(256)]
    assert min(firsts) >= TRAIN_SEED_FLOOR
    with pytest.raises(NavRecipeError, match="eval.seed"):
        nav_recipe_from_text(f"eval: {{seed: {TRAIN_SEED_FLOOR}}}\n")


@pytest.mark.parametrize(
    "text, match",
    [
        ("bc: {epocs: 3}\n", r"<string>:1: bc.epocs: unknown key 'epocs'; did you mean 'epochs'"),
        ("seed: 0\nppo:\n  lr: -1\n", r"<string>:3: ppo.lr: expected"),
        ("nav: {robot: tank}\n", r"nav.robot: expected"),
        ("nav: {discrete: true}\n", r"nav.discrete"),
        ("scenes: []\n", r"scenes: expected a non-empty list"),
        ("model: {d_model: 30, heads: 4}\n", r"model.heads"),
        ("bc: {expert: straight}\n", r"bc.expert"),
        ("wat: 1\n", r"unknown key 'wat'"),
    ],
)
def test_bad_recipes_are_refused(text, match):
    with pytest.raises(NavRecipeError, match=match):
        nav_recipe_from_text(text)


def test_a_recipe_round_trips_through_yaml():
    recipe = load_nav_recipe(SHIPPED)
    assert nav_recipe_from_text(recipe.to_yaml()) == recipe


def test_nav_train_refuses_a_bad_recipe_before_work(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("seed: 0\nbc:\n  dagger_round: 1\n")
    out = tmp_path / "out"
    assert main(["nav-train", "--recipe", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:3: bc.dagger_round: unknown key" in err and "did you mean 'dagger_rounds'" in err
    assert not out.exists()
    bad.write_text("scenes: [no-such-scene]\nppo:\n  timesteps: 0\n")
    assert main(["nav-train", "--recipe", str(bad), "--out", str(out)]) == 2
    assert "no-such-scene" in capsys.readouterr().err and not out.exists()
    assert main(["nav-train", "--recipe", str(tmp_path / "none.yaml"), "--out", str(out)]) == 2
    other = tmp_path / "other"
    other.mkdir()
    (other / "mine.txt").write_text("a user's file")
    assert main(["nav-train", "--recipe", str(SMOKE), "--out", str(other)]) == 2
    assert sorted(p.name for p in other.iterdir()) == ["mine.txt"]
    assert main(["nav-train", "--recipe", str(SMOKE), "--out", str(out), "--resume"]) == 2
    assert "no nav-train run to resume" in capsys.readouterr().err


def test_nav_train_smoke_runs_end_to_end_and_resumes(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")  # the smoke recipe's PPO stage (the rl extra)
    out = tmp_path / "run"
    assert main(["nav-train", "--recipe", str(SMOKE), "--out", str(out), "--no-progress"]) == 0
    for name in ("policy.pt", "curve.png", "eval.json", "log.jsonl", "recipe.yaml"):
        assert (out / name).is_file(), name
    assert [p.name for p in sorted((out / "checkpoints").iterdir())] == [
        "bc.pt",
        "ppo-000.pt",
        "ppo-001.pt",
    ]
    _, doc = load_checkpoint(out / "policy.pt")
    assert nav_recipe_from_text(doc["recipe"]) == load_nav_recipe(SMOKE)
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [e["stage"] for e in log] == ["bc", "bc", "ppo", "ppo"]
    assert json.loads((out / "eval.json").read_text())["courtyard"]["episodes"]["n"] == 2
    # a run folder is not started again without --resume
    assert main(["nav-train", "--recipe", str(SMOKE), "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err
    # nor resumed with another recipe
    other = tmp_path / "other.yaml"
    other.write_text(SMOKE.read_text().replace("seed: 0", "seed: 1"))
    assert main(["nav-train", "--recipe", str(other), "--out", str(out), "--resume"]) == 2
    assert "another recipe" in capsys.readouterr().err
    # resume after the first PPO iteration: only the second one runs again
    (out / "checkpoints" / "ppo-001.pt").unlink()
    (out / "policy.pt").unlink()
    assert main(["nav-train", "--recipe", str(SMOKE), "--out", str(out), "--resume"]) == 0
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [(e["stage"], e.get("iteration")) for e in log[4:]] == [("ppo", 1)]
    last = torch.load(out / "checkpoints" / "ppo-001.pt", weights_only=True)
    assert last["num_timesteps"] == 128 and len(last["curve"]["ppo"]) == 2
    # and the policy is a nav-eval policy
    js = tmp_path / "eval.json"
    spec = f"learned:{out / 'policy.pt'}"
    argv = ["nav-eval", "--policy", spec, "--scenario", "courtyard", "--episodes", "1"]
    assert main([*argv, "--json", str(js)]) == 0
    assert json.loads(js.read_text())["policies"][spec]["summary"]["episodes"]["n"] == 1
    shutil.rmtree(out)


@pytest.mark.parametrize("robot", ["holonomic", "unicycle"])
def test_the_env_passes_stable_baselines3_check_env(robot):
    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env_checker.check_env(GroupNavEnv(scenario="courtyard", robot=robot), warn=False)


def test_the_sb3_extractor_is_the_policy_encoder():
    pytest.importorskip("stable_baselines3")
    from simcrowd.nav import training

    recipe = load_nav_recipe(SMOKE)
    venv = training._vec_env(recipe, 0)
    model = training._ppo_model(recipe, venv)
    net = _net(d_model=16, heads=2, layers=1)
    training._to_sb3(net, model.policy)
    obs = _obs("courtyard", 2)
    with torch.no_grad():
        sb3_mean = model.policy.get_distribution(
            {k: v for k, v in obs_to_tensors(obs).items()}
        ).distribution.mean
        assert torch.allclose(sb3_mean, net(obs_to_tensors(obs)), atol=1e-6)
    venv.close()


def test_the_shipped_weights_carry_the_shipped_recipe():
    check_policy_spec("learned")
    env = GroupNavEnv(scenario="courtyard")
    policy = load_policy("learned", env)
    assert isinstance(policy, LearnedPolicy)
    _, doc = load_checkpoint(ROOT / "simcrowd" / "nav" / "weights" / "learned.pt")
    assert nav_recipe_from_text(doc["recipe"]) == load_nav_recipe(SHIPPED)
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(policy.act(obs))


def test_ctrl_c_keeps_the_last_checkpoint_and_resume_finishes(tmp_path, monkeypatch, capsys):
    pytest.importorskip("stable_baselines3")  # the smoke recipe's PPO stage (the rl extra)
    from simcrowd.nav import training

    log = training._log

    def interrupted(run, entry):
        if entry["stage"] == "ppo" and entry["iteration"] == 1:
            raise KeyboardInterrupt
        log(run, entry)

    monkeypatch.setattr(training, "_log", interrupted)
    out = tmp_path / "run"
    argv = ["nav-train", "--recipe", str(SMOKE), "--out", str(out), "--no-progress"]
    assert main(argv) == 130
    assert "the last checkpoint is kept" in capsys.readouterr().err
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == ["bc.pt", "ppo-000.pt"]
    assert not (out / "policy.pt").exists()
    monkeypatch.setattr(training, "_log", log)
    assert main([*argv, "--resume"]) == 0
    assert (out / "policy.pt").is_file() and (out / "checkpoints" / "ppo-001.pt").is_file()
