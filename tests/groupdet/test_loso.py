"""groupdet.loso: the leave-one-scene-out protocol. A held-out scene is never in a fold's
training or validation data (nor a copy of it), the epoch and k rule are chosen on the
validation windows only, the held-out scene is read after training, and the tables."""

import shutil

import numpy as np
import pytest

from groupdet import loso
from groupdet.datasets.biwi import ucy_scene_dir
from groupdet.errors import GroupdetError
from groupdet.losses import LossConfig
from groupdet.nn import DetectorConfig
from groupdet.train import TrainConfig

TINY = DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8)
FAST = TrainConfig(epochs=3, lr=3e-3, batch_size=8, loss=LossConfig(bce=1.0, eig=0.01, count=0.01))


def _toy_scene(d, seed=0):
    """An ETH/UCY-format scene folder: 4 pairs walking abreast and 3 people alone."""
    rng = np.random.default_rng(seed)
    rows, groups, pid = [], [], 1
    for _ in range(4):
        start, v = rng.uniform(-6, 6, 2), rng.normal(0, 1, 2)
        v = 1.2 * v / np.linalg.norm(v)
        side = np.array([-v[1], v[0]]) / 1.2 * 0.4
        groups.append([pid, pid + 1])
        for offset in (side, -side):
            rows += [(10 * s, pid, *(start + offset + v * s * 0.4)) for s in range(30)]
            pid += 1
    for _ in range(3):
        start, v = rng.uniform(-6, 6, 2), rng.normal(0, 1, 2)
        rows += [(10 * s, pid, *(start + v * s * 0.4)) for s in range(30)]
        pid += 1
    d.mkdir(parents=True)
    rows.sort()
    (d / "obsmat.txt").write_text(
        "".join(f"{f:.6e} {i:.6e} {x:.6e} 0 {y:.6e} 0 0 0\n" for f, i, x, y in rows)
    )
    (d / "groups.txt").write_text("".join(" ".join(map(str, g)) + "\n" for g in groups))
    return d


def test_each_fold_trains_on_the_other_scenes():
    folds = loso.folds()
    assert [f.held_out for f in folds] == list(loso.SCENES)
    for f in folds:
        assert f.held_out not in f.train_scenes
        assert set(f.train_scenes) | {f.held_out} == set(loso.SCENES)
        assert f"ucy:{f.held_out}" not in f.train_specs
    with pytest.raises(GroupdetError, match="expected one of"):
        loso.folds(["zara03"])


