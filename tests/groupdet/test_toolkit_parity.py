"""``groupdet eval`` on a JRDB root scores what the official toolkit pipeline scores.

A hand-built root (two sequences, hand-written label and detection JSON) where

- the labels' ``cluster_ID`` values decide a tie of the toolkit's group assignment, so the
  GT file the toolkit's conversion script writes (ids as they are) and a renumbered one
  (same partition) give different AP;
- a detection across the panorama seam matches its person only once clipped as written;
- two scores differ in the fifth decimal only, so rounding them to 4 decimals reorders the
  detections.

The printed figures must equal the project's toolkit-equivalent scorer
(``groupdet jrdb-eval``) on the files ``--toolkit-dir`` wrote, digit for digit, and the GT file
must be the conversion script's.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from jrdb_entries import label_entry
from scipy.optimize import linear_sum_assignment

from groupdet.cli import main
from groupdet.datasets.jrdb import load_jrdb
from groupdet.datasets.jrdb.toolkit import parse_toolkit_text, read_toolkit_file
from groupdet.metrics.jrdb import _map_groups, jrdb_group_ap

W, H = 3760, 480
MODEL = "scored_groupers:TrackTens"  # groups by track id // 10, scores = box confidences


def det_entry(track, box, score):
    return {"box": list(box), "score": score, "label_id": f"person:{track}"}


# sequence -> frame -> (labels, detections); boxes [x, y, w, h] pixels
SEQUENCES = {
    "hall-b": {
        15: (
            # pair A, B (cluster 7) and C alone (cluster 3); B is missed by the detector, so
            # the predicted group {A, C} ties between clusters 7 and 3
            [
                label_entry(1, (100, 100, 50, 150), 7),
                label_entry(2, (300, 100, 50, 150), 7),
                label_entry(3, (500, 100, 50, 150), 3),
                label_entry(4, (700, 100, 50, 150), 9, no_eval=True),
            ],  # not ground truth
            [
                det_entry(11, (100, 100, 50, 150), 0.5),
                det_entry(12, (500, 100, 50, 150), 0.6),
                det_entry(20, (1500, 100, 50, 150), 0.91236),
            ],  # a false positive
        ),
        30: (
            # D alone (cluster 11) at the right border; G, H a pair (cluster 2); E across the
            # seam (not ground truth)
            [
                label_entry(5, (3700, 100, 60, 150), 11),
                label_entry(6, (3750, 100, 40, 150), 12),
                label_entry(8, (1200, 100, 50, 150), 2),
                label_entry(9, (1300, 100, 50, 150), 2),
            ],
            # D's detection crosses the seam: IoU 0.8 with D clipped to x <= 3760, 0.43 whole;
            # its score is the false positive's in 4 decimals (0.9124)
            [
                det_entry(30, (3712, 100, 100, 150), 0.91244),
                det_entry(41, (1200, 100, 50, 150), 0.3),
                det_entry(42, (1300, 100, 50, 150), 0.4),
            ],
        ),
    },
    "atrium-a": {
        15: (
            [label_entry(1, (400, 120, 40, 120), 5), label_entry(2, (460, 120, 40, 120), 5)],
            [det_entry(11, (400, 120, 40, 120), 0.7), det_entry(12, (460, 120, 40, 120), 0.8)],
        ),
    },
}


def write_root(root: Path) -> Path:
    for sub in ("labels/labels_2d_stitched", "detections/detections_2d_stitched"):
        (root / sub).mkdir(parents=True)
    for seq, frames in SEQUENCES.items():
        labels = {f"{f:06d}.jpg": lab for f, (lab, _) in frames.items()}
        dets = {f"{f:06d}.jpg": det for f, (_, det) in frames.items()}
        (root / "labels/labels_2d_stitched" / f"{seq}.json").write_text(
            json.dumps({"labels": labels})
        )
        (root / "detections/detections_2d_stitched" / f"{seq}.json").write_text(
            json.dumps({"detections": dets})
        )
    return root


def conversion_script_gt(root: Path) -> list[tuple]:
    """``gt_group.txt`` rows as the toolkit's GT conversion script makes them from the label
    files, independently of groupdet: sequences in sorted order, key frames 15, 30, ... up
    to the last frame, people with ``no_eval`` false and a box fully inside the image,
    ``cluster_ID`` as it is."""
    rows = []
    files = sorted((root / "labels/labels_2d_stitched").glob("*.json"))
    for seq_id, path in enumerate(files):
        labels = json.loads(path.read_text())["labels"]
        last = max(int(name[:-4]) for name in labels)
        for kf in range(15, last + 1, 15):
            for p in labels.get(f"{kf:06d}.jpg", []):
                x, y, w, h = p["box"]
                if p["attributes"]["no_eval"] or not (
                    x >= 0 and y >= 0 and x + w <= W and y + h <= H and w > 0 and h > 0
                ):
                    continue
                rows.append((seq_id, kf, x, y, x + w, y + h, p["social_group"]["cluster_ID"], 1, 0))
    return rows


def rows_text(rows) -> str:
    return "".join(" ".join(str(v) for v in r) + "\n" for r in rows)


def renumbered(rows) -> list[tuple]:
    """The same partition with the ids of each key frame renumbered 1, 2, ... in row order."""
    out, ids = [], {}
    for r in rows:
        key = (r[0], r[1])
        frame_ids = ids.setdefault(key, {})
        out.append((*r[:6], frame_ids.setdefault(r[6], len(frame_ids) + 1), *r[7:]))
    return out


def score(gt_text: str, det_text: str) -> dict:
    return jrdb_group_ap(
        parse_toolkit_text(gt_text, "gt", "gt"), parse_toolkit_text(det_text, "det", "det")
    ).as_dict()


def round_scores(det_text: str, decimals: int = 4) -> str:
    lines = []
    for line in det_text.splitlines():
        *head, s = line.split()
        lines.append(" ".join(head + [f"{float(s):.{decimals}f}"]))
    return "".join(line + "\n" for line in lines)


@pytest.fixture
def run_eval(tmp_path, capsys):
    root = write_root(tmp_path / "root")

    def run(boxes: str):
        tk, out = tmp_path / f"tk-{boxes}", tmp_path / f"{boxes}.json"
        args = ["eval", "--data", f"jrdb:{root}", "--model", MODEL, "--boxes", boxes,
                "--toolkit-dir", str(tk), "--json", str(out), "--no-progress"]  # fmt: skip
        assert main(args) == 0
        printed = capsys.readouterr().out
        return root, tk, json.loads(out.read_text())["jrdb"], printed

    return run


def test_gt_file_is_the_conversion_scripts(run_eval):
    root, tk, _, _ = run_eval("detections")
    expect = conversion_script_gt(root)
    got = [line.split() for line in (tk / "gt_group.txt").read_text().splitlines()]
    assert [tuple(int(v) for v in (r[0], r[1], r[6], r[7], r[8])) for r in got] == [
        (r[0], r[1], r[6], r[7], r[8]) for r in expect
    ]  # same sequences, key frames, filters and ids (cluster_ID as it is)
    np.testing.assert_array_equal(
        np.array([[float(v) for v in r[2:6]] for r in got], np.float32),
        np.array([r[2:6] for r in expect], np.float32),
    )
    assert {int(r[6]) for r in got} == {7, 3, 11, 2, 5}


def test_official_ids_decide_a_tie_and_eval_scores_them(run_eval):
    root, tk, printed_ap, _ = run_eval("detections")
    det = (tk / "det_group.txt").read_text()
    official = score(rows_text(conversion_script_gt(root)), det)
    other_ids = score(rows_text(renumbered(conversion_script_gt(root))), det)
    assert other_ids != official  # same partition, other ids: another AP
    assert printed_ap == official  # every digit


def test_gt_boxes_carry_the_label_ids(run_eval):
    root, tk, printed_ap, _ = run_eval("gt")
    samples = load_jrdb(root, box_source="gt")
    by_key = {s.gt.key: s.gt for s in samples}
    hall = by_key[("hall-b", 15)]
    np.testing.assert_array_equal(hall.cluster_ids, [7, 7, 3])  # person 4 is no_eval
    np.testing.assert_array_equal(hall.groups, [0, 0, 1])  # the window's labels stay 0, 1, ...
    gt = [line.split()[6] for line in (tk / "gt_group.txt").read_text().splitlines()]
    assert gt == [str(r[6]) for r in conversion_script_gt(root)]
    assert printed_ap == score(
        rows_text(conversion_script_gt(root)), (tk / "det_group.txt").read_text()
    )


def test_printed_figures_are_the_toolkit_scorers_on_the_written_files(run_eval, tmp_path, capsys):
    root, tk, printed_ap, printed = run_eval("detections")
    out = tmp_path / "files.json"
    assert (
        main(
            [
                "jrdb-eval",
                "--gt",
                str(tk / "gt_group.txt"),
                "--det",
                str(tk / "det_group.txt"),
                "--json",
                str(out),
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    assert json.loads(out.read_text()) == printed_ap  # digit for digit
    ap_line = next(line for line in printed.splitlines() if line.startswith("JRDB-Act AP"))
    files_ap = table.splitlines()[1].split()[2:]  # "AP (%)  G1 .. G5+ mAP"
    assert ap_line.split()[4::2] == files_ap

    # The case is one where the values as written matter: rounding the scores to 4 decimals
    # reorders two detections, and the seam-crossing box matches only clipped.
    det = (tk / "det_group.txt").read_text()
    gt = (tk / "gt_group.txt").read_text()
    assert score(gt, round_scores(det)) != printed_ap
    written = [float(line.split()[8]) for line in det.splitlines()]
    assert np.float32(0.91236) in np.float32(written) and np.float32(0.91244) in np.float32(written)
    assert " 3712 100 3760 250 " in det  # clipped to the panorama, as the evaluator needs


def test_in_memory_records_would_score_differently(run_eval):
    """What the AP was computed on before: the unclipped records, the ids renumbered."""
    from groupdet.datasets.spec import load_samples, parse_data_spec
    from groupdet.evaluate import evaluate
    from groupdet.registry import load_grouper

    root, _, printed_ap, _ = run_eval("detections")
    samples = load_samples(parse_data_spec(f"jrdb:{root}"), box_source="detections", progress=False)
    report = evaluate(samples, load_grouper(MODEL), progress=False, box_source="detections")
    assert report.jrdb == printed_ap
    assert jrdb_group_ap(report.ground_truth, report.detections).as_dict() != printed_ap
    gt, det = report.toolkit.frames()
    assert jrdb_group_ap(gt, det).as_dict() == printed_ap


def toolkit_square_assignment(pred_ids, gt_ids):
    """The toolkit's step: the square matrix indexed by the raw ids, side max id + 1."""
    size = int(max(pred_ids.max(), gt_ids.max())) + 1
    w = np.zeros((size, size))
    np.add.at(w, (pred_ids, gt_ids), 1)
    _, col = linear_sum_assignment(w.max() - w)
    return col[np.unique(pred_ids)]


