"""benchmarks.sim_to_real: the "Done when" checks on hand-made tables, the baselines'
tuning never reading the held-out scene, argument checks, and a --quick run end to end
(JSON structure, resumption)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from groupdet.checkpoint import K_MODES
from groupdet.datasets.biwi import ucy_scene_dir

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bench():
    import benchmarks.sim_to_real

    return benchmarks.sim_to_real


def _toy_sim_scene(d: Path, seed: int = 0) -> Path:
    """An ETH/UCY-format scene: 6 pairs walking abreast 0.8 m apart and 5 people alone,
    40 annotation steps (10 video frames each)."""
    rng = np.random.default_rng(seed)
    rows, groups, pid = [], [], 1
    for _ in range(6):
        start, v = rng.uniform(-8, 8, 2), rng.normal(0, 1, 2)
        v = 1.2 * v / np.linalg.norm(v)
        side = np.array([-v[1], v[0]]) / 1.2 * 0.4
        groups.append([pid, pid + 1])
        for offset in (side, -side):
            for s in range(40):
                x, y = start + offset + v * s * 0.4 + rng.normal(0, 0.03, 2)
                rows.append((10 * s, pid, x, y))
            pid += 1
    for _ in range(5):
        start, v = rng.uniform(-8, 8, 2), rng.normal(0, 1, 2)
        for s in range(40):
            x, y = start + v * s * 0.4
            rows.append((10 * s, pid, x, y))
        pid += 1
    d.mkdir(parents=True)
    rows.sort()
    (d / "obsmat.txt").write_text(
        "\n".join(
            " ".join(f"{v:.6e}" for v in (f, i, x, 0.0, y, 0.0, 0.0, 0.0)) for f, i, x, y in rows
        )
        + "\n"
    )
    (d / "groups.txt").write_text("\n".join(" ".join(map(str, g)) for g in groups) + "\n")
    return d


SCENES = ("zara01", "zara02", "students03")


def _held(bench, model, scene="zara02"):
    """The scores of model spec ``model`` on ``scene`` as a --quick cell reads them."""
    from groupdet.loso import evaluate_held_out, scores_of

    return scores_of(evaluate_held_out(model, scene, bench.QUICK_DATA.max_eval_windows)[0])


def _table(**rows):
    """``{row: {scene: F1}}``; the ``sim+real`` values are the learned detector's row too
    (``sim+real +ground``: the same checkpoints read with the ground-plane symmetry)."""
    t = {name.replace("_", "+"): dict(zip(SCENES, vals)) for name, vals in rows.items()}
    if "sim+real" in t:
        t["sim+real +ground"] = dict(t["sim+real"])
    return t


def test_checks_pass_on_a_table_that_meets_them(bench):
    t = _table(sim_real=(0.91, 0.85, 0.88), real=(0.90, 0.84, 0.87), sim=(0.86, 0.80, 0.83))
    t["baseline:a"] = dict(zip(SCENES, (0.90, 0.84, 0.87)))
    t["baseline:b"] = dict(zip(SCENES, (0.85, 0.849, 0.80)))
    checks = bench.done_checks(t, ["baseline:a", "baseline:b"])
    assert [c["passed"] for c in checks] == [True, True, True]
    assert "0.850 vs 0.849 (baseline:b)" in checks[0]["detail"]


def test_checks_fail_on_one_scene_and_on_ties(bench):
    t = _table(sim_real=(0.91, 0.85, 0.88), real=(0.90, 0.85, 0.87), sim=(0.86, 0.80, 0.82))
    t["baseline:a"] = dict(zip(SCENES, (0.90, 0.86, 0.87)))
    checks = bench.done_checks(t, ["baseline:a"])
    # zara02: .85 < .86 (baseline) and .85 == .85 (real: a tie is not a win);
    # students03: .82 < .95 x .87 = .8265.
    assert [c["passed"] for c in checks] == [False, False, False]
    # Exactly 95 % passes the third check.
    t = _table(sim_real=(1, 1, 1), real=(0.8, 0.8, 0.8), sim=(0.76, 0.76, 0.76))
    assert bench.done_checks(t, [])[2]["passed"] is True


def test_checks_say_skip_when_a_row_or_scene_is_missing(bench):
    t = _table(sim_real=(0.91, 0.85, 0.88), real=(0.90, 0.84, 0.87))
    del t["real"]["zara02"]
    checks = bench.done_checks(t, [])
    assert [c["passed"] for c in checks] == [None, None, None]
    assert "zara02 missing" in checks[1]["detail"]


def test_spread_and_summary(bench):
    s = bench.spread([0.8, 0.9, None, 1.0])
    assert s["n"] == 3 and s["min"] == 0.8 and s["max"] == 1.0
    assert s["mean"] == pytest.approx(0.9) and s["std"] == pytest.approx(0.1)
    assert bench.spread([0.5])["std"] == 0.0 and bench.spread([])["mean"] is None


def test_baseline_choice_never_reads_the_held_out_scene(bench):
    grid = [
        {"params": {"t": 1}, "f1": {"zara01": 0.99, "zara02": 0.50, "students03": 0.50}},
        {"params": {"t": 2}, "f1": {"zara01": 0.10, "zara02": 0.70, "students03": 0.70}},
        {"params": {"t": 3}, "f1": {"zara01": 0.10, "zara02": 0.70, "students03": 0.70}},
    ]
    assert bench.pick_params(grid, "zara01") == 1  # first of the tie, zara01's .99 unseen
    assert bench.pick_params(grid, "zara02") == 0


def test_a_row_is_a_recipe_plus_overrides(bench):
    from benchmarks.recipes import row_recipe

    shipped = row_recipe("shipped")
    assert (shipped.model.dim, shipped.model.layers, shipped.model.heads) == (32, 2, 4)
    assert shipped.train.affinity_prior == 0.05 and shipped.train.loss.per_window
    assert shipped.train.augment.crop == 24 and shipped.key_every == 3
    assert shipped.train.k_mode is None and shipped.train.threads == 1
    r = row_recipe("shipped", ["model.ablation=gat", "optim.epochs=50", "selection.k=linkage"])
    assert r.model.gat and r.train.epochs == 50 and r.train.k_mode == "linkage"
    for bad, hint in (
        (["model.dimm=8"], "model.dimm: unknown key 'dimm'; did you mean 'dim'"),
        (["model.dim"], "expected KEY.PATH=VALUE"),
        (["model.dim=30", "model.heads=4"], "heads"),
        (["model.ablation=gatt"], "model.ablation: expected one of 'none', 'gat'"),
        (["seed=3"], "--seeds"),
        (["data.val=biwi:x"], "--val"),
    ):
        with pytest.raises(ValueError, match=hint):
            row_recipe("shipped", bad)
    with pytest.raises(ValueError, match="did you mean 'shipped'"):
        row_recipe("shiped")
    # Without validation data a row that chooses k on validation fixes it a priori.
    row = next(r for r in bench.ROWS if r.name == "sim+real")
    assert bench.resolve_row(row, None, False, val=False).train.k_mode == bench.A_PRIORI_K_MODE
    assert bench.resolve_row(row, None, False, val=True).train.k_mode is None
    names = [row.name for row in bench.ROWS]
    assert names[:4] == ["sim+real", "real", "sim", "paper-size"]
    assert {"gat", "no_euclidean", "no_motion", "no_residual"} <= set(names)
    # The shipped recipe is a row, with nothing overridden.
    assert next(r for r in bench.ROWS if r.name == "prior per-window").overrides == ()


def test_arguments_are_checked_before_any_work(bench, tmp_path, capsys):
    sim = _toy_sim_scene(tmp_path / "sim")
    cases = [
        (["--json", str(tmp_path / "nope" / "o.json")], "does not exist"),
        (["--json", str(tmp_path)], "is a folder"),
        (["--json", str(tmp_path / "o.json"), "--rows", "real,reel"], "did you mean 'real'"),
        (["--json", str(tmp_path / "o.json"), "--seeds", "0,x"], "--seeds"),
        (["--json", str(tmp_path / "o.json"), "--workers", "0"], "--workers"),
        (["--json", str(tmp_path / "o.json"), "--epochs", "0"], "--epochs"),
        (["--json", str(tmp_path / "o.json"), "--select", "inner"], "unrecognized arguments"),
        (["--json", str(tmp_path / "o.json")], "--sim SPEC"),
        (
            ["--json", str(tmp_path / "o.json"), "--sim", f"biwi:{sim}", "--val", "ucy:zara01"],
            "test scenes",
        ),
        (
            ["--json", str(tmp_path / "o.json"), "--sim", f"biwi:{tmp_path / 'missing'}"],
            "does not exist",
        ),
        (
            ["--json", str(tmp_path / "o.json"), "--sim", "ucy:zara02"],
            "test scenes",
        ),
        (
            ["--json", str(tmp_path / "o.json"), "--sim", f"biwi:{ucy_scene_dir('zara02')}"],
            "a bundled UCY scene",
        ),
        (
            ["--json", str(tmp_path / "o.json"), "--sim", f"biwi:{tmp_path}/{{held_out}}"],
            f"{tmp_path}/zara01 does not exist",
        ),
        (
            [
                "--json",
                str(tmp_path / "o.json"),
                "--sim",
                f"biwi:{sim}",
                "--val",
                f"biwi:{tmp_path}/{{held_out}}",
            ],
            "is for --sim only",
        ),
    ]
    for argv, msg in cases:
        with pytest.raises(SystemExit) as exc:
            bench.main(argv + ["--runs", str(tmp_path / "runs")])
        assert exc.value.code == 2
        assert msg in capsys.readouterr().err
    assert not (tmp_path / "runs").exists() and not (tmp_path / "o.json").exists()


def test_quick_run_end_to_end_and_resume(bench, tmp_path, capsys):
    sim = _toy_sim_scene(tmp_path / "sim")
    val = _toy_sim_scene(tmp_path / "val", seed=1)
    out = tmp_path / "out.json"
    argv = [
        "--json",
        str(out),
        "--quick",
        "--rows",
        "sim+real,real,sim",
        "--sim",
        f"biwi:{sim}@0.5",
        "--val",
        f"biwi:{val}",
        "--runs",
        str(tmp_path / "runs"),
    ]
    assert bench.main(argv) == 0
    printed = capsys.readouterr().out
    assert "windows with a labelled group" in printed and "| sim+real |" in printed
    assert sum(line[:4] in ("PASS", "FAIL") for line in printed.splitlines()) == 3
    d = json.loads(out.read_text())
    assert d["quick"] and d["protocol"]["val"] == [f"biwi:{val}"]
    assert len(d["runs"]) == 9  # 3 rows x 3 scenes x 1 seed
    for r in d["runs"]:
        assert set(r["scores"]) == {"with_groups", "all"}
        assert set(r["scores"]["with_groups"]) >= set(bench.METRICS)
        assert set(r["scores_ground"]) == {
            "with_groups",
            "all",
        }  # the same checkpoint, symmetric reading
        assert r["chosen"]["epoch"] == 1 and r["chosen"]["k_mode"] in K_MODES
        assert r["chosen"]["k_rule"] == "best on --val" and r["chosen"]["selection"] == "sim-val"
        names = [s["name"] for s in r["train_sets"]]
        assert f"ucy:{r['scene']}" not in names  # never trained on the held-out scene
        assert (f"biwi:{sim}" in names) == (r["row"] != "real")
        assert r["val"]["specs"] == [f"biwi:{val}"]  # chosen on --val, not on a UCY scene
    # The simulated-only row trains one run and scores it on each held-out scene.
    sim_runs = [r for r in d["runs"] if r["row"] == "sim"]
    assert sum("trained_in" in r for r in sim_runs) == 2
    assert {b["baseline"] for b in d["baselines"]} == {"giou", "proximity", "coherent", "threshold"}
    for b in d["baselines"]:
        for scene, fold in b["folds"].items():
            assert scene not in fold["tuned_on"] and set(fold["scores"]) == {"with_groups", "all"}
    cell = d["summary"]["with_groups"]["sim+real"]["zara01"]["f1_23"]
    assert set(cell) == {"mean", "std", "min", "max", "n"} and cell["n"] == 1
    ground = d["summary"]["with_groups"]["sim+real" + bench.GROUND_SUFFIX]["zara01"]["f1_23"]
    assert ground["mean"] == d["runs"][0]["scores_ground"]["with_groups"]["f1_23"]
    assert "| sim+real +ground |" in printed
    assert [c["passed"] in (True, False) for c in d["checks"]] == [True] * 3
    # The README block comes from the JSON: every row and the checks, between the markers only.
    from benchmarks.results import render_table as render

    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{render.BEGIN}\nold table\n{render.END}\nrest\n")
    assert render.main([str(out), "--write", str(readme)]) == 0
    text = readme.read_text()
    assert (
        "old table" not in text
        and text.startswith("intro\n")
        and text.endswith(f"{render.END}\nrest\n")
    )
    cell = d["summary"]["with_groups"]["real"]["students03"]["f1_23"]["mean"]
    assert (
        "| real | " in text
        and bench.fmt(cell) in text
        and text.count("**PASS**") + text.count("**FAIL**") == 3
    )
    readme.write_text("no markers\n")
    assert (
        render.main([str(out), "--write", str(readme)]) == 2
        and readme.read_text() == "no markers\n"
    )
    # Rerun: every finished run is skipped, same scores.
    assert bench.main(argv + ["--no-baselines"]) == 0
    again = json.loads(out.read_text())
    assert all(r["status"] == "skipped (done)" for r in again["runs"]) and again["baselines"] == []
    assert [r["scores"] for r in again["runs"]] == [r["scores"] for r in d["runs"]]
    # A cell finished before the symmetric scoring existed gets it on the rerun, from its checkpoint.
    done = Path(d["runs"][0]["run_dir"]) / "done.json"
    record = json.loads(done.read_text())
    del record["scores_ground"]
    done.write_text(json.dumps(record))
    assert bench.main(argv + ["--no-baselines"]) == 0
    assert json.loads(done.read_text())["scores_ground"] == d["runs"][0]["scores_ground"]
    # A run folder made with other settings is refused, before any work.
    with pytest.raises(SystemExit) as exc:
        bench.main([f"biwi:{sim}@0.25" if a == f"biwi:{sim}@0.5" else a for a in argv])
    assert exc.value.code == 2 and "other settings" in capsys.readouterr().err


def test_family_checks_read_each_familys_own_rows(bench):
    fam = bench.CHECK_FAMILIES["prior per-window"]
    t = {
        fam["detector"]: dict(zip(SCENES, (0.95, 0.95, 0.95))),
        fam["sim+real"]: dict(zip(SCENES, (0.9, 0.9, 0.9))),
        fam["real"]: dict(zip(SCENES, (0.8, 0.8, 0.8))),
        fam["sim"]: dict(zip(SCENES, (0.7, 0.8, 0.8))),
        "baseline:a": dict(zip(SCENES, (0.9, 0.9, 0.9))),
    }
    checks = bench.family_checks(t, ["baseline:a"], [fam["sim+real"], fam["real"], fam["sim"]])
    # The default recipe's checks always (SKIP: its rows are missing), then the family's.
    assert [(c["family"], c["passed"]) for c in checks] == [("default recipe", None)] * 3 + [
        ("prior per-window", True),
        ("prior per-window", True),
        ("prior per-window", False),
    ]  # zara01: .7 < .95 x .8
    assert "sim prior per-window reaches 95%" in checks[5]["name"]
    # A family with a row not run is left out.
    assert len(bench.family_checks(t, ["baseline:a"], [fam["sim+real"], fam["real"]])) == 3


def test_rows_without_real_data_train_once_per_seed(bench, tmp_path, capsys):
    sim = _toy_sim_scene(tmp_path / "sim")
    val = _toy_sim_scene(tmp_path / "val", seed=1)
    out = tmp_path / "out.json"
    argv = [
        "--json",
        str(out),
        "--quick",
        "--rows",
        "prior per-window,real prior per-window,sim prior per-window",
        "--sim",
        f"biwi:{sim}@0.5",
        "--val",
        f"biwi:{val}",
        "--runs",
        str(tmp_path / "runs"),
        "--no-baselines",
    ]
    assert bench.main(argv) == 0
    printed = capsys.readouterr().out
    d = json.loads(out.read_text())
    assert d["protocol"]["sim"] == [{"spec": f"biwi:{sim}", "weight": 0.5}]
    by = {(r["row"], r["scene"]): r for r in d["runs"]}
    for (row, scene), r in by.items():
        names = [s["name"] for s in r["train_sets"]]
        assert (f"biwi:{sim}" in names) == (not row.startswith("real"))
        assert (f"ucy:{scene}" not in names) and (
            ("ucy:zara01" in names or "ucy:zara02" in names) == (not row.startswith("sim"))
        )
    # sim only: one run (the first scene's), scored by the other cells on their own scenes.
    owner = by[("sim prior per-window", "zara01")]
    assert owner["status"] == "trained" and "trained_in" not in owner
    for scene in ("zara02", "students03"):
        r = by[("sim prior per-window", scene)]
        assert (
            r["status"] == "shared"
            and r["trained_in"] == owner["run_dir"]
            and r["timings"]["train_s"] == 0.0
        )
        assert r["chosen"] == owner["chosen"] and set(r["scores_ground"]) == {"with_groups", "all"}
        assert (
            not (Path(r["run_dir"]) / "best.pt").exists()
            and (Path(r["run_dir"]) / "done.json").is_file()
        )
    # ... and the scores are its own scene's: the same checkpoint scored directly.
    from groupdet.loso import evaluate_held_out, scores_of

    r = by[("sim prior per-window", "zara02")]
    best = str(Path(owner["run_dir"]) / "best.pt")
    report, _ = evaluate_held_out(best, "zara02", bench.QUICK_DATA.max_eval_windows)
    assert scores_of(report) == r["scores"]
    assert (
        sum(
            line.startswith(("PASS  [prior per-window]", "FAIL  [prior per-window]"))
            for line in printed.splitlines()
        )
        == 3
    )
    # The README's provenance line counts the data arguments and hides this machine's paths.
    from benchmarks.results import render_table as render

    short = render.short_command(d["command"])
    assert "1 x --sim SPEC 1 x --val SPEC" in short and str(tmp_path) not in short
    # Rerun: all skipped.
    assert bench.main(argv) == 0
    assert all(r["status"] == "skipped (done)" for r in json.loads(out.read_text())["runs"])


def test_simulated_data_made_per_fold_trains_per_fold(bench, tmp_path):
    """A --sim spec with {held_out}: each cell trains on its own fold's sequence, and the
    simulated-only row, whose data now differ between folds, trains one run per fold."""
    for i, scene in enumerate(("zara01", "zara02")):
        _toy_sim_scene(tmp_path / "fit" / scene, seed=10 + i)
    val = _toy_sim_scene(tmp_path / "val", seed=1)
    out = tmp_path / "out.json"
    argv = [
        "--json",
        str(out),
        "--quick",
        "--seeds",
        "0",
        "--scenes",
        "zara01,zara02",
        "--rows",
        "prior per-window,sim prior per-window",
        "--sim",
        f"biwi:{tmp_path}/fit/{{held_out}}@0.5",
        "--val",
        f"biwi:{val}",
        "--runs",
        str(tmp_path / "runs"),
        "--no-baselines",
    ]
    assert bench.main(argv) == 0
    d = json.loads(out.read_text())
    assert d["protocol"]["sim"] == [{"spec": f"biwi:{tmp_path}/fit/{{held_out}}", "weight": 0.5}]
    by = {(r["row"], r["scene"]): r for r in d["runs"]}
    for (_row, scene), r in by.items():
        sims = [s for s in r["train_sets"] if s["name"].startswith("biwi:")]
        assert [s["name"] for s in sims] == [f"biwi:{tmp_path}/fit/{scene}"]
    for scene in ("zara01", "zara02"):
        r = by[("sim prior per-window", scene)]
        assert (
            r["status"] == "trained"
            and "trained_in" not in r
            and (Path(r["run_dir"]) / "best.pt").is_file()
        )


def test_an_ensemble_row_averages_its_base_rows_runs_of_three_seeds(bench, tmp_path, monkeypatch):
    sim = _toy_sim_scene(tmp_path / "sim")
    val = _toy_sim_scene(tmp_path / "val", seed=1)
    out, runs = tmp_path / "out.json", tmp_path / "runs"
    argv = [
        "--json",
        str(out),
        "--quick",
        "--rows",
        "prior per-window,prior per-window x3",
        "--seeds",
        "1",
        "--sim",
        f"biwi:{sim}",
        "--val",
        f"biwi:{val}",
        "--runs",
        str(runs),
        "--no-baselines",
        "--scenes",
        "zara02",
    ]
    assert bench.main(argv) == 0
    d = json.loads(out.read_text())
    by = {r["row"]: r for r in d["runs"]}
    ens, base = by["prior per-window x3"], by["prior per-window"]
    # Members: the base row's runs of seeds 1, 4, 7, in its own folders; seed 1 is the base row's cell.
    assert [m["seed"] for m in ens["members"]] == [1, 4, 7]
    assert [m["run_dir"] for m in ens["members"]] == [
        str(runs / "prior per-window" / "zara02" / f"seed{s}") for s in (1, 4, 7)
    ]
    assert ens["members"][0]["f1_23"] == base["scores"]["with_groups"]["f1_23"]
    # Its scores are those of the ensemble of the three checkpoints, as trained and with the symmetry.
    from groupdet.detector import load_ensemble

    spec = "ensemble:" + ",".join(str(Path(m["run_dir"]) / "best.pt") for m in ens["members"])
    cell = {"scene": "zara02", "data": bench.QUICK_DATA}
    assert _held(bench, spec) == ens["scores"]
    assert _held(bench, spec + "#symmetry=ground") == ens["scores_ground"]
    assert ens["chosen"]["k_mode"] == load_ensemble(spec).k_mode
    assert "prior per-window x3 +ground" in d["summary"]["with_groups"]
    # Rerun: nothing trained again; a member trained earlier is read, not retrained.
    assert bench.main(argv) == 0
    assert all(r["status"] == "skipped (done)" for r in json.loads(out.read_text())["runs"])
    # The cut row: the base row's run of the same seed, read by linkage at the cut best on --val.
    argv_cut = [
        a if a != "prior per-window,prior per-window x3" else "prior per-window cut" for a in argv
    ]
    assert bench.main(argv_cut) == 0
    r = json.loads(out.read_text())["runs"][0]
    by_cut = r["chosen"]["val_f1_23_by_cut"]
    cut = r["chosen"]["linkage_cut"]
    assert r["members"][0]["seed"] == 1 and by_cut[f"{cut:g}"] == max(by_cut.values())
    cell = {"scene": "zara02", "data": bench.QUICK_DATA, "val": [f"biwi:{val}"]}
    best = Path(r["members"][0]["run_dir"]) / "best.pt"
    assert bench.choose_cut(best, cell) == (cut, by_cut)
    assert _held(bench, f"{best}#linkage@{cut:g}") == r["scores"]
    with pytest.raises(SystemExit) as exc:  # the cut is chosen on --val: without it, refused
        bench.main([a for a in argv_cut if a not in ("--val", f"biwi:{val}")])
    assert exc.value.code == 2
    # The blend row: the same run's affinity averaged with the baseline's, at the parameters
    # best on the two training scenes. A grid whose best point differs with the held-out scene:
    f1 = {"zara01": 0.9, "zara02": 0.1, "students03": 0.1}
    grid = (
        {"params": {"threshold": 1.5, "linkage": "average"}, "f1": f1},
        {
            "params": {"threshold": 3.0, "linkage": "single"},
            "f1": {**f1, "zara01": 0.1, "zara02": 0.9},
        },
    )
    monkeypatch.setattr(bench, "_tuning_grid", lambda name, quick, limit: grid)
    assert (
        bench.tuned_params("proximity", "zara01")["threshold"] == 3.0
    )  # the zara02 + students03 best
    assert bench.tuned_params("proximity", "zara02")["threshold"] == 1.5
    argv_blend = [
        a if a != "prior per-window,prior per-window x3" else "prior per-window + proximity"
        for a in argv
    ]
    assert bench.main(argv_blend) == 0
    r = json.loads(out.read_text())["runs"][0]
    assert (
        r["chosen"]["blend"]["params"] == {"threshold": 1.5, "linkage": "average"}
        and r["chosen"]["k_mode"] == "linkage"
    )
    partner = "baseline:proximity?threshold=1.5&linkage=average"
    models = r["chosen"]["blend"]["models"]
    assert models == {
        "as_trained": f"blend:{best};{partner}",
        "ground": f"blend:{best}#symmetry=ground;{partner}",
    }
    assert _held(bench, models["as_trained"]) == r["scores"]
    assert _held(bench, models["ground"]) == r["scores_ground"]
    # The symmetric reading is the ground spec's, not the as-trained spec's (two baselines that differ).
    tight, loose = "baseline:proximity?threshold=1.0", "baseline:proximity?threshold=5.0"
    held, _ = bench._held_out_scores(tight, cell, loose)
    assert held["scores"] == _held(bench, tight)
    assert held["scores_ground"] == _held(bench, loose) != held["scores"]


def test_runs_best_at_their_first_epoch_are_flagged(bench):
    def run(row, seed, epoch, epochs=25, **extra):
        return {
            "row": row,
            "scene": "zara01",
            "seed": seed,
            "chosen": {"epoch": epoch, "epochs": epochs, "selection": "sim-val"},
            **extra,
        }

    runs = [
        run("sim", 0, 17),
        run("sim", 1, 1),
        run("sim", 1, 1, trained_in="x"),  # a shared cell: its owner is listed
        run("sim", 2, 1, epochs=1),  # one epoch only: nothing to say
        {**run("x3", 0, 1), "members": []},  # an ensemble: its members are runs of their own
    ]
    assert bench.stuck_runs(runs) == ["sim/zara01/seed1"]


def test_every_baseline_has_a_tuning_grid(bench):
    from groupdet.baselines import BASELINES, TUNING_GRIDS

    assert set(TUNING_GRIDS) == set(BASELINES)
    for name, cls in BASELINES.items():
        for params in bench.grid_points(name, quick=True):
            cls(**params)  # every point is a valid parameter set
        assert len(bench.grid_points(name, quick=False)) == int(
            np.prod([len(v) for v in TUNING_GRIDS[name].values()])
        )


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states from /proc")
def test_a_worker_exits_when_the_script_is_killed():
    # kill (or kill -9) of the script does not reach its workers as Ctrl-C does; a worker
    # left training would share its run folder with the rerun.
    code = (
        "import concurrent.futures as cf, multiprocessing, os, sys, time\n"
        "import benchmarks.sim_to_real as bench\n"
        "pool = cf.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context('spawn'),\n"
        "                              initializer=bench._init_worker, initargs=(True,))\n"
        "print(pool.submit(os.getpid).result(), flush=True)\n"
        "pool.submit(time.sleep, 120)\n"
        "time.sleep(120)\n"
    )
    script = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
        cwd=ROOT,
    )
    try:
        worker = int(script.stdout.readline())
        assert _alive(worker)
        script.send_signal(signal.SIGKILL)
        script.wait()
        deadline = time.monotonic() + 20
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(worker), "the worker outlived the killed script"
    finally:
        try:
            os.killpg(script.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_spacing_rows_read_their_base_rows_runs_on_the_adapted_scene(bench, tmp_path):
    """A row with adapt_spacing reads its base row's run of the seed (simulated-only ones
    shared across scenes) on the held-out scene scaled to the training windows' spacing; the
    baselines are read adapted too, with the parameters tuned on the unadapted scenes."""
    from groupdet.loso import evaluate_held_out, scores_of
    from groupdet.loso import samples as cut
    from groupdet.spacing import median_spacing

    sim = _toy_sim_scene(tmp_path / "sim")
    val = _toy_sim_scene(tmp_path / "val", seed=1)
    out, runs = tmp_path / "out.json", tmp_path / "runs"
    rows = (
        "prior per-window,prior per-window spacing,real prior per-window,real prior per-window spacing,"
        "sim prior per-window,sim prior per-window spacing"
    )
    argv = [
        "--json",
        str(out),
        "--quick",
        "--rows",
        rows,
        "--seeds",
        "0",
        "--scenes",
        "zara01,zara02",
        "--sim",
        f"biwi:{sim}",
        "--val",
        f"biwi:{val}",
        "--runs",
        str(runs),
    ]
    assert bench.main(argv) == 0
    d = json.loads(out.read_text())
    by = {(r["row"], r["scene"]): r for r in d["runs"]}
    row_of = {r.name: r for r in bench.ROWS}
    limit = bench.QUICK_DATA.max_eval_windows
    for base in ("prior per-window", "real prior per-window", "sim prior per-window"):
        for scene in ("zara01", "zara02"):
            plain, adapted = by[(base, scene)], by[(base + " spacing", scene)]
            trained = Path(plain.get("trained_in") or plain["run_dir"])
            assert (
                adapted["members"][0]["run_dir"] == plain["run_dir"]
                and adapted["status"] == "scored"
            )
            # The target is the training windows' spacing; the held-out scene's own is measured unlabelled.
            cell = {
                "row": base,
                "recipe": bench.resolve_row(row_of[base], None, True, val=True),
                "data": bench.QUICK_DATA,
                "train_sets": [(s["name"], s["weight"]) for s in plain["train_sets"]],
                "val": [f"biwi:{val}"],
            }
            target = bench.training_spacing(cell)
            samples = cut(f"ucy:{scene}", None, limit)
            how = adapted["spacing"]
            assert how["target_m"] == target and how["measured_m"] == median_spacing(
                s.window for s in samples
            )
            assert how["factor"] == pytest.approx(target / how["measured_m"])
            report, _ = evaluate_held_out(str(trained / "best.pt"), scene, limit, target)
            again = scores_of(report)
            assert again == adapted["scores"]
    # Simulated-only: the base run trained once (zara01's), the spacing rows read that run.
    assert (
        by[("sim prior per-window", "zara02")]["trained_in"]
        == by[("sim prior per-window", "zara01")]["run_dir"]
    )
    assert not (runs / "sim prior per-window spacing" / "zara02" / "seed0" / "best.pt").exists()
    # Baselines: an adapted reading per fold, target the two training scenes' spacing.
    prox = next(b for b in d["baselines"] if b["baseline"] == "proximity")
    fold = prox["folds"]["zara01"]
    others = [cut(f"ucy:{s}", None, limit) for s in ("zara02", "students03")]
    assert fold["spacing"]["target_m"] == median_spacing(s.window for o in others for s in o)
    assert "baseline:proximity spacing" in d["summary"]["with_groups"]
    family = [
        c for c in d["checks"] if c["family"] == "prior per-window, spacing adapted at test time"
    ]
    assert [c["name"].split(" ")[0] for c in family] == ["learned", "prior", "sim"]
    # Check 1 holds the detector against the adapted baselines too.
    table = bench.mean_table(d["summary"])
    for scene in ("zara01", "zara02"):
        rivals = {
            k: v[scene]
            for k, v in table.items()
            if (k.startswith("baseline:") or k in bench.REFERENCE) and scene in v
        }
        assert any(k.endswith(" spacing") for k in rivals)
        assert f"({max(rivals, key=rivals.get)})" in family[0]["detail"]
    # Rerun: nothing trained or scored again. A simulated-only spacing row without its base row is refused.
    assert bench.main(argv) == 0
    assert all(r["status"] == "skipped (done)" for r in json.loads(out.read_text())["runs"])
    with pytest.raises(SystemExit) as exc:
        bench.main([a if a != rows else "sim prior per-window spacing" for a in argv])
    assert exc.value.code == 2


def test_settings_added_or_retired_later_keep_earlier_runs_fingerprints(bench):
    """A run folder made before a setting existed, or while a since retired option was still
    there, stays valid while that setting is at the value that behaves as today; a run with a
    retired option switched on keeps a fingerprint of its own."""
    row = next(r for r in bench.ROWS if r.name == "prior per-window")
    recipe = bench._recipe_record(bench.resolve_row(row, None, False, True), bench.DataSettings())
    assert "affinity_skip" not in recipe["model"] and "scale" not in recipe["train"]["augment"]
    before = json.loads(json.dumps(recipe))  # as an earlier version wrote it
    before["model"].update(affinity_skip=False, node_input="boxes", pair_features=False)
    before["train"].update(weight_ema=0.0, weight_decay=0.0)
    before["train"]["augment"]["scale"] = 0.0
    for added in ("switch", "truncate"):  # added after the runs: an earlier record lacks them
        del before["train"]["augment"][added]
    del before["train"]["symmetry"]
    before["train"]["loss"]["pos_weight"] = 1.0
    before["data"]["val_block"] = 0.0
    settings = {"row": "r", "seed": 0}
    fp = bench._fingerprint({**settings, "recipe": recipe})
    assert fp == bench._fingerprint({**settings, "recipe": before})
    scaled = json.loads(json.dumps(before))
    scaled["train"]["augment"]["scale"] = 0.3
    assert bench._fingerprint({**settings, "recipe": scaled}) != fp
    assert before["train"]["augment"]["scale"] == 0.0  # the caller's dict is not changed


@pytest.mark.parametrize(
    "name",
    ["sim_to_real_3seeds.json", "sim_to_real_constant_rate.json", "sim_to_real_spacing.json"],
)
def test_the_rows_recipes_are_those_of_the_recorded_runs(bench, name):
    """Every row a kept JSON recorded and the table still has resolves to the settings those
    runs were made with (the same run-folder fingerprint), so the recorded runs are this
    table's rows and a rerun finds their folders."""
    report = json.loads((ROOT / "benchmarks" / "results" / name).read_text())
    rows = {r.name: r for r in bench.ROWS}
    compared = 0
    for recorded in report["rows"]:
        if recorded["name"] not in rows:
            continue
        row = rows[recorded["name"]]
        recipe = bench.resolve_row(row, None, False, bool(report["protocol"]["val"]))
        new = bench._recipe_record(recipe, bench.DataSettings())
        assert bench._fingerprint({"recipe": recorded["recipe"]}) == bench._fingerprint(
            {"recipe": new}
        ), row.name
        compared += 1
    assert compared >= 1
