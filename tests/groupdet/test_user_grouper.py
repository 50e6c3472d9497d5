"""``MODULE:CLASS`` model specs: a user's own grouper class, wherever a model spec is taken."""

from __future__ import annotations

import json

import numpy as np
import pytest
import toy_groupers

from groupdet.cli import main as groupdet_main
from groupdet.errors import SpecError
from groupdet.registry import load_grouper, load_user_grouper


def test_user_class_without_arguments():
    g = load_grouper("toy_groupers:EveryoneTogether")
    assert isinstance(g, toy_groupers.EveryoneTogether)
    assert g.name == "everyone-together"


def test_user_class_with_parameters_read_by_type():
    g = load_grouper("toy_groupers:KeyFrameNeighbours?reach=2.5&label=wide&strict=true")
    assert isinstance(g, toy_groupers.KeyFrameNeighbours)
    assert (g.reach, g.label, g.strict, g.name) == (2.5, "wide", True, "key-frame-neighbours-wide")
    g = load_grouper("toy_groupers:KeyFrameNeighbours?reach=2")
    assert g.reach == 2.0 and isinstance(g.reach, float)


def test_predict_many_is_supplied_when_missing(toy_window=None):
    from groupdet.tracks import TrackWindow

    boxes = np.array([[[0, 0, 10, 40]], [[12, 0, 22, 40]], [[500, 0, 510, 40]]], np.float32)
    w = TrackWindow(
        boxes=boxes,
        present=np.ones((3, 1), bool),
        person_ids=np.arange(3),
        frames=np.array([0]),
        image_size=(1000, 100),
    )
    g = load_grouper("toy_groupers:EveryoneAlone")
    assert g.name == "everyone-alone"
    assert [p.labels.tolist() for p in g.predict_many([w, w])] == [[0, 1, 2]] * 2
    assert load_grouper("toy_groupers:KeyFrameNeighbours").predict(w).labels.tolist() == [0, 0, 1]


@pytest.mark.parametrize(
    "spec, match",
    [
        ("no_such_module_xyz:Thing", "no module named 'no_such_module_xyz'"),
        ("toy_groupers.sub:Thing", "no module named 'toy_groupers.sub'"),
        ("toy_groupers:EveryoneAlon", "has no class 'EveryoneAlon'; did you mean 'EveryoneAlone'"),
        ("toy_groupers:not_a_class", "is a function, expected a class"),
        ("toy_groupers:NoName", "not a Grouper: its 'name' is None"),
        ("toy_groupers:NoPredict", "not a Grouper: it has no predict"),
        ("toy_groupers:Exploding", r"raised RuntimeError: no weights here"),
        (
            "toy_groupers:KeyFrameNeighbours?reech=2",
            "KeyFrameNeighbours.reech: unknown key 'reech'; did you mean 'reach'",
        ),
        (
            "toy_groupers:KeyFrameNeighbours?reach=wide",
            "KeyFrameNeighbours.reach: expected a finite number, got .wide.",
        ),
        (
            "toy_groupers:KeyFrameNeighbours?reach=-1",
            "raised ValueError: reach: expected a number > 0",
        ),
        ("toy_groupers:KeyFrameNeighbours?reach", "expected KEY=VALUE"),
    ],
)
def test_user_spec_errors(spec, match):
    with pytest.raises(SpecError, match=match):
        load_grouper(spec)


def test_module_failing_to_import_says_why(tmp_path, monkeypatch):
    (tmp_path / "broken_user_mod.py").write_text("import surely_missing_dependency_abc\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(
        SpecError,
        match="importing module 'broken_user_mod' failed: No module named 'surely_missing_dependency_abc'",
    ):
        load_user_grouper("broken_user_mod:Anything")


def test_module_in_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "cwd_groupers_mod.py").write_text(
        "from toy_groupers import EveryoneAlone\nclass Mine(EveryoneAlone):\n    name = 'mine'\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(
        "sys.path", [p for p in __import__("sys").path if p not in ("", ".", str(tmp_path))]
    )
    assert load_grouper("cwd_groupers_mod:Mine").name == "mine"


def test_baseline_and_unknown_forms_unchanged():
    assert load_grouper("baseline:giou").name == "baseline:giou"
    with pytest.raises(SpecError, match="MODULE:CLASS"):
        load_grouper("surely-not-a-file.pt")
    with pytest.raises(SpecError, match="MODULE:CLASS"):
        load_grouper("not a:spec")


def test_groupdet_eval_takes_a_user_class(tmp_path, capsys):
    out = tmp_path / "scores.json"
    assert (
        groupdet_main(
            [
                "eval",
                "--data",
                "ucy:zara01",
                "--model",
                "toy_groupers:EveryoneAlone",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    report = json.loads(out.read_text())
    assert report["model"] == "toy_groupers:EveryoneAlone"
    assert (
        groupdet_main(["eval", "--data", "ucy:zara01", "--model", "toy_groupers:Nope"]) == 2
    )  # input errors exit 2, as in simcrowd
    assert "has no class 'Nope'" in capsys.readouterr().err