def test_assignment_is_the_toolkits_square_matrix():
    rng = np.random.default_rng(0)
    gt_choices = np.array([1, 2, 3, 5, 9, 40, 41, 1003, 1010, 1175])  # simulator-like singleton ids
    for _ in range(400):
        k = int(rng.integers(1, 14))
        pred = rng.integers(1, 9, k)
        gt = rng.choice(gt_choices, k)
        upred, mapped = _map_groups(pred, gt)
        np.testing.assert_array_equal(upred, np.unique(pred))
        np.testing.assert_array_equal(mapped, toolkit_square_assignment(pred, gt))


def test_toolkit_files_read_back_the_written_scores_and_boxes(run_eval):
    root, tk, _, _ = run_eval("detections")
    (frame,) = [f for f in read_toolkit_file(tk / "det_group.txt", "det") if f.key == ("1", 30)]
    np.testing.assert_array_equal(frame.scores, np.float32([0.91244, 0.3, 0.4]))
    np.testing.assert_array_equal(frame.boxes[0], np.float32([3712, 100, 3760, 250]))


def test_negative_cluster_id_fails_before_the_run(tmp_path, capsys):
    root = tmp_path / "root"
    (root / "labels/labels_2d_stitched").mkdir(parents=True)
    labels = {
        "000015.jpg": [
            label_entry(1, (100, 100, 50, 150), -4),
            label_entry(2, (300, 100, 50, 150), 1),
        ]
    }
    (root / "labels/labels_2d_stitched/s.json").write_text(json.dumps({"labels": labels}))
    out, tk = tmp_path / "out.json", tmp_path / "tk"
    args = [
        "eval",
        "--data",
        f"jrdb:{root}",
        "--model",
        MODEL,
        "--json",
        str(out),
        "--toolkit-dir",
        str(tk),
        "--no-progress",
    ]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "sequence 's', key frame 15: cluster_ID -4" in err, err
    assert not out.exists() and not tk.exists()


def test_negative_cluster_id_is_found_before_any_prediction(tmp_path):
    from groupdet.errors import DataError
    from groupdet.evaluate import evaluate

    class MustNotRun:
        name = "must-not-run"

        def predict(self, window):
            raise AssertionError("the grouper ran before the ground truth was checked")

    root = tmp_path / "root"
    (root / "labels/labels_2d_stitched").mkdir(parents=True)
    labels = {"000015.jpg": [label_entry(1, (100, 100, 50, 150), -4)]}
    (root / "labels/labels_2d_stitched/s.json").write_text(json.dumps({"labels": labels}))
    with pytest.raises(DataError, match="cluster_ID -4"):
        evaluate(load_jrdb(root), MustNotRun(), progress=False)
