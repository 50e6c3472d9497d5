"""benchmarks/unseen_scene.py: the shipped detector and every baseline scored once on
labelled ETH/UCY-format scenes never trained on, the bundled UCY scenes refused."""

from __future__ import annotations

import importlib
import json
import shutil

import pytest

from groupdet.datasets.biwi import ucy_scene_dir
from tests.helpers.pairs_scene import pairs_scene


@pytest.fixture(scope="module")
def unseen():
    return importlib.import_module("benchmarks.unseen_scene")


def test_every_model_is_scored_on_every_scene_and_the_json_says_so(unseen, tmp_path, capsys):
    a, b = pairs_scene(tmp_path / "a", stranger=True), pairs_scene(tmp_path / "b", gap=0.8)
    out = tmp_path / "out.json"
    assert unseen.main([f"biwi:{a}", f"biwi:{b}", "--json", str(out), "--no-progress"]) == 0
    d = json.loads(out.read_text())
    assert d["models"] == list(unseen.MODELS) and list(d["scenes"]) == [f"biwi:{a}", f"biwi:{b}"]
    for scene in d["scenes"].values():
        assert set(scene) == set(unseen.MODELS)
        for m in (
            scene.values()
        ):  # 20 steps of 0.4 s: windows at the evaluation key frames, all with a pair
            assert (
                m["with_groups"]["windows"] == m["all"]["windows"] > 0
                and 0.0 <= m["with_groups"]["f1_23"] <= 1.0
            )
    # Pairs 1 m apart and a stranger far from both: the proximity baseline groups them all right.
    assert d["scenes"][f"biwi:{a}"]["baseline:proximity"]["with_groups"]["f1_23"] == 1.0
    assert d["check"] == unseen.check(d["scenes"])
    printed = capsys.readouterr().out
    assert "| baseline:coherent |" in printed and ("PASS  " in printed or "FAIL  " in printed)


def test_the_check_is_strict_and_skips_a_scene_without_labelled_groups(unseen):
    def row(det, best):
        r = {m: {"with_groups": {"f1_23": 0.5}} for m in unseen.MODELS}
        r[unseen.DETECTOR] = {"with_groups": {"f1_23": det}}
        r["baseline:coherent"] = {"with_groups": {"f1_23": best}}
        return r

    assert unseen.check({"s": row(0.91, 0.90), "t": row(0.80, 0.70)})["passed"] is True
    c = unseen.check({"s": row(0.90, 0.90), "t": row(0.80, 0.70)})
    assert c["passed"] is False and "s 0.900 vs 0.900 (baseline:coherent)" in c["detail"]
    assert unseen.check({"s": row(None, 0.9)})["passed"] is None


@pytest.mark.parametrize(
    "make, expected",
    [
        (lambda p: "ucy:zara01", "trained on the bundled UCY scenes"),
        (
            lambda p: f"biwi:{shutil.copytree(ucy_scene_dir('zara02'), p / 'copy')}",
            "the bundled UCY scene zara02",
        ),
        (lambda p: f"biwi:{pairs_scene(p / 's')}:image", "world mode"),
        (lambda p: f"biwi:{p / 'nowhere'}", "does not exist"),
        (lambda p: f"jrdb:{p}", "expected biwi:SCENE_DIR"),
    ],
)
def test_bad_scenes_are_refused_before_any_work(unseen, tmp_path, capsys, make, expected):
    out = tmp_path / "out.json"
    with pytest.raises(SystemExit) as exc:
        unseen.main([make(tmp_path), "--json", str(out)])
    assert exc.value.code == 2 and expected in capsys.readouterr().err and not out.exists()


def test_unlabelled_scene_twice_given_and_missing_output_folder_are_refused(
    unseen, tmp_path, capsys
):
    s = pairs_scene(tmp_path / "s")
    bare = pairs_scene(tmp_path / "bare")
    (bare / "groups.txt").unlink()
    for argv, expected in (
        ([f"biwi:{bare}"], "needs group labels"),
        ([f"biwi:{s}", f"biwi:{s}"], "given twice"),
        ([f"biwi:{s}", "--json", str(tmp_path / "no" / "o.json")], "folder does not exist"),
    ):
        with pytest.raises(SystemExit) as exc:
            unseen.main(argv)
        assert exc.value.code == 2 and expected in capsys.readouterr().err
