"""groupdet eval, groupdet.evaluate and the model registry (groupdet.registry)."""

import json
import sys
import types

import numpy as np
import pytest
from pairs_scene import pairs_scene

from groupdet.baselines import GIoUBaseline, ProximityBaseline
from groupdet.cli import main
from groupdet.errors import GroupdetError, SpecError
from groupdet.evaluate import evaluate, match_detections
from groupdet.grouper import GroupPrediction
from groupdet.registry import load_grouper, parse_baseline_spec
from groupdet.tracks import KeyFrameBoxes, Sample, TrackWindow, key_frame_boxes

PRF = {"precision", "recall", "f1"}
KEYS = {
    "data",
    "model",
    "key_frames",
    "windows",
    "people",
    "group_match",
    "gmitre",
    "pairwise",
    "ari",
    "jrdb",
    "ms_per_window",
    "with_groups",
}


def check_fraction(v):
    assert v is None or 0.0 <= v <= 1.0, v


def test_eval_ucy_giou_writes_complete_json(tmp_path, capsys):
    out = tmp_path / "out.json"
    rc = main(
        [
            "eval",
            "--data",
            "ucy:zara01",
            "--model",
            "baseline:giou",
            "--json",
            str(out),
            "--no-progress",
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert set(doc) == KEYS
    assert doc["data"] == "ucy:zara01" and doc["model"] == "baseline:giou"
    assert doc["windows"] == 171 and doc["people"] > doc["windows"]
    assert set(doc["group_match"]) == {"2/3", "1"}
    for block in (
        doc["group_match"]["2/3"],
        doc["group_match"]["1"],
        doc["gmitre"],
        doc["pairwise"],
    ):
        assert set(block) == PRF
        for v in block.values():
            check_fraction(v)
    assert set(doc["jrdb"]) == {"G1", "G2", "G3", "G4", "G5+", "mAP"}
    for v in doc["jrdb"].values():
        check_fraction(v)
    assert -1 <= doc["ari"] <= 1 and doc["ms_per_window"] > 0
    # exact match is harder than 2/3 match; a tuned baseline is far from trivial here
    assert doc["group_match"]["1"]["f1"] <= doc["group_match"]["2/3"]["f1"]
    assert doc["group_match"]["2/3"]["f1"] > 0.6
    wg = doc["with_groups"]
    assert 0 < wg["windows"] <= doc["windows"] and set(wg["group_match"]["2/3"]) == PRF
    printed = capsys.readouterr().out
    assert "group match T=2/3" in printed and "JRDB-Act AP" in printed


def test_eval_toolkit_dir(tmp_path):
    rc = main(
        [
            "eval",
            "--data",
            "ucy:zara02",
            "--model",
            "baseline:proximity?threshold=1.8",
            "--toolkit-dir",
            str(tmp_path / "tk"),
            "--no-progress",
        ]
    )
    assert rc == 0
    gt = (tmp_path / "tk" / "gt_group.txt").read_text().splitlines()
    det = (tmp_path / "tk" / "det_group.txt").read_text().splitlines()
    assert len(gt) == len(det) > 100  # one row per person and key frame, on both sides


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--data", "ucy:nowhere", "--model", "baseline:giou"], "unknown UCY scene"),
        (
            ["--data", "ucy:zara01", "--model", "baseline:nope"],
            "valid baselines: 'coherent', 'giou', 'proximity', 'threshold'",
        ),
        (
            ["--data", "ucy:zara01", "--model", "no/such/model.pt"],
            "not a baseline, 'pretrained' or an existing checkpoint",
        ),
        (["--data", "ucy:zara01", "--model", "baseline:giou?slope=-1"], "slope"),
        (
            ["--data", "ucy:zara01", "--model", "baseline:giou", "--boxes", "detections"],
            "detection",
        ),
        (["--data", "biwi:/no/such/scene", "--model", "baseline:giou"], "scene"),
    ],
)
def test_bad_input_one_line_nonzero_no_json(tmp_path, capsys, args, needle):
    out = tmp_path / "out.json"
    rc = main(["eval", *args, "--json", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and err.startswith("groupdet eval: error:"), err
    assert needle in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_json_into_missing_folder_fails_before_work(tmp_path, capsys):
    rc = main(
        [
            "eval",
            "--data",
            "ucy:zara01",
            "--model",
            "baseline:giou",
            "--json",
            str(tmp_path / "no" / "o.json"),
            "--no-progress",
        ]
    )
    assert rc == 2 and "does not exist" in capsys.readouterr().err


# ----------------------------------------------------------------- evaluate()
def pixel_window(boxes_key, groups, sequence="s", key_frame=30, offset=0.0):
    """A one-frame pixel window with the given key-frame boxes."""
    b = np.asarray(boxes_key, np.float32)[:, None, :] + np.float32(offset)
    n = len(b)
    return TrackWindow(
        b,
        np.ones((n, 1), bool),
        np.arange(n),
        [key_frame],
        groups=groups,
        image_size=(1000, 500),
        sequence=sequence,
    )


class Oracle:
    """Predicts the labels stored in a lookup (by key frame)."""

    name = "oracle"

    def __init__(self, labels):
        self.labels = labels

    def predict(self, window):
        lab = np.asarray(self.labels[window.key_frame], np.int64)
        return GroupPrediction(lab, np.linspace(1, 0.5, len(lab)).astype(np.float32), None)

    def predict_many(self, windows):
        return [self.predict(w) for w in windows]


BOXES = [[0, 0, 10, 20], [12, 0, 22, 20], [100, 0, 110, 20], [200, 0, 210, 20], [213, 0, 223, 20]]
GROUPS = [0, 0, 1, 2, 2]


def test_evaluate_perfect_prediction_on_gt_boxes():
    w = pixel_window(BOXES, GROUPS)
    rep = evaluate(
        [Sample(w, key_frame_boxes(w))], Oracle({30: GROUPS}), progress=False, data="toy"
    )
    d = rep.as_dict()
    assert d["group_match"]["2/3"]["f1"] == 1.0 and d["group_match"]["1"]["f1"] == 1.0
    assert d["pairwise"]["f1"] == 1.0 and d["ari"] == 1.0
    assert d["jrdb"]["mAP"] == 1.0 and d["jrdb"]["G1"] == 1.0 and d["jrdb"]["G2"] == 1.0
    assert d["jrdb"]["G3"] is None  # no GT group of 3: NaN -> null
    assert d["windows"] == 1 and d["people"] == 5 and rep.scored_people == 5
    assert rep.model == "oracle" and d["data"] == "toy"


def test_evaluate_wrong_prediction_scores_lower():
    w = pixel_window(BOXES, GROUPS)
    rep = evaluate([Sample(w, key_frame_boxes(w))], Oracle({30: [0, 1, 2, 3, 3]}), progress=False)
    d = rep.as_dict()
    # GT groups {0,1}, {3,4}; predicted {3,4} only: P = 1, R = 1/2
    assert d["group_match"]["2/3"] == {"precision": 1.0, "recall": 0.5, "f1": pytest.approx(2 / 3)}
    assert d["jrdb"]["G2"] < 1.0


def test_empty_key_frames_are_not_windows():
    w = pixel_window(BOXES, GROUPS)
    empty = pixel_window(np.zeros((0, 4)), np.zeros(0, np.int64), key_frame=45)
    ghost = pixel_window([[500, 0, 510, 20]], [0], key_frame=60)  # a detection, nobody annotated
    no_gt = KeyFrameBoxes("s", 60, np.zeros((0, 4)), np.zeros(0), np.zeros(0), np.zeros(0))
    wrong = Oracle({30: [0, 1, 2, 3, 3], 45: [], 60: [0]})
    rep = evaluate(
        [Sample(w, key_frame_boxes(w)), Sample(empty, key_frame_boxes(empty))],
        wrong,
        progress=False,
    )
    alone = evaluate([Sample(w, key_frame_boxes(w))], wrong, progress=False)
    d, a = rep.as_dict(), alone.as_dict()
    assert d["key_frames"] == 2 and d["windows"] == 1
    # An empty key frame adds no free P = R = 1 window.
    assert d["group_match"] == a["group_match"] and d["with_groups"] == a["with_groups"]
    det = evaluate(
        [Sample(w, key_frame_boxes(w)), Sample(ghost, no_gt)],
        wrong,
        progress=False,
        box_source="detections",
    )
    assert det.windows == 1 and det.key_frames == 2
    assert det.as_dict()["group_match"] == a["group_match"]
    # ... but its predictions still count for the JRDB AP (a false positive).
    assert det.jrdb["G1"] < alone.jrdb["G1"]


def test_table_puts_windows_with_a_labelled_group_first():
    w = pixel_window(BOXES, GROUPS)
    single = pixel_window(BOXES[:2], [0, 1], key_frame=45)
    rep = evaluate(
        [Sample(w, key_frame_boxes(w)), Sample(single, key_frame_boxes(single))],
        Oracle({30: [0, 1, 2, 3, 3], 45: [0, 1]}),
        progress=False,
    )
    header, counts, _, row = rep.format_table().splitlines()[3:7]
    assert header.index("with a labelled group") < header.index("all windows")
    assert counts.index("(1 windows)") < counts.index("(2 windows)")
    d = rep.as_dict()
    _, first_r, _, _, all_r, _ = (float(v) for v in row.split()[-6:])
    assert d["with_groups"]["group_match"]["2/3"]["recall"] == 0.5  # the window with a group
    assert d["group_match"]["2/3"]["recall"] == 0.75  # the lone pair adds a free R = 1
    assert (first_r, all_r) == (0.5, 0.75)
    assert list(d)[:6] == ["data", "model", "key_frames", "windows", "people", "with_groups"]
    # AP in percent as in every command, and the empty bins' dash explained
    ap_line = next(
        line for line in rep.format_table().splitlines() if line.startswith("JRDB-Act AP (%)")
    )
    assert f"mAP {100 * d['jrdb']['mAP']:.1f}" in ap_line and "G3 -" in ap_line
    assert (
        rep.format_table()
        .splitlines()[-1]
        .startswith("-: no ground-truth person in a group of that size")
    )


def test_evaluate_detections_matches_people_first():
    gt_w = pixel_window(BOXES, GROUPS)
    gt = key_frame_boxes(gt_w)
    # detections: shifted by 1 px (IoU > 0.5), person 2 missed, one false positive, order shuffled
    det_boxes = [BOXES[4], BOXES[0], [500, 0, 510, 20], BOXES[1], BOXES[3]]
    det_w = pixel_window(det_boxes, [-1] * 5, offset=1.0)
    # predicted: the two true pairs grouped, FP alone
    rep = evaluate(
        [Sample(det_w, gt)], Oracle({30: [0, 1, 2, 1, 0]}), progress=False, box_source="detections"
    )
    assert rep.scored_people == 4  # the false positive and the missed person are left out
    d = rep.as_dict()
    assert d["group_match"]["1"]["f1"] == 1.0 and d["pairwise"]["f1"] == 1.0
    assert d["jrdb"]["G1"] < 1.0  # the missed singleton costs recall


def test_match_detections_hungarian_and_iou_threshold():
    gt = KeyFrameBoxes("s", 0, np.array([[0, 0, 10, 10], [5, 0, 15, 10]]), [0, 1], [1, 1], [0, 1])
    # det 0 overlaps both GT boxes, best with GT 1; det 1 is exactly GT 0
    det = np.array([[4, 0, 14, 10], [0, 0, 10, 10], [50, 50, 60, 60]], np.float32)
    gi, di = match_detections(gt, det)
    assert gi.tolist() == [0, 1] and di.tolist() == [1, 0]
    gi, di = match_detections(gt, det[[2]])
    assert gi.size == 0 and di.size == 0


def test_evaluate_rejects_wrong_label_count():
    w = pixel_window(BOXES, GROUPS)
    with pytest.raises(ValueError, match="labels"):
        evaluate([Sample(w, key_frame_boxes(w))], Oracle({30: [0, 0]}), progress=False)


# ----------------------------------------------------------------- models
def test_load_grouper_baselines():
    assert isinstance(load_grouper("baseline:giou"), GIoUBaseline)
    g = load_grouper("baseline:proximity?threshold=1.5&linkage=single")
    assert g == ProximityBaseline(threshold=1.5, linkage="single")
    assert parse_baseline_spec("baseline:giou?slope=0.1") == ("giou", {"slope": "0.1"})
    for bad, match in [
        ("baseline:proximity?threshold", "expected KEY=VALUE"),
        ("baseline:proximity?threshold=1&threshold=2", "given twice"),
        ("baseline:kmeans", "valid baselines: 'coherent', 'giou', 'proximity', 'threshold'"),
        ("baseline:giou?depth=3", "baseline:giou.depth: unknown key 'depth'"),
        ("surely-not-a-file.pt", "baseline:NAME"),
    ]:
        with pytest.raises(SpecError, match=match):
            load_grouper(bad)


def test_load_grouper_delegates_other_specs_to_infer(monkeypatch, tmp_path):
    calls = []
    fake = types.ModuleType("groupdet.detector")
    fake.load_detector = lambda spec: calls.append(spec) or "detector"
    monkeypatch.setitem(sys.modules, "groupdet.detector", fake)
    assert load_grouper("pretrained") == "detector"
    ckpt = tmp_path / "m.pt"
    ckpt.write_bytes(b"x")
    assert load_grouper(f"{ckpt}#eigengap") == "detector"
    assert calls == ["pretrained", f"{ckpt}#eigengap"]


def test_bad_checkpoint_is_a_groupdet_error(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_text("not a checkpoint")
    with pytest.raises(GroupdetError):
        load_grouper(str(bad))


# ----------------------------------------------------------------- JRDB end to end
def _jrdb_root(root):
    """One sequence, 46 frames: 1 and 2 walk together, 3 alone, 8 and 9 stand together on
    either side of the panorama seam; detections = the same boxes 1 px off."""
    from groupdet.datasets.jrdb import detection_path, label_path

    def entry(pid, box, cluster):
        return {
            "label_id": f"pedestrian:{pid}",
            "box": list(box),
            "attributes": {"occlusion": "Fully_visible", "truncated": "false", "no_eval": False},
            "social_group": {"cluster_ID": cluster, "cluster_stat": 1},
        }

    people = {
        1: (lambda f: (100 + 2 * f, 200, 40, 100), 5),
        2: (lambda f: (150 + 2 * f, 200, 40, 100), 5),
        3: (lambda f: (1500, 210, 40, 100), 9),
        8: (lambda f: (3700, 200, 40, 100), 6),
        9: (lambda f: (10, 200, 40, 100), 6),
    }
    labels, dets = {}, {}
    for f in range(46):
        name = f"{f:06d}.jpg"
        labels[name] = [entry(pid, fn(f), c) for pid, (fn, c) in people.items()]
        dets[name] = [
            {"box": [fn(f)[0] + 1, 201, 40, 100], "score": 0.9, "label_id": f"person:{40 + pid}"}
            for pid, (fn, _) in people.items()
        ]
    for path, doc in (
        (label_path(root, "toy-0"), {"labels": labels}),
        (detection_path(root, "toy-0"), {"detections": dets}),
    ):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc))
    return root


@pytest.mark.parametrize("boxes", ["gt", "detections"])
def test_eval_jrdb_root_with_seam_group(tmp_path, boxes):
    root = _jrdb_root(tmp_path / "jrdb")
    out = tmp_path / "o.json"
    tk = tmp_path / "tk"
    rc = main(
        [
            "eval",
            "--data",
            f"jrdb:{root}",
            "--model",
            "baseline:proximity",
            "--boxes",
            boxes,
            "--json",
            str(out),
            "--toolkit-dir",
            str(tk),
            "--no-progress",
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["windows"] == 3 and doc["people"] == 15
    # the pair across the seam is found only because x wraps around
    assert doc["group_match"]["1"]["f1"] == 1.0 and doc["pairwise"]["f1"] == 1.0
    assert doc["jrdb"]["G1"] == 1.0 and doc["jrdb"]["G2"] == 1.0 and doc["jrdb"]["mAP"] == 1.0
    assert len((tk / "gt_group.txt").read_text().splitlines()) == 15
    assert len((tk / "det_group.txt").read_text().splitlines()) == 15


def test_in_sample_scores_are_labelled(tmp_path, capsys, monkeypatch):
    """A checkpoint whose provenance lists the evaluated data says so (stdout and JSON); a
    baseline, or a checkpoint trained elsewhere, says nothing."""
    import torch

    from groupdet.checkpoint import save_checkpoint
    from groupdet.commands.eval import trained_on
    from groupdet.datasets.spec import parse_data_spec
    from groupdet.nn import DetectorConfig, GroupDetectorNet

    torch.manual_seed(0)
    net = GroupDetectorNet(DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8))
    seen = save_checkpoint(
        tmp_path / "seen.pt",
        net,
        provenance={"data": ["ucy:zara01@0.5", "biwi:sim/a"], "val": ["ucy:zara02"]},
    )
    other = save_checkpoint(tmp_path / "other.pt", net, provenance={"data": ["ucy:students03"]})
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sim" / "a").mkdir(parents=True)
    assert trained_on(str(seen), parse_data_spec("ucy:zara01")) == ["ucy:zara01@0.5"]
    assert trained_on(str(seen), parse_data_spec("ucy:zara02")) == ["ucy:zara02"]
    assert trained_on(str(seen), parse_data_spec(f"biwi:{tmp_path}/sim/a")) == [
        "biwi:sim/a"
    ]  # same folder
    assert trained_on(str(other), parse_data_spec("ucy:zara01")) == []
    assert trained_on("baseline:giou", parse_data_spec("ucy:zara01")) == []
    # An ensemble is in-sample where any member is.
    assert trained_on(f"ensemble:{other},{seen}#linkage", parse_data_spec("ucy:zara01")) == [
        "ucy:zara01@0.5"
    ]
    assert trained_on(f"ensemble:{other},{other}", parse_data_spec("ucy:zara01")) == []
    # So is a blend.
    assert trained_on(
        f"blend:baseline:proximity;{seen}#symmetry=ground", parse_data_spec("ucy:zara01")
    ) == ["ucy:zara01@0.5"]
    assert trained_on(f"blend:{other};baseline:proximity", parse_data_spec("ucy:zara01")) == []
    out = tmp_path / "out.json"
    assert (
        main(
            [
                "eval",
                "--data",
                "ucy:zara01",
                "--model",
                str(seen),
                "--json",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "in-sample: " in capsys.readouterr().out
    assert json.loads(out.read_text())["in_sample"] == ["ucy:zara01@0.5"]
    assert (
        main(
            [
                "eval",
                "--data",
                "ucy:zara01",
                "--model",
                str(other),
                "--json",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "in-sample" not in capsys.readouterr().out and "in_sample" not in json.loads(
        out.read_text()
    )


def test_eval_spacing_adapts_the_scene_before_the_detector_reads_it(tmp_path, capsys):
    scene = pairs_scene(tmp_path / "pairs", gap=1.0)
    model = (
        "baseline:proximity?threshold=1.5"  # 0.9 m reach at 0.6 m footprints: misses 1.0 m pairs
    )
    plain, adapted = tmp_path / "plain.json", tmp_path / "adapted.json"
    assert (
        main(
            [
                "eval",
                "--data",
                f"biwi:{scene}",
                "--model",
                model,
                "--json",
                str(plain),
                "--no-progress",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "eval",
                "--data",
                f"biwi:{scene}",
                "--model",
                model,
                "--json",
                str(adapted),
                "--no-progress",
                "--spacing",
                "0.7",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert (
        "spacing: median nearest-neighbour distance 1.000 m, scaled by 0.7000 to 0.700 m" in printed
    )
    a, p = json.loads(adapted.read_text()), json.loads(plain.read_text())
    assert a["spacing"] == {
        "measured_m": pytest.approx(1.0),
        "target_m": 0.7,
        "factor": pytest.approx(0.7),
    }
    assert "spacing" not in p
    assert (
        p["with_groups"]["group_match"]["2/3"]["f1"] == 0.0
        and a["with_groups"]["group_match"]["2/3"]["f1"] == 1.0
    )


@pytest.mark.parametrize(
    "extra, message",
    [
        (
            ["--data", "ucy:zara02", "--spacing", "0"],
            "expected a positive number of meters or 'model', got '0'",
        ),
        (["--data", "ucy:zara02", "--spacing", "nan"], "expected a positive number of meters"),
        (
            ["--data", "ucy:zara02:image", "--spacing", "0.8"],
            "holds pixel boxes; the spacing is measured in meters",
        ),
    ],
)
def test_eval_spacing_refuses_bad_input_before_any_work(tmp_path, capsys, extra, message):
    out = tmp_path / "out.json"
    with pytest.raises(SystemExit) as exc:
        rc = main(["eval", "--model", "baseline:giou", "--json", str(out), "--no-progress", *extra])
        raise SystemExit(rc)
    assert exc.value.code == 2 and not out.exists()
    assert message in capsys.readouterr().err


def test_eval_spacing_model_reads_the_spacing_the_checkpoint_was_trained_at(tmp_path, capsys):
    from groupdet.datasets.spec import load_samples
    from groupdet.nn import DetectorConfig
    from groupdet.spacing import median_spacing
    from groupdet.train import TrainConfig, TrainingSet, train

    train_scene, test_scene = (
        pairs_scene(tmp_path / "train", gap=0.8),
        pairs_scene(tmp_path / "test", gap=1.2),
    )
    windows = [s.window for s in load_samples(f"biwi:{train_scene}")]
    cfg = DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8)
    run = train(
        cfg,
        [TrainingSet("pairs", windows)],
        [],
        TrainConfig(epochs=1, k_mode="linkage"),
        tmp_path / "run",
        progress=False,
    )
    from groupdet.checkpoint import load_checkpoint

    recorded = load_checkpoint(run.best_path).provenance["spacing_m"]
    assert recorded == median_spacing(windows) == pytest.approx(0.8, rel=1e-5)
    out = tmp_path / "out.json"
    assert (
        main(
            [
                "eval",
                "--data",
                f"biwi:{test_scene}",
                "--model",
                str(run.best_path),
                "--spacing",
                "model",
                "--json",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    how = json.loads(out.read_text())["spacing"]
    assert how["target_m"] == recorded and how["measured_m"] == pytest.approx(1.2, rel=1e-5)
    ens = tmp_path / "ens.json"
    assert (
        main(
            [
                "eval",
                "--data",
                f"biwi:{test_scene}",
                "--model",
                f"ensemble:{run.best_path},{run.last_path}",
                "--spacing",
                "model",
                "--json",
                str(ens),
                "--no-progress",
            ]
        )
        == 0
    )
    assert json.loads(ens.read_text())["spacing"]["target_m"] == pytest.approx(recorded)
    capsys.readouterr()
    import torch

    payload = torch.load(run.best_path, weights_only=True)
    del payload["provenance"]["spacing_m"]  # as checkpoints written before it was recorded
    older = tmp_path / "older.pt"
    torch.save(payload, older)
    for model, message in (
        ("baseline:giou", "is not a checkpoint and records no training spacing"),
        (str(older), "records no training spacing (provenance 'spacing_m'"),
    ):
        with pytest.raises(SystemExit) as exc:
            raise SystemExit(
                main(
                    [
                        "eval",
                        "--data",
                        f"biwi:{test_scene}",
                        "--model",
                        model,
                        "--spacing",
                        "model",
                        "--json",
                        str(tmp_path / "no.json"),
                        "--no-progress",
                    ]
                )
            )
        assert exc.value.code == 2 and not (tmp_path / "no.json").exists()
        assert message in capsys.readouterr().err
    # The shipped model records the spacing of its metric training windows.
    args = ["eval", "--data", f"biwi:{test_scene}", "--model", "pretrained", "--spacing", "model"]
    assert main(args + ["--json", str(tmp_path / "shipped.json"), "--no-progress"]) == 0
    shipped = json.loads((tmp_path / "shipped.json").read_text())["spacing"]
    assert shipped["target_m"] == pytest.approx(0.7926, abs=1e-4)