def test_the_held_out_scene_and_its_copies_are_refused_in_training_and_validation(tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(ucy_scene_dir("zara01"), copy)
    assert loso.names_scene(f"biwi:{copy}") == "zara01"
    assert loso.names_scene(f"biwi:{ucy_scene_dir('zara02')}") == "zara02"
    assert loso.names_scene("ucy:students03") == "students03"
    assert loso.names_scene(f"biwi:{_toy_scene(tmp_path / 'toy')}") is None
    ok = [("ucy:zara02", 1.0), ("ucy:students03", 1.0)]
    loso.check_fold_data("zara01", ok, [f"biwi:{tmp_path / 'toy'}"])
    for sources, val in (
        (ok + [("ucy:zara01", 0.5)], []),
        (ok + [(f"biwi:{copy}", 1.0)], []),
        (ok, ["ucy:zara01"]),
        (ok, [f"biwi:{copy}"]),
    ):
        with pytest.raises(GroupdetError, match="held-out scene zara01"):
            loso.check_fold_data("zara01", sources, val)


def test_a_fold_chooses_on_validation_only_and_reads_the_held_out_scene_after(
    tmp_path, monkeypatch
):
    sim = _toy_scene(tmp_path / "sim")
    val = _toy_scene(tmp_path / "val", seed=1)
    read, seen_in_training = [], []
    real_samples = loso.samples

    def spy(spec, key_every=None, limit=0):
        read.append(spec)
        return real_samples(spec, key_every, limit)

    import groupdet.train

    real_train = groupdet.train.train

    def train(model, sets, val_windows, config, out, **kw):
        seen_in_training.extend(read)
        spied["sets"], spied["val"] = [s.name for s in sets], list(val_windows)
        return real_train(model, sets, val_windows, config, out, **kw)

    spied = {}
    monkeypatch.setattr(loso, "samples", spy)
    monkeypatch.setattr(groupdet.train, "train", train)
    sources = [("ucy:zara02", 1.0), (f"biwi:{sim}", 1.0)]
    fold = loso.train_fold(
        "zara01", sources, [f"biwi:{val}"], TINY, FAST, tmp_path / "run", key_every=3
    )
    # Trained on the sources, validated on the validation spec's windows, as the protocol cuts them.
    assert spied["sets"] == ["ucy:zara02", f"biwi:{sim}"]
    assert len(spied["val"]) == len(loso.validation_windows([f"biwi:{val}"]))
    assert "ucy:zara01" not in seen_in_training and "ucy:zara01" not in read
    # The kept epoch is the best on validation, with the k mode best there.
    history = fold.result.history
    scores = [max(np.nan_to_num(v, nan=-1.0) for v in h["val_f1_23"].values()) for h in history]
    assert fold.result.best_epoch == 1 + int(np.argmax(scores))
    assert fold.result.best_score == pytest.approx(max(scores))
    # Only then the held-out scene is read, to score the kept checkpoint.
    report, adapted = loso.evaluate_held_out(str(fold.result.best_path), "zara01", limit=8)
    assert adapted is None and read[-1] == "ucy:zara01"
    assert set(loso.scores_of(report)) == {"with_groups", "all"}
    # A fold asked to validate or train on its held-out scene refuses before any training.
    for bad_sources, bad_val in ((sources, ["ucy:zara01"]), (sources + [("ucy:zara01", 1)], [])):
        with pytest.raises(GroupdetError, match="held-out scene zara01"):
            loso.train_fold("zara01", bad_sources, bad_val, TINY, FAST, tmp_path / "x", 3)
    assert not (tmp_path / "x").exists()


def test_baseline_parameters_are_chosen_on_the_training_scenes():
    grid = [
        {"params": {"t": 1}, "f1": {"zara01": 0.99, "zara02": 0.50, "students03": 0.50}},
        {"params": {"t": 2}, "f1": {"zara01": 0.10, "zara02": 0.70, "students03": 0.70}},
    ]
    assert loso.pick_params(grid, "zara01") == 1  # zara01's .99 is never read
    assert loso.pick_params(grid, "zara02") == 0


def test_tables_mean_and_spread_over_seeds():
    def scores(v):
        return {ws: {m: v for m in loso.METRICS} for ws in loso.WINDOW_SETS}

    runs = [
        {"row": "net", "scene": s, "seed": k, "scores": scores(0.5 + 0.1 * k)}
        for s in loso.SCENES
        for k in range(3)
    ]
    runs[0]["scores_ground"] = scores(0.9)
    base = [{"baseline": "b", "folds": {s: {"scores": scores(0.4)} for s in loso.SCENES}}]
    summary = loso.summarize(runs, base)
    cell = summary["with_groups"]["net"]["zara01"]["f1_23"]
    assert (
        cell["n"] == 3 and cell["mean"] == pytest.approx(0.6) and cell["std"] == pytest.approx(0.1)
    )
    assert loso.learned_rows(["net"], summary) == ["net", "net +ground"]
    table = loso.markdown_table(summary, "with_groups", ["net", "baseline:b"])
    assert "| net | .600 ± .100 | .600 ± .100 | .600 ± .100 | .600 |" in table
    assert "| baseline:b | .400 | .400 | .400 | .400 |" in table
    means = loso.mean_table(summary)
    check = loso.beats_every_baseline(means, ["baseline:b"], "net")
    assert check["passed"] is True and "(baseline:b)" in check["detail"]
    assert loso.spread([])["mean"] is None and loso.fmt(None) == "-" and loso.fmt(0.85) == ".850"
